"""The package as a user installs it: the wheel and the sdist built by ``python -m build`` hold
the licence, the presets and the built-in study; the sdist, unpacked, builds the same wheel;
and the installed wheel (not this checkout's sources) runs the built-in study to the same
``results.csv`` as the editable install."""

from __future__ import annotations

import os
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PRESETS = {p.name for p in (ROOT / "src" / "stiffmap" / "model" / "presets").glob("*.toml")}


def _run(args: list[str], cwd: Path, env: dict[str, str] | None = None) -> str:
    done = subprocess.run(args, cwd=cwd, capture_output=True, text=True, env=env, timeout=900)
    assert done.returncode == 0, f"{' '.join(args)}:\n{done.stdout[-2000:]}{done.stderr[-3000:]}"
    return done.stdout + done.stderr


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, Path]:
    """The wheel and sdist built from a copy of the tracked sources, and the wheel built from
    the unpacked sdist."""
    tmp = tmp_path_factory.mktemp("build")
    source = tmp / "source"
    tracked = _run(["git", "ls-files", "-z"], ROOT).split("\0")
    for name in filter(None, tracked):
        target = source / name
        target.parent.mkdir(parents=True, exist_ok=True)
        if (ROOT / name).is_file():
            target.write_bytes((ROOT / name).read_bytes())
    log = _run([sys.executable, "-m", "build", "--outdir", str(tmp / "dist"), str(source)], tmp)
    assert "deprecat" not in log.lower(), log[-3000:]
    (wheel,) = (tmp / "dist").glob("*.whl")
    (sdist,) = (tmp / "dist").glob("*.tar.gz")
    with tarfile.open(sdist) as archive:
        archive.extractall(tmp / "unpacked", filter="data")
    (unpacked,) = (tmp / "unpacked").iterdir()
    _run([sys.executable, "-m", "build", "--wheel", "--outdir", str(tmp / "again"), "."], unpacked)
    (again,) = (tmp / "again").glob("*.whl")
    return wheel, sdist, again


def test_the_wheel_holds_the_licence_presets_and_study(built: tuple[Path, Path, Path]) -> None:
    wheel, sdist, _ = built
    names = zipfile.ZipFile(wheel).namelist()
    assert {f"stiffmap/model/presets/{p}" for p in PRESETS} <= set(names), names
    assert "stiffmap/study/paper.toml" in names
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names), names
    metadata = next(n for n in names if n.endswith(".dist-info/METADATA"))
    text = zipfile.ZipFile(wheel).read(metadata).decode()
    assert "License-Expression: MIT" in text
    assert "Classifier: Topic :: Scientific/Engineering" in text
    assert not any("tests/" in n or n.startswith("benchmarks/") for n in names)
    members = tarfile.open(sdist).getnames()
    assert any(m.endswith("/LICENSE") for m in members), members


def test_the_sdist_builds_the_same_wheel(built: tuple[Path, Path, Path]) -> None:
    wheel, _, again = built
    first, second = zipfile.ZipFile(wheel), zipfile.ZipFile(again)
    assert sorted(first.namelist()) == sorted(second.namelist())
    for name in first.namelist():
        if not name.endswith("RECORD"):
            assert first.read(name) == second.read(name), name


def test_the_installed_wheel_runs_the_built_in_study(
    built: tuple[Path, Path, Path], tmp_path: Path
) -> None:
    """The wheel installed on its own (its dependencies are this environment's), first on the
    path: the study runs from the installed files and writes this checkout's results."""
    wheel, _, _ = built
    site = tmp_path / "site"
    _run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(site),
          str(wheel)], tmp_path)  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(site)}
    where = _run([sys.executable, "-c", "import stiffmap; print(stiffmap.__file__)"], tmp_path, env)
    assert where.strip().startswith(str(site)), where
    _run([str(site / "bin" / "stiffmap"), "study", "--out", "installed"], tmp_path, env)
    _run([str(Path(sys.executable).parent / "stiffmap"), "study", "--out", "editable"], tmp_path)
    installed = (tmp_path / "installed" / "results.csv").read_bytes()
    assert installed == (tmp_path / "editable" / "results.csv").read_bytes()
    assert installed.count(b"\n") > 100
