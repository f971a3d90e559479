"""Interrupted and concurrent runs: no half-written file, a clear message, no corruption."""

from __future__ import annotations

import fcntl
import os
import pty
import re
import select
import signal
import struct
import subprocess
import sys
import termios
import time
from pathlib import Path

import pytest

from stiffmap.cli import main
from stiffmap.errors import InputError
from stiffmap.report import LOCK_NAME, atomic_write, output_folder
from stiffmap.study import load_study, run_study

from conftest import zigzag_study

DENSE = zigzag_study("dense", angles=(0, 90, 180, 270), cube=4.0)


def _small(tmp_path: Path) -> Path:
    # 16 cubes × 4 angles × 48 points: above the engine's PARALLEL_MIN, so that running it
    # compiles (or loads) the parallel kernel the dense study uses.
    path = tmp_path / "small.toml"
    path.write_text(DENSE.replace("cube = 4.0", "cube = 200.0"))
    return path


def test_atomic_write_interrupted_leaves_old_file_and_no_temporary(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "results.csv"
    target.write_text("old")

    def interrupted(*args: object) -> None:
        raise KeyboardInterrupt("Ctrl-C in os.replace")

    monkeypatch.setattr(os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt, match=r"Ctrl-C in os\.replace"):
        atomic_write(target, "new contents")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["results.csv"]


def test_a_second_run_into_a_held_folder_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    with output_folder(out, force=False):
        assert main(["study", "--out", str(out), "--force"]) == 2
        err = capsys.readouterr().err
        assert "another stiffmap run is writing into this folder" in err
        assert err.count("\n") == 1
        with pytest.raises(InputError, match="another stiffmap run"):
            with output_folder(out, force=True):
                pass
    # Released: the lock file alone does not make the folder "not empty".
    assert [p.name for p in out.iterdir()] == [LOCK_NAME]
    with output_folder(out, force=False):
        pass


def _read_until(fd: int, pattern: re.Pattern[str], seen: list[str], limit_s: float) -> bool:
    """Read ``fd`` into ``seen`` until ``pattern`` matches the text (True), EOF or a safety
    limit that only stops a hang (False)."""
    deadline = time.monotonic() + limit_s
    while time.monotonic() < deadline:
        if pattern.search("".join(seen)):
            return True
        ready, _, _ = select.select([fd], [], [], 1.0)
        if ready:
            try:
                chunk = os.read(fd, 4096)
            except OSError:  # the child closed the terminal
                return bool(pattern.search("".join(seen)))
            if not chunk:
                return bool(pattern.search("".join(seen)))
            seen.append(chunk.decode(errors="replace"))
    return False


def test_ctrl_c_during_a_study_says_what_was_done_and_writes_nothing(tmp_path: Path) -> None:
    # Compile (or load) the kernel first, so the signal lands in the evaluation itself.
    run_study(load_study(_small(tmp_path)))
    study = tmp_path / "dense.toml"
    study.write_text(DENSE)  # 2e6 cubes × 4 angles × 48 points: minutes of work
    out = tmp_path / "out"
    # stderr on a terminal, so the progress bar is drawn: the signal is sent once the bar
    # shows evaluations done, i.e. inside the evaluation.
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))  # 100 columns
    proc = subprocess.Popen(
        [sys.executable, "-m", "stiffmap.cli", "study", str(study), "--out", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=slave,
        # A test run started in the background has SIGINT ignored, and a child inherits that.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    os.close(slave)
    seen: list[str] = []
    try:
        started = re.compile(r"evaluating: +\d+%\|[^|]*\| *[1-9][0-9.]*[kMG]?/")
        assert _read_until(master, started, seen, limit_s=300), "".join(seen)
        proc.send_signal(signal.SIGINT)
        _read_until(master, re.compile(r"half-written\)"), seen, limit_s=300)
        assert proc.wait(timeout=300) == 130, "".join(seen)
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(master)
    stderr = "".join(seen)
    done = re.search(r"stiffmap: interrupted after ([\d,]+) of ([\d,]+) pose evaluations; "
                     r"nothing was written \(no file is half-written\)", stderr)  # fmt: skip
    assert done, stderr
    n_done, total = (int(g.replace(",", "")) for g in done.groups())
    assert total == (800 // 4) * (400 // 4) * (400 // 4) * 4 * 48  # 4 mm cubes, 4 angles, 48 points
    assert 0 < n_done < total
    assert "Traceback" not in stderr
    assert sorted(p.name for p in out.iterdir()) == [LOCK_NAME]
