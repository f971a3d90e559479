"""G-code rewritten in its coordinates only; which line supplies which path point, by hand."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from stiffmap.errors import InputError
from stiffmap.paths import read_gcode
from stiffmap.paths.gcode_rewrite import match_lines, rewrite_gcode
from stiffmap.paths.toolpath import zigzag

DATA = Path(__file__).parents[1] / "data" / "paths"


def _tokens(line: str) -> list[str]:
    return re.findall(r"\([^)]*\)|;.*|[A-Za-z][ \t]*[-+.0-9]+|\S+", line)


def test_gcode_differs_in_coordinates_only_and_reads_back(tmp_path) -> None:
    src = DATA / "sample.gcode"
    tp = read_gcode(src)
    new = tp.points + np.array([0.01, -0.02, 0.003]) + 1e-3 * tp.points[:, [1, 0, 2]]
    out = rewrite_gcode(src, tp, new)
    before = src.read_text().splitlines()
    after = out.text.splitlines()
    assert len(before) == len(after)
    for a, b in zip(before, after, strict=True):
        ta, tb = _tokens(a), _tokens(b)
        others_a = [t for t in ta if not re.match(r"[XYZIJ]", t)]
        others_b = [t for t in tb if not re.match(r"[XYZIJ]", t)]
        assert others_a == others_b, (a, b)
    (tmp_path / "c.gcode").write_text(out.text)
    back = read_gcode(tmp_path / "c.gcode")
    assert back.points.shape == tp.points.shape
    # Every point a line supplies is where it was asked to be, to the written decimals.
    assert np.max(np.abs(back.points[out.matched] - new[out.matched])) <= 0.5e-4 + 1e-12
    assert out.arc_mismatch_mm > 0.0


def test_sample_lines_by_hand() -> None:
    """tests/data/paths/sample.gcode, line by line (0-based): the travel to (-10, -10, 0.3) on
    line 5 starts the square, lines 6-10 end its sides (line 8 the rounded corner, after its
    chords); the travel on line 13 starts the full circle, which line 14 ends."""
    src = DATA / "sample.gcode"
    tp = read_gcode(src)
    lines = src.read_text().splitlines(keepends=True)
    line_of = match_lines(lines, tp)
    assert line_of.shape == (len(tp.points),)
    assert line_of[tp.run_starts].tolist() == [5, 13]
    assert line_of[line_of >= 0].tolist() == [5, 6, 7, 8, 9, 10, 13, 14]
    ends = {5: (-10, -10, 0.3), 6: (10, -10, 0.3), 7: (10, 5, 0.3), 8: (5, 10, 0.3),
            9: (-10, 10, 0.3), 10: (-10, -10, 0.3), 13: (5, 0, 0.6), 14: (5, 0, 0.6)}  # fmt: skip
    for k in np.flatnonzero(line_of >= 0):
        np.testing.assert_allclose(tp.points[k], ends[int(line_of[k])], atol=1e-12)
    # The unmatched points are the chords of the two arcs: on their circles, between the ends.
    chords = np.flatnonzero(line_of < 0)
    corner = chords[chords < tp.run_starts[1]]
    circle = chords[chords > tp.run_starts[1]]
    assert len(corner) >= 1 and len(circle) >= 3 and len(corner) + len(circle) == len(chords)
    r_corner = np.linalg.norm(tp.points[corner, :2] - [5.0, 5.0], axis=1)
    r_circle = np.linalg.norm(tp.points[circle, :2] - [0.0, 0.0], axis=1)
    np.testing.assert_allclose(r_corner, 5.0, atol=1e-9)
    np.testing.assert_allclose(r_circle, 5.0, atol=1e-9)


MIXED = """\
G21 G90
G1 X10 Y0 Z0 E1 (a run from the origin: no line puts the tool there)
G0 X20 Y0
G1 X20 Y0 E2 (a run that does not move: the reader drops it)
G0 X30 Y0
G91
G1 X5 E1
G1 Y5 E1
G90 G28
G1 X0 Y5 Z0 E1
G20 G0 X1 Y1 Z0
G1 X2 Y1 E1
"""


def test_mixed_file_lines_by_hand(tmp_path) -> None:
    """Origin start, a dropped run, relative lines, G28, inches: each point's line by hand."""
    f = tmp_path / "mixed.gcode"
    f.write_text(MIXED)
    tp = read_gcode(f)
    expected_points = [(0, 0, 0), (10, 0, 0), (30, 0, 0), (35, 0, 0), (35, 5, 0),
                       (0, 0, 0), (0, 5, 0), (25.4, 25.4, 0), (50.8, 25.4, 0)]  # fmt: skip
    np.testing.assert_allclose(tp.points, expected_points, atol=1e-12)
    line_of = match_lines(f.read_text().splitlines(keepends=True), tp)
    # Point 1 starts at the origin, point 6 at the G28 position: no line supplies them.
    assert line_of.tolist() == [-1, 1, 4, 6, 7, -1, 9, 10, 11]
    # Rewritten and read back: every supplied point lands where it was asked to.
    new = tp.points + np.array([0.5, -0.25, 0.125])
    out = rewrite_gcode(f, tp, new)
    (tmp_path / "new.gcode").write_text(out.text)
    back = read_gcode(tmp_path / "new.gcode")
    assert back.points.shape == tp.points.shape
    # Relative lines add their rounded increments; inches round to 1e-4 in.
    tol = 4 * 0.5e-4 * 25.4
    np.testing.assert_allclose(back.points[out.matched], new[out.matched], atol=tol)
    np.testing.assert_allclose(back.points[~out.matched], tp.points[~out.matched], atol=1e-12)
    assert out.text.splitlines()[5] == "G91" and "G28" in out.text.splitlines()[8]


def test_a_path_from_another_file_is_refused() -> None:
    src = DATA / "sample.gcode"
    other = zigzag(20.0, 20.0, 1.0, 1.0, 5.0, 0.0)
    lines = src.read_text().splitlines(keepends=True)
    with pytest.raises(InputError, match=r"the file's moves do not match the path read from it"):
        match_lines(lines, other)
