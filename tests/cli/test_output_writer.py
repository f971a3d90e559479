"""Every command's outputs through the one writer: no link followed, no name climbing out of
--out, --force never touching an input or a file stiffmap did not write, a manifest that
cannot be planted or copied, spreadsheet-safe CSV cells. Each hostile run hashes the parent
of --out before and after: nothing outside --out changes."""

from __future__ import annotations

import csv
import hashlib
import json
import os
import shutil
import stat
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pandas as pd
import pytest

from stiffmap.cli import main
from stiffmap.errors import InputError
from stiffmap.model.robot import Robot
from stiffmap.report import output_folder
from stiffmap.report.files import MANIFEST_NAME, Manifest, slug
from stiffmap.report.tables import csv_text, spreadsheet_text

from conftest import zigzag_study

AT = ["--at", "0", "1500", "1000", "--angle", "0"]
GCODE = "G21\nG90\nM82\nG1 X0 Y0 Z0.2 F1200\nG1 X20 Y0 E1\nG1 X20 Y20 E2\nG1 X0 Y20 E3\n"
PLAN = ["--tests", "12", "--noise-mm", "0.01"]
INJECTION = "=cmd|' /C calc'!A0"


def _tree(folder: Path, skip: Path) -> dict[str, tuple[object, ...]]:
    """Every entry below ``folder`` but ``skip``: kind, mode and content (SHA-256) or target."""
    seen: dict[str, tuple[object, ...]] = {}
    for root, dirs, files in os.walk(folder):
        dirs[:] = [d for d in dirs if Path(root, d) != skip]
        for name in dirs + files:
            path = Path(root, name)
            info = os.lstat(path)
            if stat.S_ISLNK(info.st_mode):
                seen[str(path)] = ("link", os.readlink(path))
            elif stat.S_ISDIR(info.st_mode):
                seen[str(path)] = ("dir", info.st_mode)
            else:
                sha = hashlib.sha256(path.read_bytes()).hexdigest()
                seen[str(path)] = ("file", info.st_mode, info.st_ino, sha)
    return seen


@contextmanager
def _nothing_changes_outside(out: Path) -> Iterator[None]:
    """Assert that no file, folder or link of ``out``'s parent outside ``out`` changes."""
    before = _tree(out.parent, out)
    yield
    assert _tree(out.parent, out) == before


def _one_error(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("stiffmap: error: "), err
    return err.rstrip("\n").removeprefix("stiffmap: error: ")


def _victim(tmp_path: Path) -> Path:
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    return victim


def _gcode_study(folder: Path, gcode: Path, name: str = "s1") -> Path:
    study = folder / "g.toml"
    study.write_text(
        '[robot]\npreset = "nachi-sc300f-02"\nbranch = "front-up"\n[load]\nmass_kg = 50.0\n'
        f'[[study]]\nname = {json.dumps(name)}\n[study.path]\nkind = "gcode"\n'
        f'file = {json.dumps(str(gcode))}\n[study.placements]\nkind = "list"\n'
        "positions = [[0.0, 1500.0, 1000.0]]\n"
    )
    return study


def _tiny(folder: Path, name: str = "s1") -> Path:
    path = folder / "tiny.toml"
    path.write_text(zigzag_study(name))
    return path


# ---------------------------------------------------------------------------- identify
@pytest.fixture(scope="module")
def measured(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Simulated measurements of a 12-test plan of the Nachi."""
    folder = tmp_path_factory.mktemp("measured")
    plan = ["identify", "--plan", "nachi-sc300f-02", *PLAN, "--out", str(folder / "p")]
    assert main(plan) == 0
    simulate = ["identify", "--simulate", "nachi-sc300f-02", str(folder / "p" / "plan.csv"),
                "--noise-mm", "0.01", "--out", str(folder / "m")]  # fmt: skip
    assert main(simulate) == 0
    return folder / "m" / "measurements.csv"


def test_identify_never_follows_a_link_at_a_temporary_name(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], measured: Path
) -> None:
    victim = _victim(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    for name in (".robot.toml.tmp", ".stiffmap-tmp-robot.toml.abcdefgh.tmp"):
        (out / name).symlink_to(victim)
    capsys.readouterr()
    with _nothing_changes_outside(out):
        args = ["identify", "nachi-sc300f-02", str(measured), "--out", str(out), "--force"]
        assert main(args) == 0
    assert victim.read_text() == "precious"
    assert (out / "robot.toml").is_file() and not (out / "robot.toml").is_symlink()
    assert (out / ".robot.toml.tmp").is_symlink()  # a planted link is left as it is
    capsys.readouterr()


@pytest.mark.parametrize("force", [[], ["--force"]])
def test_identify_plan_refuses_a_link_at_plan_csv(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], force: list[str]
) -> None:
    victim = _victim(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    (out / "plan.csv").symlink_to(victim)
    capsys.readouterr()
    with _nothing_changes_outside(out):
        assert main(["identify", "--plan", "nachi-sc300f-02", *PLAN, "--out", str(out), *force])
    message = _one_error(capsys)
    if force:
        assert message == (
            f"{out / 'plan.csv'}: was not written by stiffmap (or was changed since) and has "
            "the name of an output; move it or choose another --out"
        )
    else:
        assert message == f"{out}: folder is not empty; pass --force to overwrite its files"
    assert victim.read_text() == "precious" and (out / "plan.csv").is_symlink()


@pytest.mark.parametrize(
    ("mode", "name"), [(["--plan"], "plan.csv"), (["--simulate"], "measurements.csv")]
)
def test_identify_force_never_replaces_a_users_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], mode: list[str], name: str
) -> None:
    out = tmp_path / "out"
    assert main(["identify", "--plan", "nachi-sc300f-02", *PLAN, "--out", str(tmp_path / "p")]) == 0
    out.mkdir()
    mine = out / name
    mine.write_text("the user's own measurements\n")
    args = ["identify", *mode, "nachi-sc300f-02"]
    if mode == ["--simulate"]:
        args.append(str(tmp_path / "p" / "plan.csv"))
    capsys.readouterr()
    with _nothing_changes_outside(out):
        assert main([*args, *PLAN, "--out", str(out), "--force"]) == 2
    assert _one_error(capsys) == (
        f"{mine}: was not written by stiffmap (or was changed since) and has the name of an "
        "output; move it or choose another --out"
    )
    assert mine.read_text() == "the user's own measurements\n"


def test_identify_force_never_replaces_its_input_robot_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], measured: Path
) -> None:
    out = tmp_path / "out"
    assert main(["identify", "nachi-sc300f-02", str(measured), "--out", str(out)]) == 0
    robot = out / "robot.toml"  # written by stiffmap, in the manifest: an input now
    before = robot.read_bytes()
    capsys.readouterr()
    with _nothing_changes_outside(out):
        assert main(["identify", str(robot), str(measured), "--out", str(out), "--force"]) == 2
    assert _one_error(capsys) == (
        f"{robot}: is an input of this run and has the name of an output; move it or choose "
        "another --out"
    )
    assert robot.read_bytes() == before
    # Planning from it writes plan.csv only: robot.toml stays, the old outputs go.
    assert main(["identify", "--plan", str(robot), *PLAN, "--out", str(out), "--force"]) == 0
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == [
        "plan.csv", "robot.toml"
    ]  # fmt: skip
    assert robot.read_bytes() == before
    capsys.readouterr()


# ---------------------------------------------------------------------------- compensate
@pytest.mark.parametrize("name", ["x/../../escaped-by-name", "a/b", ".."])
def test_compensate_names_its_outputs_by_slug(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str
) -> None:
    (tmp_path / "deep" / "er").mkdir(parents=True)
    out = tmp_path / "deep" / "er" / "out"
    study = _tiny(tmp_path, name)
    capsys.readouterr()
    with _nothing_changes_outside(out):
        assert main(["compensate", str(study), "--out", str(out), *AT]) == 0
    tag = slug(name)
    assert "/" not in tag and tag not in (".", "..")
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == sorted(
        [f"compensated-{tag}.csv", f"joints-{tag}.csv", f"compensation-{tag}.csv",
         f"compensation-{tag}.png", "report.html"]
    )  # fmt: skip
    assert set(Manifest(out).files) == {p.name for p in out.iterdir() if p.name[0] != "."}
    capsys.readouterr()


def test_compensate_force_never_overwrites_its_input_gcode(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    gcode = out / "compensated-s1.gcode"
    gcode.write_text(GCODE)
    study = _gcode_study(tmp_path, gcode)
    capsys.readouterr()
    with _nothing_changes_outside(out):
        assert main(["compensate", str(study), "--out", str(out), "--force", *AT]) == 2
    assert _one_error(capsys) == (
        f"{gcode}: is an input of this run and has the name of an output; move it or choose "
        "another --out"
    )
    assert gcode.read_text() == GCODE


def test_compensate_force_never_overwrites_a_users_joints_csv(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    study = _gcode_study(tmp_path, tmp_path / "part.gcode")
    (tmp_path / "part.gcode").write_text(GCODE)
    assert main(["compensate", str(study), "--out", str(out), *AT]) == 0
    assert (out / "compensated-s1.gcode").is_file()
    assert set(Manifest(out).files) == {p.name for p in out.iterdir() if p.name[0] != "."}
    (out / "joints-s1.csv").unlink()
    (out / "joints-s1.csv").write_text("j1_deg\n1\n")  # the user's own
    capsys.readouterr()
    with _nothing_changes_outside(out):
        assert main(["compensate", str(study), "--out", str(out), "--force", *AT]) == 2
    assert _one_error(capsys) == (
        f"{out / 'joints-s1.csv'}: was not written by stiffmap (or was changed since) and has "
        "the name of an output; move it or choose another --out"
    )
    assert (out / "joints-s1.csv").read_text() == "j1_deg\n1\n"
    assert (out / "report.html").is_file()  # nothing is removed when something is refused


def test_study_force_after_compensate_removes_its_outputs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    study = _tiny(tmp_path)
    assert main(["compensate", str(study), "--out", str(out), *AT]) == 0
    (out / "notes.txt").write_text("mine")
    capsys.readouterr()
    with _nothing_changes_outside(out):
        assert main(["study", str(study), "--out", str(out), "--force"]) == 0
    names = {p.name for p in out.iterdir() if not p.name.startswith(".")}
    assert "joints-s1.csv" not in names and {"notes.txt", "results.csv", "report.html"} <= names
    assert main(["compensate", str(study), "--out", str(out), "--force", *AT]) == 0
    assert "results.csv" not in os.listdir(out)
    capsys.readouterr()


# ---------------------------------------------------------------------------- manifests
def _study_into(out: Path, tmp_path: Path) -> Path:
    study = _tiny(tmp_path)
    assert main(["study", str(study), "--out", str(out)]) == 0
    return study


def test_a_planted_manifest_of_the_old_kind_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    mine = out / "results.csv"
    mine.write_text("the user's results\n")
    sha = hashlib.sha256(mine.read_bytes()).hexdigest()
    (out / MANIFEST_NAME).write_text(json.dumps({"results.csv": sha}))
    study = _tiny(tmp_path)
    capsys.readouterr()
    with _nothing_changes_outside(out):
        assert main(["study", str(study), "--out", str(out), "--force"]) == 2
    assert _one_error(capsys) == (
        f"{out / MANIFEST_NAME}: is not a stiffmap manifest of format stiffmap-manifest/2 (an "
        "older stiffmap's, or not stiffmap's); remove it to write into this folder"
    )
    assert mine.read_text() == "the user's results\n"


def test_a_planted_manifest_naming_a_users_file_never_removes_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A manifest of the right format and folder, listing a user's file with its SHA-256 and
    size: the file is not the inode a run wrote, so it stays (and blocks as a user's file)."""
    out = tmp_path / "out"
    study = _study_into(out, tmp_path)
    doc = json.loads((out / MANIFEST_NAME).read_text())
    entry = doc["files"]["results.csv"]
    for name in ("table.md", "notes.txt"):
        mine = out / name
        mine.write_text(f"the user's {name}\n")
        raw = mine.read_bytes()
        doc["files"][name] = {**entry, "sha256": hashlib.sha256(raw).hexdigest(), "size": len(raw)}
    (out / MANIFEST_NAME).write_text(json.dumps(doc))
    capsys.readouterr()
    with _nothing_changes_outside(out):
        assert main(["study", str(study), "--out", str(out), "--force"]) == 2
    assert _one_error(capsys) == (
        f"{out / 'table.md'}: was not written by stiffmap (or was changed since) and has the "
        "name of an output; move it or choose another --out"
    )
    assert (out / "table.md").read_text() == "the user's table.md\n"
    (out / "table.md").unlink()
    assert main(["study", str(study), "--out", str(out), "--force"]) == 0
    assert (out / "notes.txt").read_text() == "the user's notes.txt\n"
    capsys.readouterr()


def test_a_copied_manifest_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    first = tmp_path / "first"
    study = _study_into(first, tmp_path)
    copy = tmp_path / "copy"
    shutil.copytree(first, copy)  # the outputs, the manifest and the times of both
    (copy / "notes.txt").write_text("mine")
    capsys.readouterr()
    with _nothing_changes_outside(copy):
        assert main(["study", str(study), "--out", str(copy), "--force"]) == 2
    assert _one_error(capsys) == (
        f"{copy / MANIFEST_NAME}: was written for another folder (copied or planted here), not "
        "this one; remove it to write into this folder"
    )
    # The same bytes under the same names, but new files: none is the file a run wrote.
    first_outputs = [n for n in os.listdir(first) if not n.startswith(".")]
    for name in first_outputs:
        shutil.copy2(first / name, first / f"{name}.bak")
        os.replace(first / f"{name}.bak", first / name)  # same bytes, same name, new inode
    assert main(["study", str(study), "--out", str(first), "--force"]) == 2
    assert "was not written by stiffmap (or was changed since)" in _one_error(capsys)


@pytest.mark.parametrize("problem", ["run", "hard link", "device"])
def test_a_manifest_that_does_not_add_up_is_refused(tmp_path: Path, problem: str) -> None:
    out = tmp_path / "out"
    with output_folder(out, force=False, command="compensate") as folder:
        folder.write("joints-s1.csv", b"1\n")
    path = out / MANIFEST_NAME
    doc = json.loads(path.read_text())
    if problem == "hard link":
        os.link(path, tmp_path / "another-name")
        why = "has another hard link (stiffmap never makes one)"
    else:
        key, value = ("run", "0" * 32) if problem == "run" else ("device", 12345)
        doc["files"]["joints-s1.csv"][key] = value
        path.write_text(json.dumps(doc))
        why = "lists 'joints-s1.csv', which no run in this folder wrote"
    with pytest.raises(InputError) as info:
        Manifest(out)
    assert str(info.value) == f"{path}: {why}; remove it to write into this folder"


@pytest.mark.skipif(os.geteuid() != 0, reason="giving a file to another user needs root")
def test_another_users_manifest_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "out"
    with output_folder(out, force=False, command="compensate") as folder:
        folder.write("joints-s1.csv", b"1\n")
    os.chown(out / MANIFEST_NAME, 12345, 12345)
    with pytest.raises(InputError, match=r"belongs to another user \(stiffmap trusts only"):
        Manifest(out)


# ---------------------------------------------------------------------------- CSV cells
@pytest.mark.parametrize(
    ("text", "cell"),
    [
        ("=cmd|' /C calc'!A0", "'=cmd|' /C calc'!A0"),
        ("+1+cmd", "'+1+cmd"),
        ("-2+3", "'-2+3"),
        ("@SUM(A1)", "'@SUM(A1)"),
        ("\tx", "'\tx"),
        ("\rx", "'\rx"),
        ("ok", "ok"),
        ("a=b", "a=b"),
        ("-1.5", "-1.5"),  # a plain number is read as that number
        ("-1e-3", "-1e-3"),
    ],
)
def test_formula_cells_are_escaped(text: str, cell: str) -> None:
    assert spreadsheet_text(text) == cell


def test_only_text_cells_are_escaped() -> None:
    frame = pd.DataFrame({"study": ["=1+1", "s"], "x": [-1.25, 2.0], "n": [-3, 4]})
    rows = list(csv.reader(csv_text(frame).splitlines()))
    assert rows == [["study", "x", "n"], ["'=1+1", "-1.25", "-3"], ["s", "2.0", "4"]]
    assert frame["study"].tolist() == ["=1+1", "s"]  # the frame itself is left as it was


def test_a_formula_study_name_is_text_in_every_csv(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    study = _tiny(tmp_path, INJECTION)
    out = tmp_path / "out"
    assert main(["study", str(study), "--out", str(out)]) == 0
    table = pd.read_csv(out / "results.csv")
    assert set(table["study"]) == {"'" + INJECTION}
    assert (table["x"] < 0).any() and table["x"].dtype.kind == "f"  # numbers stay numbers
    points = pd.read_csv(out / f"points-{slug(INJECTION)}.csv")
    assert points["x"].dtype.kind == "f"
    for path in out.glob("*.csv"):
        for row in csv.reader(path.read_text().splitlines()):
            assert not any(c.startswith(("=", "@", "+")) for c in row), (path, row)
    capsys.readouterr()


# ---------------------------------------------------------------------------- robot show --out
@pytest.mark.parametrize("out", ["drawings/", "drawings", "new/deeper/", "existing"])
def test_robot_show_out_a_folder(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    out: str,
) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "existing").mkdir()
    assert main(["robot", "show", "nachi-sc300f-02", "--out", out]) == 0
    png = Path(out) / "nachi-sc300f-02.png"
    assert png.is_file() and png.read_bytes().startswith(b"\x89PNG")
    assert capsys.readouterr().out.endswith(f"drew {png}\n")


def test_robot_show_out_a_png_file_or_not_a_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["robot", "show", "nachi-sc300f-02", "--out", "arm.PNG"]) == 0
    assert Path("arm.PNG").read_bytes().startswith(b"\x89PNG")
    Path("notes").write_text("mine")
    capsys.readouterr()
    assert main(["robot", "show", "nachi-sc300f-02", "--out", "notes"]) == 2
    assert _one_error(capsys) == "notes: exists and is not a folder (a drawing is a .png file)"
    assert Path("notes").read_text() == "mine"


def test_robot_show_never_draws_over_its_robot_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    robot = Path("odd-name.png")  # a TOML robot file, whatever its name
    Robot.preset("nachi-sc300f-02").to_file(robot)
    before = robot.read_bytes()
    capsys.readouterr()
    assert main(["robot", "show", str(robot), "--out", str(robot)]) == 2
    assert _one_error(capsys) == "odd-name.png: is an input of this run; refusing to overwrite it"
    assert robot.read_bytes() == before


def test_study_force_keeps_the_robot_file_it_reads(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], measured: Path
) -> None:
    """identify writes OUT/robot.toml (in the manifest); a study of that robot into the same
    folder with --force removes identify's other outputs, never the robot file it reads."""
    out = tmp_path / "out"
    assert main(["identify", "nachi-sc300f-02", str(measured), "--out", str(out)]) == 0
    robot = out / "robot.toml"
    before = robot.read_bytes()
    study = tmp_path / "s.toml"
    study.write_text(zigzag_study(head='[robot]\nfile = "out/robot.toml"\n'))
    with _nothing_changes_outside(out):
        assert main(["study", str(study), "--out", str(out), "--force"]) == 0
    assert robot.read_bytes() == before
    assert not (out / "identification.json").exists() and (out / "results.csv").is_file()
    capsys.readouterr()


def test_evaluate_csv_never_overwrites_its_study_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    study = _tiny(tmp_path)
    before = study.read_bytes()
    args = ["evaluate", str(study), "--at", "0", "1500", "1000", "--csv", str(study)]
    assert main(args) == 2
    assert _one_error(capsys) == f"{study}: is an input of this run; refusing to overwrite it"
    assert study.read_bytes() == before
