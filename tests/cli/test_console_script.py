"""The ``stiffmap`` console script: ``main``'s exit code, with the heap frozen before exit."""

from __future__ import annotations

import subprocess
import sys
from importlib.metadata import entry_points

# The console script's function, with gc.freeze reporting when it is called.
PROBE = """
import gc, sys
from stiffmap import cli

real_freeze = gc.freeze

def freeze():
    print("heap frozen", flush=True)
    real_freeze()

gc.freeze = freeze
sys.argv = ["stiffmap", *sys.argv[1:]]
cli.command()
"""


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", PROBE, *args], capture_output=True, text=True, check=False
    )


def test_it_exits_with_mains_code_after_freezing_the_heap() -> None:
    ok = run("robots")
    assert ok.returncode == 0, ok.stderr
    lines = ok.stdout.splitlines()
    assert any(line.startswith("nachi-sc300f-02") for line in lines)
    assert lines[-1] == "heap frozen"  # after main's output, once
    assert lines.count("heap frozen") == 1
    bad = run("study", "/nonexistent/study.toml")
    assert bad.returncode == 2
    assert "no such study file" in bad.stderr
    assert bad.stdout.splitlines()[-1] == "heap frozen"


def test_the_installed_script_is_command() -> None:
    (script,) = [e for e in entry_points(group="console_scripts") if e.name == "stiffmap"]
    assert script.value == "stiffmap.cli:command"
