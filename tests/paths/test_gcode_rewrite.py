"""G-code rewritten in its coordinates only, under the reader's rules: which line supplies
which path point (by hand), real sliced files with a part frame, arcs in G17/G18/G19, G92,
G91, G20, clip, and the refusals."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from stiffmap.errors import InputError
from stiffmap.paths import read_gcode
from stiffmap.paths.gcode import trace_gcode
from stiffmap.paths.gcode_rewrite import match_lines, rewrite_gcode
from stiffmap.paths.partframe import file_from_part, part_frame
from stiffmap.paths.toolpath import Toolpath, zigzag

DATA = Path(__file__).parents[1] / "data" / "paths"
CORPUS = Path(__file__).parents[1] / "data" / "gcode"
SLICED = sorted(CORPUS.glob("*-20mm-*.gcode"))
COORDINATE = re.compile(r"[XYZIJK][ \t]*[-+.0-9]+", re.IGNORECASE)


def _tokens(line: str) -> list[str]:
    return re.findall(r"\([^)]*\)|;.*|[A-Za-z][ \t]*[-+.0-9]+|\S+", line)


def _diff_is_coordinates(before: str, after: str, supplying: set[int]) -> set[int]:
    """Check, line by line, that only coordinate words of the supplying lines (from 1)
    changed; the lines that changed."""
    a_lines, b_lines = before.split("\n"), after.split("\n")
    assert len(a_lines) == len(b_lines)
    changed = set()
    for number, (a, b) in enumerate(zip(a_lines, b_lines, strict=True), 1):
        if a == b:
            continue
        changed.add(number)
        assert number in supplying, (number, a, b)
        others_a = [t for t in _tokens(a) if not COORDINATE.fullmatch(t)]
        others_b = [t for t in _tokens(b) if not COORDINATE.fullmatch(t)]
        assert others_a == others_b, (a, b)
    return changed


def _ends_by_line(path: Toolpath) -> dict[int, np.ndarray]:
    """The last point of each line of a path read from G-code: the line's end."""
    assert path.lines is not None
    return {int(line): path.points[k] for k, line in enumerate(path.lines)}


def _shift(points: np.ndarray) -> np.ndarray:
    """A smooth correction of the size compensation gives (sub-millimetre, varying)."""
    return points + np.array([0.02, -0.03, 0.01]) + 1e-3 * points[:, [1, 0, 2]]


def test_reader_names_each_points_line() -> None:
    """printer-dialects.gcode by hand: the G1 X0 Y0 travel (line 16) starts the first run,
    line 19 extrudes to (20, 0), the G2 (line 20) gives its chords and end; the G1 X0 Y10
    travel (24) starts the next run, ended by line 26; M205 X5 Y5 (line 32) moves nothing."""
    tp = read_gcode(CORPUS / "printer-dialects.gcode")
    assert tp.lines is not None and tp.lines.shape == (len(tp.points),)
    assert tp.lines[tp.run_starts].tolist() == [16, 24, 29, 36]
    distinct = list(dict.fromkeys(tp.lines.tolist()))
    assert distinct == [16, 19, 20, 22, 24, 26, 29, 31, 35, 36, 37]
    ends = _ends_by_line(tp)
    np.testing.assert_allclose(ends[20], [20.0, 20.0, 0.2], atol=1e-12)
    np.testing.assert_allclose(ends[31], [0.0, 0.0, 0.4], atol=1e-12)
    assert 32 not in ends and np.sum(tp.lines == 20) > 2  # the arc's chords carry its line


@pytest.mark.parametrize(
    "src", [*SLICED, CORPUS / "cam-arcs.nc", CORPUS / "printer-dialects.gcode"], ids=str
)
def test_trace_reads_every_line_as_the_reader_does(src: Path) -> None:
    """trace_gcode reads every line the general way; the common lines' fast way of
    read_gcode must give the same moves: every path point is a traced move of its line."""
    tp = read_gcode(src, feed="motion")
    trace = trace_gcode(src)
    assert np.all(np.diff(trace.lines) >= 0) and trace.lines[0] == 0
    lo = np.searchsorted(trace.lines, tp.lines, side="left")
    hi = np.searchsorted(trace.lines, tp.lines, side="right")
    for k, (a, b) in enumerate(zip(lo, hi, strict=True)):
        assert b > a, (k, tp.lines[k])
        assert np.min(np.max(np.abs(trace.points[a:b] - tp.points[k]), axis=1)) == 0.0
    steps = {step.line: step for step in trace.steps}
    kinds = {steps[int(line)].what for line in tp.lines if line}
    assert kinds <= {"line", "arc", "home"} and "line" in kinds  # a run may start at a G28


def test_sample_lines_by_hand() -> None:
    """tests/data/paths/sample.gcode as CAM moves: the travel to (-10, -10, 0.3) on line 6
    starts the square, lines 7-11 end its sides (line 9 the rounded corner, after its chords);
    the travel on line 14 starts the full circle, which line 15 ends."""
    src = DATA / "sample.gcode"
    tp = read_gcode(src, feed="motion")
    line_of = match_lines(src, tp)
    assert line_of.shape == (len(tp.points),)
    assert line_of[tp.run_starts].tolist() == [6, 14]
    assert line_of[line_of > 0].tolist() == [6, 7, 8, 9, 10, 11, 14, 15]
    ends = {6: (-10, -10, 0.3), 7: (10, -10, 0.3), 8: (10, 5, 0.3), 9: (5, 10, 0.3),
            10: (-10, 10, 0.3), 11: (-10, -10, 0.3), 14: (5, 0, 0.6), 15: (5, 0, 0.6)}  # fmt: skip
    for k in np.flatnonzero(line_of > 0):
        np.testing.assert_allclose(tp.points[k], ends[int(line_of[k])], atol=1e-12)
    chords = np.flatnonzero(line_of == 0)
    corner = chords[chords < tp.run_starts[1]]
    circle = chords[chords > tp.run_starts[1]]
    assert len(corner) >= 1 and len(circle) >= 3 and len(corner) + len(circle) == len(chords)
    np.testing.assert_allclose(np.linalg.norm(tp.points[corner, :2] - [5, 5], axis=1), 5.0)
    np.testing.assert_allclose(np.linalg.norm(tp.points[circle, :2], axis=1), 5.0)
    # Under feed = "auto" the file extrudes: the full circle (no E) is travel, no path point.
    auto = read_gcode(src)
    assert set(match_lines(src, auto).tolist()) == {6, 7, 8, 9, 10, 11, 0}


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
    tp = read_gcode(f, feed="motion")
    expected_points = [(0, 0, 0), (10, 0, 0), (30, 0, 0), (35, 0, 0), (35, 5, 0),
                       (0, 0, 0), (0, 5, 0), (25.4, 25.4, 0), (50.8, 25.4, 0)]  # fmt: skip
    np.testing.assert_allclose(tp.points, expected_points, atol=1e-12)
    # Point 1 starts at the origin, point 6 where G28 put the tool: no line supplies them.
    assert match_lines(f, tp).tolist() == [0, 2, 5, 7, 8, 0, 10, 11, 12]
    new = tp.points + np.array([0.5, -0.25, 0.125])
    out = rewrite_gcode(f, tp, new)
    (tmp_path / "new.gcode").write_text(out.text)
    back = read_gcode(tmp_path / "new.gcode", feed="motion")
    assert back.points.shape == tp.points.shape
    np.testing.assert_allclose(back.points[out.matched], new[out.matched], atol=0.5e-5 * 25.4)
    np.testing.assert_allclose(back.points[~out.matched], tp.points[~out.matched], atol=1e-12)
    lines = out.text.splitlines()
    assert lines[5] == "G91" and lines[8] == "G90 G28"
    # The relative lines keep their increments: the run moved as a whole.
    assert lines[6] == "G1 X5 E1" and lines[7] == "G1 Y5 E1"


G92_FILE = """\
G21 G90 M83
G0 X10 Y10 Z0.2
G1 X20 Y10 E1
G92 X0 Y0
G1 X5 Y0 E1
M205 X5 Y5
G91
G1 X0 Y5 E1
G0 Z1
G90 G20 M83
G0 X1 Y1
G1 X2 Y1 E1
"""


def test_g92_g91_g20_under_a_uniform_shift_by_hand(tmp_path) -> None:
    """A uniform shift moves the lead-in (line 2) and the first feed line (3) only: the G92 on
    line 4 then names the shifted position (0, 0), so every line after it, absolute, relative
    (G91) or in inches (G20), keeps its words; M205 X5 Y5 is never a move."""
    f = tmp_path / "g92.gcode"
    f.write_text(G92_FILE)
    tp = read_gcode(f)
    np.testing.assert_allclose(_ends_by_line(tp)[12], [20 + 2 * 25.4, 10 + 25.4, 1.2])
    new = tp.points + np.array([0.5, -0.25, 0.125])
    out = rewrite_gcode(f, tp, new)
    want = G92_FILE.replace("G0 X10 Y10 Z0.2", "G0 X10.5000 Y9.7500 Z0.3250")
    want = want.replace("G1 X20 Y10 E1", "G1 X20.5000 Y9.7500 E1")
    assert out.text == want
    (tmp_path / "new.gcode").write_text(out.text)
    back = read_gcode(tmp_path / "new.gcode")
    np.testing.assert_allclose(back.points, new, atol=1e-9)


def test_g92_after_uneven_corrections_reads_back(tmp_path) -> None:
    """Corrections that differ from point to point, across G92, G91 and G20: every point a
    line supplies reads back where it was asked to be."""
    f = tmp_path / "g92.gcode"
    f.write_text(G92_FILE)
    tp = read_gcode(f)
    rng = np.random.default_rng(7)
    new = tp.points + rng.uniform(-0.3, 0.3, tp.points.shape)
    out = rewrite_gcode(f, tp, new)
    assert out.matched.all()
    _diff_is_coordinates(G92_FILE, out.text, set(out.lines.tolist()))
    (tmp_path / "new.gcode").write_text(out.text)
    back = read_gcode(tmp_path / "new.gcode")
    np.testing.assert_allclose(back.points, new, atol=0.5e-5 * 25.4)


@pytest.mark.parametrize("src", SLICED, ids=lambda p: p.name)
def test_sliced_file_in_a_part_frame_reads_back(src: Path, tmp_path) -> None:
    """PrusaSlicer, Slic3r and Cura files under feed = "auto" in a turned and scaled part
    frame: only coordinates of the lines that supply path points change, and the file read
    back and put in the same part frame gives the new points."""
    tp_file = read_gcode(src)
    tp, extent = part_frame(tp_file, "centre", 30.0, 1.5)
    new = _shift(tp.points)
    out = rewrite_gcode(src, tp, new, extent)
    assert out.matched.all()  # slicer runs start where a travel line ends
    text = src.read_text()
    changed = _diff_is_coordinates(text, out.text, set(out.lines.tolist()))
    feed_lines = set(tp.lines[np.setdiff1d(np.arange(len(tp.points)), tp.run_starts)].tolist())
    assert feed_lines <= changed  # every extruding line moved
    # Travel that leads into no run is left alone: fewer lines change than there are moves.
    moves = sum(1 for line in text.split("\n") if re.match(r"G[01] .*[XYZ]", line))
    assert len(changed) < moves
    (tmp_path / "c.gcode").write_text(out.text)
    back, _ = part_frame(read_gcode(tmp_path / "c.gcode"), extent.origin_file, 30.0, 1.5)
    assert back.points.shape == tp.points.shape
    np.testing.assert_array_equal(back.lines, tp.lines)
    # Written to 4 decimals in the file (mm): 0.5e-4 per axis, times the scale, turned.
    np.testing.assert_allclose(back.points, new, atol=1.5 * 0.5e-4 * math.sqrt(2) + 1e-9)


def test_clip_keeps_clipped_moves(tmp_path) -> None:
    """With clip dropping the first layer, its moves keep their words and the clipped path
    reads back (with the same clip) as the new points."""
    src = CORPUS / "plate-20mm-prusaslicer.gcode"
    clip = {"z": (0.3, 1.0)}
    tp = read_gcode(src, clip=clip)
    assert tp.points[:, 2].min() > 0.3
    new = _shift(tp.points) - [0.0, 0.0, 0.009]
    out = rewrite_gcode(src, tp, new)
    first_layer = set(read_gcode(src, clip={"z": (0.0, 0.25)}).lines.tolist())
    changed = _diff_is_coordinates(src.read_text(), out.text, set(out.lines.tolist()))
    assert not changed & first_layer
    (tmp_path / "c.gcode").write_text(out.text)
    back = read_gcode(tmp_path / "c.gcode", clip=clip)
    np.testing.assert_allclose(back.points, new, atol=0.5e-4 + 1e-9)


def test_cam_arcs_in_three_planes(tmp_path) -> None:
    """cam-arcs.nc in a part frame: the G17, G18 and G19 arcs stay arcs through their new
    ends, of their radius (10 mm; the G18 half circle's grows with its chord), the G90.1 full
    circle stays a full circle, and every line end reads back as the new point."""
    src = CORPUS / "cam-arcs.nc"
    tp_file = read_gcode(src)
    tp, extent = part_frame(tp_file, "centre", 90.0, 2.0)
    new = _shift(tp.points)
    out = rewrite_gcode(src, tp, new, extent)
    supplied = set(out.lines[out.matched].tolist())
    assert supplied == {6, 7, 8, 9, 10, 11}
    _diff_is_coordinates(src.read_text(), out.text, supplied)
    (tmp_path / "c.nc").write_text(out.text)
    back_file = read_gcode(tmp_path / "c.nc")
    ends = _ends_by_line(back_file)
    want = file_from_part(new, extent)
    for k in np.flatnonzero(out.matched):
        line = int(out.lines[k])
        if line != 11:  # the full circle ends where it starts
            np.testing.assert_allclose(ends[line], want[k], atol=0.5e-4 + 1e-9)
    np.testing.assert_allclose(ends[11], ends[10], atol=1e-12)
    # Each arc's centre from its new words: both ends at the original radius.
    words = {n: dict(re.findall(r"([IJKXYZ])(-?[0-9.]+)", line))
             for n, line in enumerate(out.text.split("\n"), 1)}  # fmt: skip
    for line, (u, v) in ((8, (0, 1)), (9, (2, 0)), (10, (1, 2))):
        start, end = ends[line - 1], ends[line]
        letters = "IJK"[u], "IJK"[v]
        centre = start[[u, v]] + [float(words[line].get(c, 0.0)) for c in letters]
        r_start, r_end = (np.linalg.norm(p[[u, v]] - centre) for p in (start, end))
        assert r_end == pytest.approx(r_start, abs=2e-4)
        assert r_start == pytest.approx(10.0, abs=1e-3 if line != 9 else 0.05)
    assert float(words[9]["I"]) == 0.0  # the half circle's centre: the middle of its chord
    assert 0.0 < out.arc_mismatch_mm < 0.1


def test_refusals(tmp_path) -> None:
    canned = CORPUS / "cam-canned.nc"
    tp = read_gcode(canned)
    with pytest.raises(InputError, match=r"line 6: canned cycle G81 cannot be compensated"):
        rewrite_gcode(canned, tp, tp.points)
    src = DATA / "sample.gcode"
    with pytest.raises(InputError, match=r"the path does not say which file line"):
        match_lines(src, zigzag(20.0, 20.0, 1.0, 1.0, 5.0, 0.0))
    other = read_gcode(CORPUS / "printer-dialects.gcode")
    with pytest.raises(InputError, match=r"the file's moves do not match the path read from it"):
        match_lines(src, other)
