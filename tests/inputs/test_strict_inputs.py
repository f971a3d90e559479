"""Strict numbers and bounded parsing (issue 26, items 2 and 5): plain decimals only in CSV
values, per-point load files read line by line under a memory ceiling.

The memory-bound cases run in a child process under ``RLIMIT_AS`` = 1 GiB (the address-space
ceiling of ``ulimit -v``); importing NumPy and stiffmap fits under it (about 0.3 GB).
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from stiffmap.errors import InputError
from stiffmap.paths.processload import read_point_loads
from stiffmap.validate import decimal

CEILING = 1 << 30


def run_capped(code: str, *args: str) -> subprocess.CompletedProcess[str]:
    """``code`` in a child Python under a 1 GiB address-space ceiling; it prints its peak RSS
    (``VmHWM``: ``ru_maxrss`` keeps the forking parent's peak across ``exec``)."""
    prelude = textwrap.dedent(f"""
        import resource, sys
        resource.setrlimit(resource.RLIMIT_AS, ({CEILING}, {CEILING}))
    """)
    coda = (
        "\nprint('peak', 1024 * int(next(line for line in open('/proc/self/status')"
        " if line.startswith('VmHWM:')).split()[1]))\n"
    )
    return subprocess.run(
        [sys.executable, "-c", prelude + textwrap.dedent(code) + coda, *args],
        capture_output=True, text=True, timeout=300, env=os.environ.copy(),
    )  # fmt: skip


@pytest.mark.parametrize(
    "text", ["1_000", "0x10", "0o17", "0b1", "infinity", "Infinity", "+infinity", "١٢", "１",
             "1__0", "1e", "e3", ".", "1.2.3", "--1", "1e3.5", ""],
)  # fmt: skip
def test_decimal_refuses_what_only_python_reads(text: str) -> None:
    with pytest.raises(ValueError):
        decimal(text)


@pytest.mark.parametrize(
    ("text", "value"),
    [("1000", 1000.0), ("-2.5", -2.5), ("1.5e3", 1500.0), (" 1E-3 ", 1e-3), (".5", 0.5),
     ("5.", 5.0), ("+7", 7.0), ("-0", 0.0), ("1e999", float("inf"))],
)  # fmt: skip
def test_decimal_reads_the_documented_syntax(text: str, value: float) -> None:
    assert decimal(text) == value


LOADS = "# frame = base\npoint,fx_N,fy_N,fz_N\n1,0,0,-10\n2,0,0,{}\n"


@pytest.mark.parametrize(
    ("value", "problem"),
    [("1_000", "fz_N: expected a plain decimal number such as 1000, -2.5 or 1.5e3, got '1_000'"),
     ("0x10", "fz_N: expected a number, got '0x10'"),
     ("inf", "fz_N: expected a finite number, got 'inf'")],
)  # fmt: skip
def test_a_point_load_value_in_another_syntax_is_refused(tmp_path, value, problem) -> None:
    path = tmp_path / "loads.csv"
    path.write_text(LOADS.format(value))
    with pytest.raises(InputError) as info:
        read_point_loads(path, 2)
    assert str(info.value) == f"{path}: line 4: {problem}"


def test_a_point_load_file_reads_as_before(tmp_path) -> None:
    path = tmp_path / "loads.csv"
    path.write_text("point,fx_N,fy_N,fz_N,mx_Nmm,my_Nmm,mz_Nmm,frame\n"
                    "2,1,2,3,4,5,6,tool\n\n1,-1,-2,-3,0,0,1.5e3,tool\n")  # fmt: skip
    loads = read_point_loads(path, 2)
    assert loads.frame == "tool"
    assert loads.wrench.tolist() == [[-1, -2, -3, 0, 0, 1500], [1, 2, 3, 4, 5, 6]]
    path.write_text("point,fx_N,fy_N,fz_N,frame\n1,1,2,3,tool\n2,1,2,3,base\n")
    with pytest.raises(InputError, match=r"line 3: frame: expected one frame for every row, got "
                       "base, tool"):  # fmt: skip
        read_point_loads(path, 2)


def test_an_800_mb_point_load_file_is_refused_at_its_bad_line_under_1_gib(tmp_path) -> None:
    """Line 4 is bad and 800 MB follow (a sparse file): the refusal comes from reading four
    lines, not the file, under the 1 GiB ceiling (before: read whole, 19 GB)."""
    path = tmp_path / "loads.csv"
    path.write_text(LOADS.format("x"))
    os.truncate(path, 800 << 20)
    done = run_capped(
        """
        from stiffmap.errors import InputError
        from stiffmap.paths.processload import read_point_loads
        try:
            read_point_loads(sys.argv[1], 1000)
        except InputError as exc:
            print(exc)
        """,
        str(path),
    )
    assert done.returncode == 0, done.stderr
    message, peak = done.stdout.splitlines()
    assert message == f"{path}: line 4: fz_N: expected a number, got 'x'"
    assert int(peak.split()[1]) < 512 << 20


def test_an_800_mb_point_load_line_is_refused_in_one_line(tmp_path) -> None:
    path = tmp_path / "loads.csv"
    with open(path, "wb") as handle:
        handle.write(b"# frame = base\npoint,fx_N,fy_N,fz_N\n1,")
        handle.truncate(800 << 20)
    with pytest.raises(InputError) as info:
        read_point_loads(path, 1)
    assert (
        str(info.value) == f"{path}: line 3: longer than 1048576 bytes: not a point load CSV file"
    )


def run_cli_warnings_as_errors(*args: str) -> subprocess.CompletedProcess[str]:
    """The command line with every NumPy RuntimeWarning made an error (a traceback)."""
    return subprocess.run(
        [sys.executable, "-W", "error::RuntimeWarning", "-c",
         "import sys; from stiffmap.cli import main; sys.exit(main())", *args],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip


BAD = Path(__file__).parents[1] / "data" / "bad"


def test_no_runtime_warning_for_refused_inputs_on_the_command_line(tmp_path: Path) -> None:
    """``rpy="inf 0 0"`` in a URDF, ``--tool-angle inf``, ``sigma 1e-300`` in a measurement
    file: one line and exit 2, with RuntimeWarnings as errors."""
    from urdf_writer import nachi_urdf

    urdf = nachi_urdf(tmp_path / "nachi.urdf")
    urdf.write_text(urdf.read_text().replace('rpy="0.0 -0.0 0.7"', 'rpy="inf 0 0"', 1))
    cases = [
        (("robot", "show", str(urdf), "--out", str(tmp_path / "r.png"), "--stiffness-file",
          str(tmp_path / "none.toml")),
         f"{urdf}: joint 'mount': <origin rpy>: expected 3 finite numbers (plain decimals), "
         "got 'inf 0 0'"),
        (("evaluate", str(BAD / "seeds" / "study.toml"), "--at", "1200", "0", "500",
          "--tool-angle", "inf"), "argument: tool angle: expected a finite angle, got inf"),
        (("identify", "nachi-sc300f-02", str(BAD / "measurements-tiny-sigma.csv"), "--out",
          str(tmp_path / "id")),
         f"{BAD / 'measurements-tiny-sigma.csv'}: line 4, column sigma_mm: expected a standard "
         "deviation ≥ 1e-12, got 1e-300"),
    ]  # fmt: skip
    for args, message in cases:
        done = run_cli_warnings_as_errors(*args)
        assert (done.returncode, done.stderr.strip()) == (2, f"stiffmap: error: {message}")
