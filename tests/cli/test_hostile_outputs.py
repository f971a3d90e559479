"""The command line against hostile names, folders, streams and signals: one line, exit 2."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from stiffmap.cli import main
from stiffmap.report import LOCK_NAME
from urdf_writer import nachi_urdf

from conftest import zigzag_study

SEEDS = Path(__file__).parents[1] / "data" / "bad" / "seeds"
TINY = zigzag_study()


def _tiny(folder: Path, name: str = "tiny.toml") -> Path:
    path = folder / name
    path.write_text(TINY)
    return path


def _one_error(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("stiffmap: error: "), err
    return err.rstrip("\n").removeprefix("stiffmap: error: ")


def _cli(*args: str, **kwargs: object) -> subprocess.CompletedProcess[str]:
    streams = {"stdout": subprocess.PIPE, "stderr": subprocess.PIPE, **kwargs}
    return subprocess.run(
        [sys.executable, "-m", "stiffmap.cli", *args],
        text=True,
        timeout=300,
        **streams,  # type: ignore[arg-type]
    )


# ---------------------------------------------------------------------------- 1: robot name
def test_a_urdf_robots_name_never_becomes_a_path(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    evil = str(tmp_path / "elsewhere" / "pwned")
    urdf = nachi_urdf(tmp_path / "arm.urdf")
    urdf.write_text(urdf.read_text().replace('<robot name="nachi">', f'<robot name="{evil}">'))
    (tmp_path / "elsewhere").mkdir()
    here = tmp_path / "here"
    here.mkdir()
    monkeypatch.chdir(here)
    assert main(["robot", "show", str(urdf)]) == 0
    assert os.listdir(tmp_path / "elsewhere") == []
    # The drawing is named after the file, never after the robot.
    assert os.listdir(here) == ["arm.png"]
    assert "drew arm.png" in capsys.readouterr().out


# ---------------------------------------------------------------------------- 5: OS errors
@pytest.mark.parametrize(
    ("out", "problem"),
    [
        ("file/below", "Not a directory"),
        ("/proc/stiffmap-out", "No such file or directory"),
        ("x" * 300, "File name too long"),
    ],
)
def test_an_unusable_out_is_one_line(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    out: str,
    problem: str,
) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "file").write_text("a file")
    assert main(["study", str(_tiny(tmp_path)), "--out", out]) == 2
    assert _one_error(capsys).endswith(f": {problem}")


def test_results_csv_being_a_folder_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "out" / "results.csv").mkdir(parents=True)
    assert main(["study", str(_tiny(tmp_path)), "--out", str(tmp_path / "out"), "--force"]) == 2
    assert _one_error(capsys) == (
        f"{tmp_path / 'out' / 'results.csv'}: was not written by stiffmap (or was changed "
        "since) and has the name of an output; move it or choose another --out"
    )


def test_evaluate_csv_to_a_folder_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["evaluate", str(_tiny(tmp_path)), "--at", "0", "1500", "1000", "--csv", str(tmp_path)]
    assert main(args) == 2
    assert _one_error(capsys) == f"{tmp_path}: is a folder, expected a file name to write"


def test_stdout_on_a_full_device_is_one_line() -> None:
    with open("/dev/full", "w") as full:
        proc = _cli("robots", stdout=full)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr == "stiffmap: error: standard output: No space left on device\n"


def test_robot_show_on_an_ascii_only_stdout(tmp_path: Path) -> None:
    env = {**os.environ, "PYTHONIOENCODING": "ascii"}
    proc = _cli("robot", "show", "nachi-sc300f-02", "--png", str(tmp_path / "r.png"), env=env)
    assert proc.returncode == 0, proc.stderr
    assert "\\u2026" in proc.stdout  # the range's ellipsis, escaped
    assert (tmp_path / "r.png").stat().st_size > 0


def test_a_study_file_name_that_is_not_utf8(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    study = _tiny(tmp_path, os.fsdecode(b"caf\xe9.toml"))
    out = tmp_path / "out"
    assert main(["study", str(study), "--out", str(out)]) == 0
    assert "report.html" in os.listdir(out)
    assert "caf\\udce9.toml" in (out / "report.html").read_text()
    capsys.readouterr()


# ---------------------------------------------------------------------------- 6, 10: signals
def _interrupting(tmp_path: Path, where: str) -> subprocess.CompletedProcess[str]:
    """A run whose ``where`` (``evaluate`` or ``write``) sends SIGTERM to the process."""
    script = tmp_path / "run.py"
    script.write_text(
        f"""
import os, signal, sys
import stiffmap.cli as cli
import stiffmap.cli.study as study_command
import stiffmap.report.html as html

def term(*args, **kwargs):
    os.kill(os.getpid(), signal.SIGTERM)
    raise AssertionError("not interrupted")

real = study_command.run_study
def evaluate(study, progress=None, **kwargs):
    progress(7)
    term()

if {where!r} == "evaluate":
    study_command.run_study = evaluate
else:
    html.report_html = term
sys.exit(cli.main(["study", {str(_tiny(tmp_path))!r}, "--out", {str(tmp_path / "out")!r}]))
"""
    )
    return subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=300
    )


def test_sigterm_while_evaluating_is_like_ctrl_c_and_counts(tmp_path: Path) -> None:
    proc = _interrupting(tmp_path, "evaluate")
    assert proc.returncode == 143, proc.stderr
    assert proc.stderr == (
        "stiffmap: interrupted after 7 of 192 pose evaluations; nothing was written "
        "(no file is half-written)\n"
    )
    assert os.listdir(tmp_path / "out") == [LOCK_NAME]


def test_sigterm_while_writing_leaves_no_temporary_file(tmp_path: Path) -> None:
    proc = _interrupting(tmp_path, "write")
    assert proc.returncode == 143, proc.stderr
    assert proc.stderr.startswith("stiffmap: interrupted while writing: results.csv, table.md,")
    assert proc.stderr.endswith(" written, the rest not (no file is half-written)\n")
    left = os.listdir(tmp_path / "out")
    assert "report.html" not in left and not [n for n in left if n.endswith(".tmp")]


def test_the_interrupt_message_counts_without_a_terminal(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def evaluate(study, progress=None, **kwargs):
        progress(50)
        progress(30)
        raise KeyboardInterrupt

    monkeypatch.setattr("stiffmap.cli.study.run_study", evaluate)
    assert not sys.stderr.isatty()
    assert main(["study", str(_tiny(tmp_path)), "--out", str(tmp_path / "out")]) == 130
    assert "interrupted after 80 of 192 pose evaluations" in capsys.readouterr().err


# ---------------------------------------------------------------------------- 9: inputs
def test_force_never_overwrites_an_input_of_the_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    points = out / "points-s1.csv"
    shutil.copy(SEEDS / "points.csv", points)
    study = tmp_path / "s.toml"
    study.write_text(
        TINY.replace('kind = "zigzag"', f'kind = "csv"\nfile = "{points}"', 1)
        .replace("length = 100.0\nwidth = 100.0\nheight = 30.0\nlayer = 10.0\n", "")
        .replace("track_width = 20.0\noverlap = 0.3\n", "")
    )
    before = points.read_bytes()
    assert main(["study", str(study), "--out", str(out), "--force"]) == 2
    assert _one_error(capsys) == (
        f"{points}: is an input of this run and has the name of an output; move it or choose "
        "another --out"
    )
    assert points.read_bytes() == before


# ---------------------------------------------------------------------------- 11, 12: Dask
@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--workers", "0"], "--workers: expected a positive whole number, got 0"),
        (["--scheduler", ""], "--scheduler: expected an address such as tcp://HOST:8786, got ''"),
    ],
)
def test_no_workers_or_an_empty_scheduler_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    assert main(["study", str(_tiny(tmp_path)), "--out", str(tmp_path / "o"), *args]) == 2
    assert _one_error(capsys) == message


@pytest.mark.parametrize(
    ("address", "problem"),
    [
        ("garbage://x", "unknown address scheme 'garbage'"),
        ("nonsense", "missing port number in address 'nonsense'"),
    ],
)
def test_a_garbage_scheduler_address_is_one_line(
    tmp_path: Path, address: str, problem: str
) -> None:
    proc = _cli("study", str(_tiny(tmp_path)), "--out", str(tmp_path / "o"), "--scheduler", address)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1, proc.stderr
    assert proc.stderr.startswith(
        f"stiffmap: error: --scheduler: cannot reach the Dask scheduler at {address}: {problem}"
    )
