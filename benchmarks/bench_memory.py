"""Peak memory and wall time of two large runs of the ``stiffmap`` command, measured with
``/usr/bin/time -v``:

1. a study on a 1,000,000-line G-code file (one placement, every line a turning point);
2. a study of 1,000,000 placements of the paper's small zigzag (48 turning points each);
3. with ``--lines 10000000``, the G-code study of 1. on that many lines (10⁷ turning points,
   a 307 MB file) instead of 1,000,000.

Run: ``.venv/bin/python benchmarks/bench_memory.py [--lines N]`` (takes a few minutes). It
prints one line per run: seconds, peak resident memory (MB), and the size of the inputs.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
from pathlib import Path

STUDY = """
[robot]
preset = "nachi-sc300f-02"
[evaluation]
secondary_index = "none"
[[study]]
name = "{name}"
angles = [0]
[study.path]
{path}
[study.placements]
{placements}
"""
ZIGZAG = (
    'kind = "zigzag"\nlength = 100.0\nwidth = 100.0\nheight = 30.0\nlayer = 10.0\n'
    "track_width = 20.0\noverlap = 0.3"
)


def write_gcode(path: Path, lines: int) -> None:
    """A serpentine of ``lines`` G1 moves, alternately along x and y (a 90° corner at every
    line), 4,000 moves a layer, 0.2 mm layers, within ±100 mm."""
    xs = (100.0, 100.0, -100.0, -100.0)
    with open(path, "w") as handle:
        handle.write("G21 G90\nG0 X-100 Y-100 Z0\n")
        for k in range(lines - 2):
            layer, step = divmod(k, 4000)
            y = -100.0 + 0.1 * ((step + 1) // 2)
            handle.write(f"G1 X{xs[step % 4]:.1f} Y{y:.2f} Z{0.2 * layer:.1f} F3000\n")


def measure(args: list[str]) -> tuple[float, float]:
    """``(seconds, peak RSS in MB)`` of a command."""
    proc = subprocess.run(["/usr/bin/time", "-v", *args], capture_output=True, text=True)
    if proc.returncode != 0:
        sys.exit(f"{' '.join(args)} failed:\n{proc.stderr[-3000:]}")
    rss = float(re.search(r"Maximum resident set size \(kbytes\): (\d+)", proc.stderr)[1])
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", proc.stderr)[1]
    seconds = sum(float(p) * 60**i for i, p in enumerate(reversed(wall.split(":"))))
    return seconds, rss / 1024


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lines", type=int, default=1_000_000, help="G-code lines")
    lines = parser.parse_args().lines
    stiffmap = str(Path(sys.executable).with_name("stiffmap"))
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        gcode = tmp / "big.gcode"
        write_gcode(gcode, lines)
        study = tmp / "gcode.toml"
        study.write_text(
            STUDY.format(
                name=f"gcode-{lines}",
                path=f'kind = "gcode"\nfile = "{gcode}"',
                placements='kind = "list"\npositions = [[0.0, 1500.0, 900.0]]',
            )
        )
        seconds, mb = measure([stiffmap, "study", str(study), "--out", str(tmp / "o1")])
        size = gcode.stat().st_size / 1e6
        print(f"G-code, {lines:,} lines ({size:.0f} MB), 1 placement: {seconds:.1f} s, "
              f"peak RSS {mb:.0f} MB")  # fmt: skip

        study = tmp / "dense.toml"
        # 100 x 100 x 100 cubes of 8 mm = 1,000,000 placements.
        study.write_text(
            STUDY.format(
                name="dense-1e6",
                path=ZIGZAG,
                placements='kind = "grid"\nx = [-400.0, 400.0]\ny = [1300.0, 2100.0]\n'
                "z = [800.0, 1600.0]\ncube = 8.0",
            )
        )
        seconds, mb = measure([stiffmap, "study", str(study), "--out", str(tmp / "o2")])
        print(f"1,000,000 placements x 48 turning points: {seconds:.1f} s, peak RSS {mb:.0f} MB")


if __name__ == "__main__":
    main()
