"""G-code reader: moves, modes, comments, arcs, errors, streaming memory."""

from __future__ import annotations

import math
import re
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stiffmap.errors import InputError
from stiffmap.paths import read_gcode
from stiffmap.paths.toolpath import turning_points, zigzag

DATA = Path(__file__).parents[1] / "data" / "paths"


def write(tmp_path: Path, text: str | bytes, name: str = "part.gcode") -> Path:
    path = tmp_path / name
    if isinstance(text, str):
        path.write_text(text, encoding="utf-8")
    else:
        path.write_bytes(text)
    return path


def read(tmp_path: Path, text: str | bytes, **kwargs):
    return read_gcode(write(tmp_path, text), **kwargs)


def error_of(tmp_path: Path, text: str | bytes, **kwargs) -> InputError:
    path = write(tmp_path, text)
    with pytest.raises(InputError, match=f"^{re.escape(str(path))}: ") as err:
        read_gcode(path, **kwargs)
    assert "\n" not in str(err.value)
    return err.value


# --------------------------------------------------------------------------- linear moves
def test_feed_moves_start_at_origin_and_are_modal(tmp_path: Path) -> None:
    path = read(tmp_path, "G1 X10 F1200\nY5\nX0 Y0 Z2\n")
    np.testing.assert_array_equal(path.points, [[0, 0, 0], [10, 0, 0], [10, 5, 0], [0, 0, 2]])
    np.testing.assert_array_equal(path.run_starts, [0])
    assert len(path.travel) == 0
    assert path.source == str(tmp_path / "part.gcode")


def test_travel_moves_separate_runs(tmp_path: Path) -> None:
    text = "G0 X0 Y0 Z5\nG1 Z0\nG1 X10\nG0 Z5\nX20 Y20\nZ0\nG1 X30\nY30\n"
    path = read(tmp_path, text)
    np.testing.assert_array_equal(
        path.points,
        [[0, 0, 5], [0, 0, 0], [10, 0, 0], [20, 20, 0], [30, 20, 0], [30, 30, 0]],
    )
    np.testing.assert_array_equal(path.run_starts, [0, 3])
    np.testing.assert_array_equal(path.travel, [[0, 0, 5], [10, 0, 5], [20, 20, 5], [20, 20, 0]])
    # every run's ends are turning points, plus the corners inside runs; none from travel
    np.testing.assert_array_equal(path.turning_index, [0, 1, 2, 3, 4, 5])
    np.testing.assert_array_equal(path.direction_before[2], [1, 0, 0])
    np.testing.assert_array_equal(path.direction_after[2], [1, 0, 0])  # run end: no travel
    np.testing.assert_array_equal(path.direction_before[3], [1, 0, 0])  # run start: own dir


def test_corners_and_collinear_points(tmp_path: Path) -> None:
    text = "G1 X5\nX10\nY10\nX0\nY0\n"  # a square with a midpoint on its first side
    path = read(tmp_path, text)
    np.testing.assert_array_equal(path.turning_index, [0, 2, 3, 4, 5])
    index, before, after = turning_points(np.asarray(path.points))
    np.testing.assert_array_equal(index, path.turning_index)
    np.testing.assert_array_equal(before, path.direction_before)
    np.testing.assert_array_equal(after, path.direction_after)


def test_threshold_is_passed_on(tmp_path: Path) -> None:
    text = "G1 X10\nX20 Y5\n"  # a bend of about 26.6 degrees
    assert read(tmp_path, text).n_turning == 2
    assert read(tmp_path, text, threshold_deg=20.0).n_turning == 3


def test_inches_relative_moves_and_mode_switches(tmp_path: Path) -> None:
    text = "G20 G1 X1 Y2\nG91\nX1\nX1 Z-0.5\nG21\nX10\nG90\nX0 Y0\n"
    path = read(tmp_path, text)
    expected = [
        [0, 0, 0],
        [25.4, 50.8, 0],
        [50.8, 50.8, 0],
        [76.2, 50.8, -12.7],
        [86.2, 50.8, -12.7],
        [0, 0, -12.7],
    ]
    np.testing.assert_allclose(path.points, expected, atol=1e-12)


def test_g28_homes_named_axes_and_ends_the_run(tmp_path: Path) -> None:
    path = read(
        tmp_path,
        "G28\nG1 X10 Y5 Z2\nG1 X20\nG28 X0\nG1 Y8\nG1 Z9\n",
    )
    assert path.n_runs == 2
    np.testing.assert_allclose(path.travel, [[0, 0, 0], [0, 5, 2]])
    np.testing.assert_allclose(path.points[path.run_starts[1] :], [[0, 5, 2], [0, 8, 2], [0, 8, 9]])


def test_comments_words_and_case(tmp_path: Path) -> None:
    text = (
        "%\n"
        "; a slicer header\n"
        "(a parenthesised comment; with a semicolon)\n"
        "N10 G21 G90 M3 S1000 T1 (spindle on)\n"
        "N20 g1 x1.5 y-.5 e0.25 f1800 ; lower case\n"
        "G1 (inline) X+2. Y0 E.5\n"
        "G92 E0\n"
        "G4 P100\n"
        "\n"
        "  \t\n"
        "G1X3Y1Z0.2\n"
        "%\n"
    )
    path = read(tmp_path, text, feed="motion")
    np.testing.assert_allclose(path.points, [[0, 0, 0], [1.5, -0.5, 0], [2, 0, 0], [3, 1, 0.2]])
    # the file extrudes, so by default only the moves along which E grows are feed
    np.testing.assert_allclose(read(tmp_path, text).points, [[0, 0, 0], [1.5, -0.5, 0], [2, 0, 0]])


def test_crlf_and_bom(tmp_path: Path) -> None:
    path = read(tmp_path, b"\xef\xbb\xbfG1 X1\r\nY1 ; ok\r\n")
    np.testing.assert_array_equal(path.points, [[0, 0, 0], [1, 0, 0], [1, 1, 0]])


def test_runs_that_do_not_move_are_dropped(tmp_path: Path) -> None:
    path = read(tmp_path, "G0 X5\nG1 X5\nG0 X10\nG1 X20\nX20\n")
    np.testing.assert_array_equal(path.points, [[10, 0, 0], [20, 0, 0], [20, 0, 0]])
    np.testing.assert_array_equal(path.run_starts, [0])
    np.testing.assert_array_equal(path.turning_index, [0, 1])


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_fast_and_general_line_forms_agree(tmp_path_factory, seed: int) -> None:
    rng = np.random.default_rng(seed)
    moves = np.round(rng.uniform(-100, 100, size=(30, 3)), 3)
    kinds = rng.integers(0, 2, size=30)
    plain, fancy = [], []
    for (x, y, z), g in zip(moves, kinds, strict=True):
        plain.append(f"G{g} X{x:.3f} Y{y:.3f} Z{z:.3f} E1.0 F900 ; c")
        fancy.append(f"g0{g}  z{z:.3f} (c) e1 x{x:.3f}y{y:.3f}")
    folder = tmp_path_factory.mktemp("forms")
    a = read_gcode(write(folder, "\n".join(plain), "a.gcode"))
    b = read_gcode(write(folder, "\n".join(fancy), "b.gcode"))
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.run_starts, b.run_starts)
    np.testing.assert_array_equal(a.travel, b.travel)
    np.testing.assert_array_equal(a.turning_index, b.turning_index)


def test_a_zigzag_written_as_gcode_reads_back(tmp_path: Path) -> None:
    zz = zigzag(100, 100, 30, 10, 20, 0.3)
    lines = ["M83", f"G0 X{zz.points[0, 0]} Y{zz.points[0, 1]} Z{zz.points[0, 2]}"]
    lines += [f"G1 X{x} Y{y} Z{z} E0.1" for x, y, z in zz.points[1:]]
    path = read(tmp_path, "\n".join(lines) + "\n")
    np.testing.assert_array_equal(path.points, zz.points)
    np.testing.assert_array_equal(path.turning_index, zz.turning_index)
    np.testing.assert_allclose(path.direction_before, zz.direction_before, atol=1e-15)
    np.testing.assert_allclose(path.direction_after, zz.direction_after, atol=1e-15)


def test_sample_file() -> None:
    path = read_gcode(DATA / "sample.gcode", feed="motion")  # the circle does not extrude
    assert path.n_runs == 2
    square = path.points[: path.run_starts[1]]
    circle = path.points[path.run_starts[1] :]
    np.testing.assert_array_equal(
        square[[0, 1, 2]], [[-10, -10, 0.3], [10, -10, 0.3], [10, 5, 0.3]]
    )
    np.testing.assert_array_equal(square[-3:], [[5, 10, 0.3], [-10, 10, 0.3], [-10, -10, 0.3]])
    corner = square[2:-2, :2] - [5.0, 5.0]
    np.testing.assert_allclose(np.hypot(corner[:, 0], corner[:, 1]), 5.0, atol=1e-9)
    np.testing.assert_array_equal(circle[[0, -1]], [[5, 0, 0.6], [5, 0, 0.6]])
    np.testing.assert_allclose(np.hypot(circle[:, 0], circle[:, 1]), 5.0, atol=1e-9)
    np.testing.assert_array_equal(
        path.travel,
        [
            [0, 0, 5],
            [-10, -10, 5],
            [-10, -10, 0.3],
            [-10, -10, 5],
            [5, 0, 5],
            [5, 0, 0.6],
            [5, 0, 5],
        ],
    )
    # square: start, two sharp corners, end (the arc joins its sides smoothly); circle: ends
    np.testing.assert_array_equal(
        path.turning_points,
        [
            [-10, -10, 0.3],
            [10, -10, 0.3],
            [-10, 10, 0.3],
            [-10, -10, 0.3],
            [5, 0, 0.6],
            [5, 0, 0.6],
        ],
    )


# ---------------------------------------------------------------------------------- arcs
def chord_checks(points: np.ndarray, centre: np.ndarray, radius: float, tol: float) -> None:
    """Every point on the circle; every chord's sagitta within the tolerance."""
    np.testing.assert_allclose(np.linalg.norm(points[:, :2] - centre, axis=1), radius, atol=1e-9)
    mid = (points[1:, :2] + points[:-1, :2]) / 2
    sagitta = radius - np.linalg.norm(mid - centre, axis=1)
    assert np.all(sagitta <= tol + 1e-12)
    assert np.all(sagitta >= 0)


@pytest.mark.parametrize("tol", [1.0, 0.1, 0.01, 0.001])
def test_ij_arc_points_lie_on_the_circle_within_tolerance(tmp_path: Path, tol: float) -> None:
    path = read(tmp_path, "G0 X10 Y0\nG3 X0 Y10 I-10 J0\n", chord_tol=tol)
    chord_checks(path.points, np.array([0.0, 0.0]), 10.0, tol)
    angles = np.arctan2(path.points[:, 1], path.points[:, 0])
    assert np.all(np.diff(angles) > 0)  # G3: counter-clockwise
    np.testing.assert_array_equal(path.points[-1], [0, 10, 0])
    step = 2 * math.acos(1 - tol / 10)  # the widest chord the tolerance allows
    assert len(path.points) - 1 == math.ceil((math.pi / 2) / min(step, math.pi / 2))


def test_clockwise_full_circle_and_helix(tmp_path: Path) -> None:
    path = read(tmp_path, "G0 X5 Y0 Z0\nG2 X5 Y0 Z3 I-5 J0\n", chord_tol=0.01)
    chord_checks(path.points, np.array([0.0, 0.0]), 5.0, 0.01)
    angles = np.unwrap(np.arctan2(path.points[:, 1], path.points[:, 0]))
    assert angles[-1] - angles[0] == pytest.approx(-2 * math.pi)
    np.testing.assert_allclose(path.points[:, 2], (angles[0] - angles) / (2 * math.pi) * 3)


@pytest.mark.parametrize(
    ("code", "centre", "sweep"),
    [
        ("G2 X10 Y10 R10", (10, 0), -90),
        ("G3 X10 Y10 R10", (0, 10), 90),
        ("G2 X10 Y10 R-10", (0, 10), -270),
        ("G3 X10 Y10 R-10", (10, 0), 270),
    ],
)
def test_r_form_arcs(tmp_path: Path, code: str, centre: tuple, sweep: float) -> None:
    path = read(tmp_path, f"G0 X0 Y0\n{code}\n", chord_tol=0.005)
    chord_checks(path.points, np.array(centre, float), 10.0, 0.005)
    rel = path.points[:, :2] - centre
    angles = np.unwrap(np.arctan2(rel[:, 1], rel[:, 0]))
    assert math.degrees(angles[-1] - angles[0]) == pytest.approx(sweep)


def test_arc_in_inches_and_relative(tmp_path: Path) -> None:
    path = read(tmp_path, "G20 G91\nG0 X1\nG3 X-1 Y1 I-1 J0\n", chord_tol=0.01)
    chord_checks(path.points, np.array([0.0, 0.0]), 25.4, 0.01)
    np.testing.assert_allclose(path.points[-1], [0, 25.4, 0], atol=1e-12)


# -------------------------------------------------------------------------------- errors
@pytest.mark.parametrize(
    ("line", "why"),
    [
        ("G1 X1.2.3", "unexpected character '.'"),
        ("G1 X", "'X' is not followed by a number"),
        ("G1 X1 ?", "unexpected character '?'"),
        ("G1 X1 (unclosed", "comment is not closed"),
        ("G1 X1 X2", "X is given twice"),
        ("G59", "work offset G59 is not supported: its values are not in the file"),
        ("G5 X1", "unsupported G-code G5"),
        ("G28 G1 X1", "G28 and a motion command"),
        ("G18 G2 X1 Z1 J1", "J does not belong to the arc's plane G18"),
        ("G0 G1 X1", "two motion commands"),
        ("G92", "G92 without axes is not supported"),
        ("G2 X10 Y0", "needs its centre"),
        ("G2 X10 Y0 I5 R5", "not both"),
        ("G2 X10 Y0 R2", "less than half the chord"),
        ("G2 X0 Y0 R2", "cannot end where it starts"),
        ("G2 X10 Y0 I3", "not on the arc"),
        ("G2 X10 Y0 I5 P2", "several turns"),
    ],
)
def test_malformed_lines_name_file_line_and_text(tmp_path: Path, line: str, why: str) -> None:
    err = error_of(tmp_path, f"; header\nG1 X0 Y0\n{line}\nG1 X5\n")
    prefix = f"{tmp_path / 'part.gcode'}: line 3: cannot parse '{line}': "
    assert str(err).startswith(prefix)
    assert why in str(err)


def test_modal_arc_needs_its_centre_on_every_line(tmp_path: Path) -> None:
    err = error_of(tmp_path, "G0 X10\nG2 X0 Y0 I-5\nX10 Y0\n")
    assert str(err).endswith(
        "line 3: cannot parse 'X10 Y0': an arc needs its centre (I J K) or radius (R)"
    )


def test_r_arc_without_end_point_fails(tmp_path: Path) -> None:
    assert "cannot end where it starts" in str(error_of(tmp_path, "G1 X1\nG2 R5\n"))


def test_quoted_line_is_printable(tmp_path: Path) -> None:
    err = error_of(tmp_path, "G1 X1\nG1 X\x1b[2J\n")
    assert "cannot parse 'G1 X?[2J': " in str(err)


def test_coordinates_before_any_motion_command(tmp_path: Path) -> None:
    err = error_of(tmp_path, "G21\nX10 Y10\n")
    assert err.location == "line 2"
    assert "before any motion command" in err.problem


def test_error_line_number_deep_in_a_file(tmp_path: Path) -> None:
    body = "".join(f"G1 X{i % 7} Y{i % 5}\r\n" for i in range(4321))
    err = error_of(tmp_path, "G21\n" + body + "G1 X1 Q\n")
    assert err.location == "line 4323"


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("", "empty or holds only comments"),
        ("; only\n(comments)\n\n", "empty or holds only comments"),
        ("G21 G90\nG0 X1 Y1\nG0 X2\n", "no feed move"),
        ("G1 X0 Y0 Z0\n", "no feed move"),
    ],
)
def test_files_without_feed_moves_fail(tmp_path: Path, text: str, match: str) -> None:
    err = error_of(tmp_path, text)
    assert err.location is None
    assert match in str(err)


def test_missing_file_and_directory(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="cannot open the file: No such file"):
        read_gcode(tmp_path / "missing.gcode")
    with pytest.raises(InputError, match="cannot open the file: Is a directory"):
        read_gcode(tmp_path)


@pytest.mark.parametrize(
    ("data", "match"),
    [
        (b"G1 X1\n\x00\x01\x02binary\n", "line 2: not a text file: it holds NUL bytes"),
        (b"G1 X1\nG1 Y1 ; \xff\xfe\n", "line 2: not a text file: bytes that are not UTF-8"),
        (b"\x89PNG\r\n\x1a\n\x00\x00", "line 1: not a text file"),
    ],
)
def test_binary_files_fail_clearly(tmp_path: Path, data: bytes, match: str) -> None:
    assert match in str(error_of(tmp_path, data))


def test_a_very_long_line_fails(tmp_path: Path) -> None:
    err = error_of(tmp_path, "G1 X1\n; " + "x" * (1 << 21) + "\n")
    assert err.location == "line 2"
    assert "longer than" in err.problem


@pytest.mark.parametrize("tol", [0.0, -1.0, math.nan, "0.1"])
def test_bad_chord_tolerance(tmp_path: Path, tol: object) -> None:
    with pytest.raises(InputError, match="chord_tol"):
        read(tmp_path, "G1 X1\n", chord_tol=tol)


# ------------------------------------------------------------------------------ streaming
def test_a_million_lines_stream_in_bounded_memory(tmp_path: Path) -> None:
    # 1000 blocks of 1000 lines: a pass along +x, a step in y, a pass back, a step in y
    block = "".join(
        [f"G1 X{x / 10:.3f} Y{{y0}} E0.02000 F1800\n" for x in range(1, 500)]
        + ["G1 Y{yh} E0.01000\n"]
        + [f"G1 X{x / 10:.3f} Y{{yh}} E0.02000\n" for x in range(498, -1, -1)]
        + ["G1 Y{y1} E0.01000\n"]
    )
    assert block.count("\n") == 1000
    file = tmp_path / "big.gcode"
    with file.open("w") as out:
        out.write("G21 G90 M83 ; generated\nG0 X0 Y0 Z0.3\n")
        for row in range(1000):
            out.write(block.format(y0=f"{row:.3f}", yh=f"{row + 0.5:.3f}", y1=f"{row + 1:.3f}"))
    size = file.stat().st_size
    assert size > 30e6

    tracemalloc.start()
    try:
        path = read_gcode(file)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()

    assert len(path.points) == 1_000_001
    assert path.n_runs == 1
    np.testing.assert_allclose(path.points[-1], [0.0, 1000.0, 0.3])
    assert path.n_turning == 4 * 1000 + 1  # four corners per block, the start, minus the end
    result = sum(
        a.nbytes
        for a in (
            path.points,
            path.run_starts,
            path.travel,
            path.turning_index,
            path.direction_before,
            path.direction_after,
            path.turning_points,
            path.lines,
        )
    )
    # Holding the text of the file costs at least its size on top of the result; the reader
    # must stay far below that.
    assert peak < result + size / 4, (peak, result, size)
