"""Points CSV reader and writer."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stiffmap.errors import InputError
from stiffmap.paths import read_gcode, read_points_csv, write_points_csv
from stiffmap.paths.toolpath import Toolpath, turning_points, zigzag


def write(tmp_path: Path, text: str | bytes, name: str = "points.csv") -> Path:
    path = tmp_path / name
    if isinstance(text, str):
        path.write_text(text, encoding="utf-8")
    else:
        path.write_bytes(text)
    return path


def error_of(tmp_path: Path, text: str | bytes) -> InputError:
    path = write(tmp_path, text)
    with pytest.raises(InputError, match=f"^{re.escape(str(path))}: ") as err:
        read_points_csv(path)
    assert str(err.value).startswith(str(path))
    assert "\n" not in str(err.value)
    return err.value


def test_reads_points_and_finds_turning_points(tmp_path: Path) -> None:
    path = read_points_csv(write(tmp_path, "x,y,z\n0,0,0\n5,0,0\n10,0,0\n10,10,0\n\n"))
    np.testing.assert_array_equal(path.points, [[0, 0, 0], [5, 0, 0], [10, 0, 0], [10, 10, 0]])
    np.testing.assert_array_equal(path.run_starts, [0])
    np.testing.assert_array_equal(path.turning_index, [0, 2, 3])
    assert path.tool_axis is None
    assert path.source == str(tmp_path / "points.csv")


def test_columns_in_any_order_case_and_spaces(tmp_path: Path) -> None:
    text = " K , Z,x ,i,Y,j\n1, 3, 1, 0, 2, 0\n0.6,6,4,0.8,5,0\n"
    path = read_points_csv(write(tmp_path, text))
    np.testing.assert_array_equal(path.points, [[1, 2, 3], [4, 5, 6]])
    np.testing.assert_array_equal(path.tool_axis, [[0, 0, 1], [0.8, 0, 0.6]])
    assert not path.tool_axis.flags.writeable


def test_a_zigzag_round_trips_and_matches_its_gcode(tmp_path: Path) -> None:
    zz = zigzag(100, 100, 30, 10, 20, 0.3)
    file = tmp_path / "zigzag.csv"
    write_points_csv(file, zz)
    back = read_points_csv(file)
    np.testing.assert_array_equal(back.points, zz.points)
    np.testing.assert_array_equal(back.turning_index, zz.turning_index)
    gcode = tmp_path / "zigzag.gcode"
    gcode.write_text("G1\n" + "".join(f"X{x} Y{y} Z{z}\n" for x, y, z in zz.points.tolist()))
    via_gcode = read_gcode(gcode)
    np.testing.assert_array_equal(via_gcode.points[1:], back.points)  # G-code starts at origin


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), with_axis=st.booleans(), n=st.integers(2, 50))
def test_round_trip_is_exact(tmp_path_factory, seed: int, with_axis: bool, n: int) -> None:
    rng = np.random.default_rng(seed)
    pts = rng.normal(scale=10.0 ** rng.integers(-3, 4), size=(n, 3))
    axis = None
    if with_axis:
        axis = rng.normal(size=(n, 3))
        axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    original = Toolpath.from_polyline(pts, tool_axis=axis)
    file = tmp_path_factory.mktemp("csv") / "round.csv"
    write_points_csv(file, original)
    back = read_points_csv(file)
    np.testing.assert_array_equal(back.points, original.points)
    if with_axis:
        np.testing.assert_array_equal(back.tool_axis, original.tool_axis)
    else:
        assert back.tool_axis is None
    index, before, after = turning_points(pts)
    np.testing.assert_array_equal(back.turning_index, index)
    np.testing.assert_array_equal(back.direction_before, before)
    np.testing.assert_array_equal(back.direction_after, after)


def test_writer_refuses_several_runs(tmp_path: Path) -> None:
    path = Toolpath.from_polyline(np.eye(4, 3), run_starts=[0, 2])
    with pytest.raises(InputError, match="one continuous run, this toolpath has 2"):
        write_points_csv(tmp_path / "x.csv", path)


def test_writer_reports_an_unwritable_path(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="cannot write the file"):
        write_points_csv(tmp_path / "missing" / "x.csv", zigzag(10, 10, 1, 1, 5, 0))


@pytest.mark.parametrize(
    ("text", "location", "match"),
    [
        ("", None, "the file is empty: expected a header naming the columns x,y,z"),
        ("\n\n", None, "the file is empty"),
        ("1,2,3\n4,5,6\n", "line 1", "no header: expected a header"),
        ("x,y\n1,2\n", "line 1", "missing column z"),
        ("x,y,z,w\n1,2,3,4\n", "line 1", "unknown column 'w' (column 4)"),
        ("x,y,z,\n1,2,3,\n", "line 1", "unknown column '' (column 4)"),
        ("x,y,z,x\n1,2,3,4\n", "line 1", "column 'x' is named twice"),
        ("x,y,z,i,j\n1,2,3,0,0\n", "line 1", "i, j, k must be given together"),
        ("x,y,z\n", None, "no data rows"),
        ("x,y,z\n1,2,3\n1,2\n", "line 3", "expected 3 values (x,y,z), got 2"),
        ("x,y,z\n1,2,3\n1,abc,3\n", "line 3, column y", "expected a finite number, got 'abc'"),
        ("x,y,z\n1,2,3\n1,2,\n", "line 3, column z", "expected a finite number, got ''"),
        ("x,y,z\n1,2,nan\n1,2,3\n", "line 2, column z", "got 'nan'"),
        ("x,y,z\n1,2,3\n1,-inf,3\n", "line 3, column y", "got '-inf'"),
        ("x,y,z,i,j,k\n0,0,0,0,0,1\n1,0,0,0,0,1.01\n", "line 3, columns i,j,k", "unit tool"),
        ("x,y,z\n1,2,3\n", None, "does not move"),
        ("x,y,z\n1,2,3\n1,2,3\n", None, "does not move"),
    ],
)
def test_bad_files_name_line_and_column(
    tmp_path: Path, text: str, location: str | None, match: str
) -> None:
    err = error_of(tmp_path, text)
    assert err.location == location
    assert match in err.problem


def test_tool_axis_tolerance(tmp_path: Path) -> None:
    ok = 1 + 0.9e-6
    path = read_points_csv(write(tmp_path, f"x,y,z,i,j,k\n0,0,0,0,0,{ok}\n1,0,0,1,0,0\n"))
    assert path.tool_axis[0, 2] == ok


@pytest.mark.parametrize(
    ("data", "match"),
    [
        (b"x,y,z\n1,2,3\n\x00\x00\x00\n", "line 3: not a text file: it holds NUL bytes"),
        (b"x,y,z\n1,2,3\n4,5,\xff\n", "line 3: not a text file: bytes that are not UTF-8"),
        (b'x,y,z\n1,2,"3\n', "not a CSV line"),
    ],
)
def test_binary_and_broken_files(tmp_path: Path, data: bytes, match: str) -> None:
    assert match in str(error_of(tmp_path, data))


def test_bom_and_crlf(tmp_path: Path) -> None:
    path = read_points_csv(write(tmp_path, b"\xef\xbb\xbfx,y,z\r\n0,0,0\r\n1,0,0\r\n"))
    np.testing.assert_array_equal(path.points, [[0, 0, 0], [1, 0, 0]])


def test_missing_file_and_directory(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="cannot open the file: No such file"):
        read_points_csv(tmp_path / "missing.csv")
    with pytest.raises(InputError, match="cannot open the file: Is a directory"):
        read_points_csv(tmp_path)


def test_threshold_is_passed_on(tmp_path: Path) -> None:
    bend = math.radians(20)
    text = f"x,y,z\n0,0,0\n1,0,0\n{1 + math.cos(bend)},{math.sin(bend)},0\n"
    assert read_points_csv(write(tmp_path, text)).n_turning == 2
    assert read_points_csv(write(tmp_path, text), threshold_deg=10).n_turning == 3
