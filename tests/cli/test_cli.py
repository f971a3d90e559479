"""The command line: every command, its help, and one-line errors for user mistakes."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import stiffmap
from hand_routes import by_hand
from stiffmap.cli import main
from stiffmap.paths.toolpath import zigzag

NACHI = stiffmap.Robot.preset("nachi-sc300f-02")
SMALL_PATH = zigzag(100.0, 100.0, 30.0, 10.0, 20.0, 0.3).turning_points  # the paper's small path


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit, match=r"^0$") as info:
        main(["--version"])
    assert info.value.code == 0
    assert stiffmap.__version__ in capsys.readouterr().out


@pytest.mark.parametrize(
    "args", [[], ["study"], ["evaluate"], ["robots"], ["robot"], ["robot", "show"]]
)
def test_help_of_every_command(args: list[str]) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "stiffmap.cli", *args, "--help"], capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr
    assert "usage: stiffmap" in proc.stdout


def test_print_default_round_trips(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["study", "--print-default"]) == 0
    text = capsys.readouterr().out
    path = tmp_path / "copy.toml"
    path.write_text(text)
    from stiffmap.study import load_study

    assert [c.name for c in load_study(path).cases] == ["paper-small", "paper-large"]


def test_study_writes_outputs_and_refuses_to_overwrite(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    assert main(["study", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "paper-small: best position" in text and "paper-large: best position" in text
    assert "spread across angles" in text and "evaluated in" in text
    # The best placement printed is the table's, and its value is the NumPy hand route's.
    table = pd.read_csv(out / "results.csv")
    small = table[table["study"] == "paper-small"]
    best = re.search(r"paper-small: best position (\d+) at \(([-\d.]+), ([-\d.]+), ([-\d.]+)\) "
                     r"mm, angle ([-\d.]+) deg, value ([\d.e+]+)", text)  # fmt: skip
    assert best is not None, text
    row = small.loc[small["value"].idxmax()]
    assert int(best[1]) == row["position"] and float(best[5]) == row["angle_deg"]
    at = [float(best[k]) for k in (2, 3, 4)]
    np.testing.assert_allclose(at, row[["x", "y", "z"]].to_numpy(float))
    values, _ = by_hand(NACHI, SMALL_PATH, at, float(best[5]), 0.0)
    # The summary prints 4 significant digits: half a unit of the last.
    assert float(best[6]) == pytest.approx(values.sum(), rel=5e-4)
    assert row["value"] == pytest.approx(values.sum(), rel=1e-9)
    assert "paper-small" in (out / "report.html").read_text()
    assert main(["study", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pass --force" in err
    assert main(["study", "--out", str(out), "--force"]) == 0


def test_user_mistakes_give_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[robot]\npreset = 3\n")
    assert main(["study", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("stiffmap: error: ") and err.count("\n") == 1
    assert "robot.preset: expected a string" in err
    assert "Traceback" not in err
    assert main(["evaluate", "--at", "0", "1500", "1000", "--study", "nope"]) == 2
    assert "expected one of paper-small, paper-large" in capsys.readouterr().err
    with pytest.raises(InputErrorType, match=r"robot\.preset: expected a string"):
        main(["--debug", "study", str(bad)])


InputErrorType = stiffmap.InputError


def test_robots_and_robot_show(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    for name in stiffmap.presets():
        assert name in out
    png = tmp_path / "nachi.png"
    assert main(["robot", "show", "nachi-sc300f-02", "--png", str(png)]) == 0
    out = capsys.readouterr().out
    assert "1070.0" in out and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["robot", "show", "no-such-robot"]) == 2


def test_study_on_a_local_dask_cluster_matches_the_local_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    local, cluster = tmp_path / "local", tmp_path / "cluster"
    assert main(["study", "--out", str(local)]) == 0
    assert main(["study", "--out", str(cluster), "--workers", "2"]) == 0
    assert (cluster / "results.csv").read_bytes() == (local / "results.csv").read_bytes()
    capsys.readouterr()
    assert main(["study", "--out", str(tmp_path / "x"), "--scheduler", "tcp://127.0.0.1:1"]) == 2
    err = capsys.readouterr().err
    assert "cannot reach the Dask scheduler at tcp://127.0.0.1:1" in err and err.count("\n") == 1


def test_closed_pipe_is_not_a_traceback() -> None:
    """``stiffmap robots | head -1``: the reader closes the pipe before stiffmap writes."""
    exe = Path(sys.executable).with_name("stiffmap")
    proc = subprocess.Popen([exe, "robots"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()  # before the interpreter has even started
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141
    assert err == ""
