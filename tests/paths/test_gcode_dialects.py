"""G-code dialects: real slicer files, printer and RS-274 features, feed, clip, refusals."""

from __future__ import annotations

import itertools
import re
from pathlib import Path

import numpy as np
import pytest

from stiffmap.errors import InputError
from stiffmap.paths import read_gcode

CORPUS = Path(__file__).parents[1] / "data" / "gcode"
SLICED = sorted(p for s in ("prusaslicer", "slic3r", "cura") for p in CORPUS.glob(f"*-{s}.gcode"))


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "part.gcode"
    path.write_text(text, encoding="utf-8")
    return path


def distance_to_polyline(poly: np.ndarray, point) -> float:
    """Distance of ``point`` from the polyline ``poly (N, 3)``."""
    a, b = poly[:-1], poly[1:]
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", point - a, ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
    return float(np.min(np.linalg.norm(a + t[:, None] * ab - point, axis=1)))


# ------------------------------------------------------------------ real slicer files
def marlin_extruding_runs(path: Path) -> list[np.ndarray]:
    """An independent interpreter of the slicer files: G0/G1 X Y Z E, G92 E, M82/M83, G28,
    G90/G91; the runs of consecutive moves along which E grows (runs that do not move
    dropped)."""
    pos = np.zeros(3)
    e, relative_e, absolute = 0.0, False, True
    runs: list[list[np.ndarray]] = []
    current: list[np.ndarray] | None = None
    for raw in path.read_text().splitlines():
        words = raw.split(";")[0].split()
        if not words:
            continue
        cmd, args = words[0], {w[0]: w[1:] for w in words[1:]}
        if cmd in ("M82", "M83"):
            relative_e = cmd == "M83"
        elif cmd in ("G90", "G91"):
            absolute = cmd == "G90"
            relative_e = not absolute
        elif cmd == "G92" and "E" in args:
            e = float(args["E"])
        elif cmd == "G28":
            current = None
            pos = np.zeros(3)
        elif cmd in ("G0", "G1"):
            grows = False
            if "E" in args:
                value = float(args["E"])
                grows = value > 0 if relative_e else value > e
                e = e if relative_e else value
            new = pos.copy()
            for i, axis in enumerate("XYZ"):
                if axis in args:
                    new[i] = float(args[axis]) if absolute else new[i] + float(args[axis])
            if not any(a in args for a in "XYZ"):
                continue
            if grows:
                if current is None:
                    current = [pos]
                    runs.append(current)
                current.append(new)
            else:
                current = None
            pos = new
        else:
            assert cmd[0] in "MT" or cmd in ("G4", "G21"), raw  # nothing else moves the tool
    return [np.array(r) for r in runs if np.ptp(np.array(r), axis=0).max() > 1e-9]


def test_corpus_has_every_slicer() -> None:
    names = {p.name.rsplit("-", 1)[1] for p in SLICED}
    assert names == {"prusaslicer.gcode", "slic3r.gcode", "cura.gcode"}
    assert len(SLICED) == 6


@pytest.mark.parametrize("file", SLICED, ids=lambda p: p.name)
def test_sliced_files_give_exactly_the_extruding_moves(file: Path) -> None:
    assert not re.search(r"^G[23]\b", file.read_text(), re.M)  # the interpreter has no arcs
    expected = marlin_extruding_runs(file)
    path = read_gcode(file)  # feed = "auto": these files extrude
    assert path.n_runs == len(expected)
    np.testing.assert_array_equal(path.points, np.concatenate(expected))
    np.testing.assert_array_equal(path.run_starts, np.cumsum([0] + [len(r) for r in expected[:-1]]))
    # the part is 0.8 mm high in 0.2 mm layers: homing, lifts and travel are not feed
    assert np.isclose(path.points[:, 2].min(), 0.2) and np.isclose(path.points[:, 2].max(), 0.8)
    assert path.n_runs > 1
    motion = read_gcode(file, feed="motion")
    assert motion.points[:, 2].max() > 0.8  # with every G1 as feed the lifts come back
    assert read_gcode(file, feed="extrusion").points.tobytes() == path.points.tobytes()


@pytest.mark.parametrize("file", SLICED, ids=lambda p: p.name)
def test_clip_drops_the_first_layer(file: Path) -> None:
    clipped = read_gcode(file, clip={"z": (0.3, 10.0)})
    full = marlin_extruding_runs(file)
    kept = [r for r in full if r[:, 2].min() >= 0.3]
    assert np.all(clipped.points[:, 2] >= 0.3)
    assert len(clipped.points) == sum(len(r) for r in kept)


# ------------------------------------------------------------------- printer dialect
def test_printer_dialect_sample() -> None:
    """M-code words never move the tool; retracts, primes and travel are not feed."""
    path = read_gcode(CORPUS / "printer-dialects.gcode", chord_tol=0.001)
    starts = [*path.run_starts, len(path.points)]
    runs = [path.points[a:b] for a, b in itertools.pairwise(starts)]
    assert len(runs) == 4
    first = runs[0]
    np.testing.assert_array_equal(
        first[[0, 1, -2, -1]], [[0, 0, 0.2], [20, 0, 0.2], [20, 20, 0.2], [0, 20, 0.2]]
    )
    arc = first[1:-1]  # G2 X20 Y20 I0 J10: clockwise about (20, 10) through (10, 10)
    np.testing.assert_allclose(np.hypot(arc[:, 0] - 20, arc[:, 1] - 10), 10, atol=1e-9)
    assert distance_to_polyline(arc, [10, 10, 0.2]) < 0.001 + 1e-9
    assert np.all(arc[:, 0] <= 20 + 1e-9)
    np.testing.assert_array_equal(runs[1], [[0, 10, 0.2], [10, 10, 0.2]])  # after G10 + travel
    # retract, lift, travel, prime; then M205 X5 Y5 (a jerk limit), G92 E0, M82: E 0.3 grows
    np.testing.assert_array_equal(runs[2], [[10, 0, 0.4], [0, 0, 0.4], [5, 5, 0.4]])
    np.testing.assert_array_equal(runs[3], [[5, 10, 0.4], [5, 15, 0.4]])  # E 0.3 again: travel
    assert not np.any(np.all(path.points[:, :2] == [5, 5], axis=1) & (path.points[:, 2] < 0.4))
    assert not np.any(np.isin(path.points[:, 0], [500, 8]))


@pytest.mark.parametrize(
    "line",
    [
        "M201 X500 Y500 Z100 E5000",
        "M203 X200 Y200 Z12 E120",
        "M204 P1250 R1250 T1250",
        "M205 X8.00 Y8.00 Z0.40 E4.50",
        "M73 P1 R70",
        "M84 X Y E",
        "M117 Printing... (layer 1",
        "M140 S60",
        "M190 S60",
        "M106 S255",
        "T0",
        "T1",
        "SET_VELOCITY_LIMIT ACCEL=5000",
        "EXCLUDE_OBJECT_START NAME=part_id_0",
        "G29 G",
        "G4 P500",
        "G10",
        "G11",
    ],
)
def test_non_motion_lines_never_move_the_tool(tmp_path: Path, line: str) -> None:
    text = f"M83\nG1 X10 Y0 E1\nG2 X20 Y0 I5 J0 E1\n{line}\nG1 X20 Y10 E1\n"
    plain = read_gcode(write(tmp_path, text.replace(f"{line}\n", "")))
    path = read_gcode(write(tmp_path, text))
    if line == "G29 G":  # bed levelling: the position is unknown until X Y Z are given
        np.testing.assert_array_equal(path.points[-1], plain.points[-2])
        return
    np.testing.assert_array_equal(path.points, plain.points)
    np.testing.assert_array_equal(path.run_starts, plain.run_starts)


def test_absolute_e_across_resets_and_retracts(tmp_path: Path) -> None:
    text = (
        "M82\nG92 E0\nG1 X1 E1\nG1 X2 E2\nG1 E1.2 ; retract\nG1 X5 ; travel\nG1 E2 ; prime\n"
        "G1 X6 E3\nG92 E0\nG1 X7 E0.5\nG1 X8 E0.4 ; wipe while retracting\nG1 X9 E1\n"
    )
    path = read_gcode(write(tmp_path, text))
    np.testing.assert_array_equal(path.points[:, 0], [0, 1, 2, 5, 6, 7, 8, 9])
    np.testing.assert_array_equal(path.run_starts, [0, 3, 6])
    motion = read_gcode(write(tmp_path, text), feed="motion")
    np.testing.assert_array_equal(motion.points[:, 0], [0, 1, 2, 5, 6, 7, 8, 9])
    np.testing.assert_array_equal(motion.run_starts, [0])


def test_auto_is_motion_without_extrusion(tmp_path: Path) -> None:
    path = read_gcode(write(tmp_path, "G1 X1\nG1 X1 Y1\n"))
    np.testing.assert_array_equal(path.points, [[0, 0, 0], [1, 0, 0], [1, 1, 0]])
    with pytest.raises(InputError, match="no extruding move"):
        read_gcode(write(tmp_path, "G1 X1\nG1 X1 Y1\n"), feed="extrusion")


def test_clip_box_and_bad_clip(tmp_path: Path) -> None:
    text = "M83\nG1 X10 E1\nG1 X10 Y10 E1\nG1 X30 Y10 E1\nG1 X30 Y30 E1\n"
    path = read_gcode(write(tmp_path, text), clip={"x": (0, 20), "y": (-1, 20), "z": (0, 1)})
    np.testing.assert_array_equal(path.points, [[0, 0, 0], [10, 0, 0], [10, 10, 0]])
    with pytest.raises(InputError, match=r"argument: clip.z: expected low <= high, got \[2, 1\]"):
        read_gcode(write(tmp_path, text), clip={"z": (2, 1)})
    with pytest.raises(InputError, match=r"argument: clip: expected ranges of 'x', 'y'"):
        read_gcode(write(tmp_path, text), clip={"q": (2, 1)})
    with pytest.raises(
        InputError, match=r"no extruding move \(E growing\) that moves the tool within clip"
    ):
        read_gcode(write(tmp_path, text), clip={"z": (5, 6)})
    with pytest.raises(InputError, match="argument: feed: expected one of"):
        read_gcode(write(tmp_path, text), feed="deposit")  # type: ignore[arg-type]


def test_bed_levelling_loses_the_position(tmp_path: Path) -> None:
    # Prusa's MK3 start: G80 (mesh levelling, after heaters) then a Y-only move and a purge
    text = (
        "M104 S215\nG28 W\nG80\nG1 Y-3 F1000\nM83\nG1 X60 E9\nG1 Z0.2\nG1 X100 E12.5\n"
        "G1 X0 Y0 Z0.2\nG1 X5 E1\n"
    )
    path = read_gcode(write(tmp_path, text))
    # G1 X60 E9 starts where G80 left the nozzle: not feed; once Z is given the purge is
    np.testing.assert_array_equal(
        path.points, [[60, -3, 0.2], [100, -3, 0.2], [0, 0, 0.2], [5, 0, 0.2]]
    )
    np.testing.assert_array_equal(path.run_starts, [0, 2])


# -------------------------------------------------------------------- RS-274 dialect
def test_arcs_in_three_planes() -> None:
    path = read_gcode(CORPUS / "cam-arcs.nc", chord_tol=0.001)
    p = path.points
    assert path.n_runs == 1
    ends = [np.flatnonzero(np.all(np.isclose(p, e, atol=1e-12), axis=1))[0]
            for e in ([10, 0, 0], [0, 10, 0], [0, 10, 20], [0, 0, 30])]  # fmt: skip
    g17, g18, g19, full = (
        p[ends[0] : ends[1] + 1],
        p[ends[1] : ends[2] + 1],
        p[ends[2] : ends[3] + 1],
        p[ends[3] :],
    )
    # G3 X0 Y10 I-10 J0: counter-clockwise quarter about the origin, z = 0
    np.testing.assert_allclose(np.hypot(g17[:, 0], g17[:, 1]), 10, atol=1e-9)
    assert np.all(g17[:, :2] >= -1e-9) and np.all(g17[:, 2] == 0)
    # G18 G2 X0 Z20 I0 K10: in the ZX plane about (x 0, z 10), clockwise seen from +y: via x = 10
    np.testing.assert_allclose(np.hypot(g18[:, 0], g18[:, 2] - 10), 10, atol=1e-9)
    assert np.all(g18[:, 1] == 10) and np.all(g18[:, 0] >= -1e-9)
    assert distance_to_polyline(g18, [10, 10, 10]) < 0.001 + 1e-9
    # G19 G2 Y0 Z30 J-10 K0: in the YZ plane about (y 0, z 20), clockwise seen from +x: the
    # long way, through (y -10, z 20) and (y 0, z 10)
    np.testing.assert_allclose(np.hypot(g19[:, 1], g19[:, 2] - 20), 10, atol=1e-9)
    assert np.all(g19[:, 0] == 0)
    for via in ([0, -10, 20], [0, 0, 10]):
        assert distance_to_polyline(g19, via) < 0.001 + 1e-9
    # G90.1 G2 X0 Y0 I5 J0: a full clockwise circle about the absolute centre (5, 0), z 30
    np.testing.assert_allclose(np.hypot(full[:, 0] - 5, full[:, 1]), 5, atol=1e-9)
    np.testing.assert_array_equal(full[[0, -1]], [[0, 0, 30], [0, 0, 30]])
    assert full[1, 1] > 0  # clockwise from (0, 0) about (5, 0) goes up first
    np.testing.assert_array_equal(path.travel, [[10, 0, 0], [0, 0, 50]])


def test_canned_cycles_are_expanded() -> None:
    path = read_gcode(CORPUS / "cam-canned.nc")
    clear = 0.254  # G83 rapids back to 0.010 inch above the last peck
    feeds = [
        [[10, 0, 2], [10, 0, -5]],  # G98 G81: from R down to Z
        [[20, 0, 2], [20, 0, -5]],
        [[30, 0, 1], [30, 0, -1]],  # G99 G83 Q2: pecks of 2 mm from R 1
        [[30, 0, -1 + clear], [30, 0, -3]],
        [[30, 0, -3 + clear], [30, 0, -4]],
        [[35, 0, 2], [35, 0, -1]],  # G91 G81 X5 R-8 Z-3 L2 from z 10: R at 2, Z at -1
        [[40, 0, 2], [40, 0, -1]],
    ]
    np.testing.assert_allclose(path.points, np.concatenate(feeds), atol=1e-12)
    np.testing.assert_array_equal(path.run_starts, np.arange(0, 14, 2))
    travel = path.travel
    # G98 retracts to the starting z (10), G99 to R
    np.testing.assert_array_equal(travel[3], [10, 0, 10])
    np.testing.assert_array_equal(travel[14], [30, 0, 10])  # G0 Z10 after G80
    np.testing.assert_allclose(travel[-1], [40, 0, 2])


def test_g92_offsets_and_inches(tmp_path: Path) -> None:
    text = "G1 X10 Y5\nG92 X0 Y0 Z1\nG1 X5\nG91 G1 Z1\nG90 G20 G1 X1\nG92.1\nG21 G1 Y0\nG92.2\n"
    path = read_gcode(write(tmp_path, text))
    expected = [[0, 0, 0], [10, 5, 0], [15, 5, 0], [15, 5, 1], [10 + 25.4, 5, 1], [35.4, 0, 1]]
    np.testing.assert_allclose(path.points, expected, atol=1e-12)


def test_tool_length_comp_and_program_number_do_not_move_the_path(tmp_path: Path) -> None:
    text = "O0042 (PART)\nT3 M6\nG0 G43 H3 Z5.\nG1 X10. F100\nG49\nG1 Y10.\nM30\n"
    path = read_gcode(write(tmp_path, text))
    np.testing.assert_array_equal(path.points, [[0, 0, 5], [10, 0, 5], [10, 10, 5]])


REFUSALS = [
    ("G41 D1 G1 X5", "cutter compensation (G41/G42) is not supported: the tool-centre path "
     "depends on the tool's radius; give the centre path (G40)"),
    ("G42 G1 X5", "cutter compensation (G41/G42) is not supported: the tool-centre path "
     "depends on the tool's radius; give the centre path (G40)"),
    ("G53 G0 Z0", "machine coordinates (G53) are not supported: the machine origin is not in "
     "the file"),
    ("G55", "work offset G55 is not supported: its values are not in the file (give the path "
     "in G54)"),
    ("G59.1", "work offset G59.1 is not supported: its values are not in the file (give the "
     "path in G54)"),
    ("G10 L2 P1 X0 Y0", "G10 L or G10 with axes (setting work or tool offsets) is not "
     "supported: the values would change the path"),
    ("o100 sub", "O-word subroutines and control flow are not supported"),
    ("O<probe> call", "O-word subroutines and control flow are not supported"),
    ("#1 = 5", "# parameters and [ ] or { } expressions are not supported: give numbers"),
    ("G1 X[1 + 2]", "# parameters and [ ] or { } expressions are not supported: give numbers"),
    ("G1 X{move.x}", "# parameters and [ ] or { } expressions are not supported: give numbers"),
    ("while iterations < 3", "RepRapFirmware meta commands (if, while, var, ...) are not "
     "supported"),
    ("M98 P1000", "subprogram calls (M98) are not supported"),
    ("G87 X1 Z-1 R1", "back boring (G87) is not supported"),
    ("G88 X1 Z-1 R1", "boring with a manual retract (G88) is not supported: the retract is "
     "not in the file"),
    ("G92", "G92 without axes is not supported: firmwares differ (all axes to zero, or "
     "nothing)"),
    ("G18 G81 X1 Z-1 R1", "canned cycles are supported in the XY plane (G17) only"),
    ("G83 X1 Z-1 R1", "G83 needs a positive peck depth Q"),
    ("G81 X1", "G81 needs its retract plane R and its depth Z"),
    *[(f"G1 X5 {a}90", f"rotary or extra axis {a} is not supported: it changes the tool's pose "
       "or adds an axis the path cannot hold") for a in "ABCUVW"],
]  # fmt: skip


@pytest.mark.parametrize(("line", "why"), REFUSALS, ids=[r[0] for r in REFUSALS])
def test_refusals_name_the_line_and_the_feature(tmp_path: Path, line: str, why: str) -> None:
    path = write(tmp_path, f"G21 G90\nG1 X1 Y1\n{line}\nG1 X5\n")
    with pytest.raises(InputError) as err:
        read_gcode(path)
    assert str(err.value) == f"{path}: line 3: cannot parse '{line}': {why}"


def test_a_tab_is_quoted_as_a_space(tmp_path: Path) -> None:
    path = write(tmp_path, "G1 X1\nG1\tX1 Q\n")
    with pytest.raises(InputError, match=re.escape("line 2: cannot parse 'G1 X1 Q': 'Q' is")):
        read_gcode(path)
