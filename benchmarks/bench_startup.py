"""How fast stiffmap starts, beside a baseline revision, in one run.

Run ``python benchmarks/bench_startup.py`` (``--baseline e3fdea5``, the revision before the
lazy start, by default; ``--repeats 5``). The baseline's sources are extracted with
``git archive`` into ``/tmp/stiffmap-startup-REV`` (kept, so that its Numba cache stays warm for
the next run); both code bases run with the same interpreter, each with its ``src`` first on
``PYTHONPATH``. Every command runs once untimed per code base (the warm cache: bytecode, Numba's
kernels, the page cache), then ``--repeats`` times, the two code bases interleaved. Printed:
the median wall time and CPU time (user + system; the hypervisor's stolen time and the other
jobs' share of the cores do not count in it) of each command and, for ``import stiffmap``,
the median peak resident memory of the process (``ru_maxrss`` of that child, ``os.wait4``).

The commands: ``python -c pass`` (the interpreter's own start, the floor), ``python -c
"import stiffmap"``, the console script's ``stiffmap --help``, ``stiffmap robots``,
``stiffmap evaluate --at -400 1300 900`` (the built-in study's first case at its first
position) and the built-in ``stiffmap study --out TMP --force``.
"""

from __future__ import annotations

import argparse
import io
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# The console script as pip writes it, run by this interpreter so that PYTHONPATH decides
# which sources it imports.
CONSOLE = "import sys; from stiffmap.cli import command; sys.argv[0] = 'stiffmap'; command()"


def baseline_tree(rev: str) -> Path:
    """The sources of revision ``rev`` (``git archive``; the repository is only read)."""
    tree = Path(tempfile.gettempdir()) / f"stiffmap-startup-{rev}"
    if not (tree / "src" / "stiffmap").is_dir():
        archive = subprocess.run(
            ["git", "-C", str(ROOT), "archive", "--format=tar", rev, "src"],
            capture_output=True, check=True,
        ).stdout  # fmt: skip
        with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
            tar.extractall(tree, filter="data")
    return tree


def run(src: Path, args: list[str], cwd: Path) -> tuple[float, float, int]:
    """Wall time (s), CPU time (user + system, s) and peak resident memory (KiB) of
    ``python ARGS`` with ``src`` first on the path; fails on a nonzero exit."""
    env = {**os.environ, "PYTHONPATH": str(src)}
    start = time.perf_counter()
    proc = subprocess.Popen(
        [sys.executable, *args], cwd=cwd, env=env,
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    _, status, usage = os.wait4(proc.pid, 0)
    seconds = time.perf_counter() - start
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"{src}: python {' '.join(args)} exited with {proc.returncode}")
    return seconds, usage.ru_utime + usage.ru_stime, usage.ru_maxrss


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--baseline", default="e3fdea5", help="git revision to compare with")
    parser.add_argument("--repeats", type=int, default=5, help="timed runs per command")
    opts = parser.parse_args()
    trees = {f"before ({opts.baseline})": baseline_tree(opts.baseline) / "src", "now": ROOT / "src"}
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        commands = {
            "python -c pass": ["-c", "pass"],
            "import stiffmap": ["-c", "import stiffmap"],
            "stiffmap --help": ["-c", CONSOLE, "--help"],
            "stiffmap robots": ["-c", CONSOLE, "robots"],
            "stiffmap evaluate (built-in, warm)": [
                "-c", CONSOLE, "evaluate", "--at", "-400", "1300", "900",
            ],
            "stiffmap study (built-in, warm)": [
                "-c", CONSOLE, "study", "--out", str(work / "out"), "--force",
            ],
        }  # fmt: skip
        print(f"{sys.executable}, {opts.repeats} runs each after one untimed, interleaved")
        print(f"| command | {' | '.join(trees)} | now / before |")
        print("|---|" + "---|" * (len(trees) + 1))
        for name, args in commands.items():
            times: dict[str, list[float]] = {label: [] for label in trees}
            cpu: dict[str, list[float]] = {label: [] for label in trees}
            rss: dict[str, list[int]] = {label: [] for label in trees}
            for src in trees.values():
                run(src, args, work)
            for _ in range(opts.repeats):
                for label, src in trees.items():
                    seconds, cpu_seconds, kib = run(src, args, work)
                    times[label].append(seconds)
                    cpu[label].append(cpu_seconds)
                    rss[label].append(kib)
            med = [statistics.median(times[label]) for label in trees]
            med_cpu = [statistics.median(cpu[label]) for label in trees]
            cells = [f"{m:.2f} s (CPU {c:.2f} s)" for m, c in zip(med, med_cpu, strict=True)]
            if name == "import stiffmap":
                mib = [statistics.median(rss[label]) / 1024 for label in trees]
                cells = [f"{c}, {m:.0f} MiB" for c, m in zip(cells, mib, strict=True)]
            ratios = f"{med[-1] / med[0]:.2f} (CPU {med_cpu[-1] / med_cpu[0]:.2f})"
            print(f"| `{name}` | {' | '.join(cells)} | {ratios} |")


if __name__ == "__main__":
    main()
