"""The ``stiffmap`` console script: ``main``'s exit code, run with the cyclic garbage collector
off and the heap frozen before exit."""

from __future__ import annotations

import subprocess
import sys
from importlib.metadata import entry_points
from pathlib import Path

# The console script's function, with gc.freeze reporting when it is called and main reporting
# the collector's state.
PROBE = """
import gc, sys
from stiffmap import cli

real_freeze = gc.freeze
real_main = cli.main

def main():
    print("collector", "on" if gc.isenabled() else "off", flush=True)
    return real_main()

cli.main = main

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
    assert lines[0] == "collector off"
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


def test_a_cluster_run_turns_the_collector_back_on(tmp_path: Path) -> None:
    # The cluster is refused at once; what matters is the collector's state on connecting.
    probe = PROBE.replace(
        "cli.main = main",
        "cli.main = main\n"
        "from stiffmap.cli import study\n"
        "from stiffmap.errors import InputError\n"
        "def connect(*args, **kwargs):\n"
        "    print('connecting, collector', 'on' if gc.isenabled() else 'off', flush=True)\n"
        "    raise InputError('--scheduler', None, 'refused by the probe')\n"
        "study.connect = connect",
    )
    proc = subprocess.run(
        [sys.executable, "-c", probe, "study", "--scheduler", "tcp://127.0.0.1:1"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2, proc.stderr
    assert "refused by the probe" in proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0] == "collector off"
    assert "connecting, collector on" in lines


def test_python_m_runs_the_command() -> None:
    # ``python -m stiffmap`` and ``python -m stiffmap.cli`` are the command, exit code included.
    for module in ("stiffmap", "stiffmap.cli"):
        ok = subprocess.run([sys.executable, "-m", module, "robots"], capture_output=True,
                            text=True, check=False)  # fmt: skip
        assert ok.returncode == 0, ok.stderr
        assert ok.stdout.startswith("abb-irb2400: ")
        bad = subprocess.run([sys.executable, "-m", module, "robot", "show", "nosuchname"],
                             capture_output=True, text=True, check=False)  # fmt: skip
        assert bad.returncode == 2
        assert bad.stderr.startswith("stiffmap: error: nosuchname: ")
