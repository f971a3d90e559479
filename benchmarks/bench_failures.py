"""How fast refusals are: inputs that once hung or waited, timed here instead of in tests.

- ``read_gcode`` of a 1 MB line of comment brackets (was a quadratic regular expression:
  about half an hour); refused with "a '(' comment is not closed".
- ``connect(scheduler=...)`` to a port where no Dask scheduler listens; refused with
  "cannot reach the Dask scheduler".

Each is run ``--repeats`` times; the median and the runs are printed.

Run: ``.venv/bin/python benchmarks/bench_failures.py`` (under a minute).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import stiffmap
from stiffmap.distributed import connect
from stiffmap.errors import InputError

BRACKET_LINES = {
    "1e6 x '('": b"(" * 1_000_000,
    "G1 X1 + 5e5 x '()' + '('": b"G1 X1 " + b"()" * 500_000 + b"(",
    "5e5 x '(;'": b"(;" * 500_000,
}


def refused(call: Callable[[], object], repeats: int) -> list[float]:
    """Wall times (s) of ``call``, which must raise InputError each time."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        try:
            call()
        except InputError:
            times.append(time.perf_counter() - start)
        else:
            raise SystemExit("expected an InputError")
    return times


def unreachable_scheduler() -> None:
    with connect(scheduler="tcp://127.0.0.1:1"):
        pass


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        for name, line in BRACKET_LINES.items():
            path = Path(folder) / "brackets.gcode"
            path.write_bytes(line + b"\n")
            times = refused(lambda path=path: stiffmap.read_gcode(path), args.repeats)
            print(f"read_gcode, {name}: median {statistics.median(times):.3f} s  {times}")
    times = refused(unreachable_scheduler, args.repeats)
    print(f"connect to tcp://127.0.0.1:1: median {statistics.median(times):.3f} s  {times}")


if __name__ == "__main__":
    main()
