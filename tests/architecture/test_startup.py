"""What starting stiffmap loads: ``import stiffmap`` and ``stiffmap --help`` import none of the
heavy packages (the figures', the tables', the compiler's, the cluster's), ``stiffmap robots``
none but NumPy, and the paper's equations come without the compiled engine. Which modules, not
how long: the time is measured in ``benchmarks/bench_startup.py``."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = ("matplotlib", "plotly", "pandas", "numba", "scipy", "dask", "distributed", "PIL")

# Runs the rest of the command line as the console script would, then prints the top-level
# packages loaded, as JSON on the last line of stderr (``--help`` exits inside argparse).
PROBE = """
import atexit, json, sys
atexit.register(lambda: print(json.dumps(sorted({m.split(".")[0] for m in sys.modules})),
                              file=sys.stderr))
"""
CONSOLE = "from stiffmap.cli import command; sys.argv = ['stiffmap', *sys.argv[1:]]; command()"


def loaded(code: str, *args: str) -> tuple[set[str], str]:
    """The top-level packages loaded by ``code`` run with ``args``, and its stdout."""
    proc = subprocess.run(
        [sys.executable, "-c", PROBE + code, *args],
        capture_output=True, text=True, check=False, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    return set(json.loads(proc.stderr.splitlines()[-1])), proc.stdout


def test_import_stiffmap_loads_nothing_heavy() -> None:
    packages, _ = loaded("import stiffmap")
    assert "stiffmap" in packages
    assert [p for p in HEAVY if p in packages] == []
    assert "numpy" not in packages


@pytest.mark.parametrize("args", [["--help"], ["--version"]])
def test_the_command_lines_help_loads_nothing_heavy(args: list[str]) -> None:
    packages, out = loaded(CONSOLE, *args)
    assert "stiffmap" in out  # it did answer
    assert [p for p in HEAVY if p in packages] == []
    assert "numpy" not in packages


def test_robots_loads_numpy_only() -> None:
    packages, out = loaded(CONSOLE, "robots")
    assert out.startswith("abb-irb2400: ")
    assert [p for p in HEAVY if p in packages] == []


def test_the_equations_come_without_the_engine() -> None:
    code = "import stiffmap; stiffmap.to_si; stiffmap.stiffness.paper_index"
    packages, _ = loaded(code)
    assert {"numpy", "stiffmap"} <= packages
    assert [p for p in HEAVY if p in packages] == []


def test_a_command_that_draws_loads_what_it_draws_with() -> None:
    # The probe sees a heavy package when one is loaded: ``robot show --help`` builds the
    # parser of a command whose module imports matplotlib.
    packages, out = loaded(CONSOLE, "robot", "show", "--help")
    assert "usage: stiffmap robot show" in out
    assert "matplotlib" in packages
