"""G-code as each firmware runs it: E modes per flavour, the flavour a slicer states,
RepRapFirmware's special moves, Bambu's G29.1, words that are not axes, CR-only files.

Each expectation is what the firmware's source does (cited in each test), worked out by
hand: which moves extrude (E grows) and so make the feed runs.
"""

from __future__ import annotations

import io
import itertools
from pathlib import Path

import numpy as np
import pytest

from stiffmap.errors import InputError
from stiffmap.paths import read_gcode
from stiffmap.paths.gcode import trace_gcode
from stiffmap.paths.gcode_flavors import FLAVOR_RULES, flavor_in_header
from stiffmap.study.parse import load_study

from conftest import zigzag_study

CORPUS = Path(__file__).parents[1] / "data" / "gcode"


def write(tmp_path: Path, text: str | bytes, name: str = "probe.gcode") -> Path:
    path = tmp_path / name
    path.write_bytes(text.encode() if isinstance(text, str) else text)
    return path


def extruding(path: Path, flavor: str) -> list[list[float]]:
    """The x of each feed run's points, read with ``feed = "extrusion"``."""
    toolpath = read_gcode(path, feed="extrusion", flavor=flavor)  # type: ignore[arg-type]
    bounds = [*toolpath.run_starts.tolist(), len(toolpath.points)]
    return [toolpath.points[a:b, 0].tolist() for a, b in itertools.pairwise(bounds)]


def trace_extrudes(path: Path, flavor: str) -> list[bool]:
    """Whether each move after the start extrudes, from :func:`trace_gcode`."""
    trace = trace_gcode(path, flavor=flavor)  # type: ignore[arg-type]
    return ((trace.kinds[1:] & 2) != 0).tolist()


# Moves: X0 (travel), X10 E5 (relative), X20 E3, X30 E4, each on its own line.
M83_THEN_M82 = "G21\nG90\nG0 X0 Y0\nM83\nG1 X10 E5\nM82\nG1 X20 E3\nG1 X30 E4\n"
G91_THEN_G90 = "G21\nG90\nG0 X0 Y0\nG91\nG1 X10 E5\nG90\nG1 X20 E3\nG1 X30 E4\n"
M83_THEN_G90 = "G21\nG90\nG0 X0 Y0\nM83\nG1 X10 E1\nG90\nG1 X20 E1\nG1 X30 E1\n"


@pytest.mark.parametrize("flavor", ["marlin", "klipper"])
def test_relative_e_then_m82_retracts(tmp_path: Path, flavor: str) -> None:
    """Marlin (``gcode/gcode.cpp`` ``get_destination_from_command``: a relative E adds to
    ``current_position.e``) and Klipper (``klippy/extras/gcode_move.py`` ``cmd_G1``:
    ``self.last_position[3] += v``): after ``M83``, ``G1 X10 E5``, ``M82`` the extruder is
    at 5, so ``G1 X20 E3`` retracts (travel) and ``G1 X30 E4`` extrudes."""
    path = write(tmp_path, M83_THEN_M82)
    assert trace_extrudes(path, flavor) == [False, True, False, True]
    assert extruding(path, flavor) == [[0.0, 10.0], [20.0, 30.0]]


def test_reprap_relative_e_leaves_the_absolute_position(tmp_path: Path) -> None:
    """RepRapFirmware, ``src/GCodes/GCodes.cpp`` ``LoadExtrusionAndFeedrateFromGCode``: in
    relative mode (``drivesRelative``) the amount is the word itself and
    ``latestVirtualExtruderPosition`` is not changed; in absolute mode the amount is the word
    minus that position. After ``M83``, ``G1 X10 E5``, ``M82`` the position is still 0, so
    ``G1 X20 E3`` extrudes 3 and ``G1 X30 E4`` 1: one run."""
    path = write(tmp_path, M83_THEN_M82)
    assert trace_extrudes(path, "reprap") == [False, True, True, True]
    assert extruding(path, "reprap") == [[0.0, 10.0, 20.0, 30.0]]


@pytest.mark.parametrize("flavor", ["marlin", "klipper", "reprap"])
def test_relative_coordinates_then_g90_retract(tmp_path: Path, flavor: str) -> None:
    """``G91``, ``G1 X10 E5``, ``G90``, ``G1 X20 E3``, ``G1 X30 E4`` (moves in x: 0, 10, 20,
    30; the G91 move is X+10).

    - Marlin (``gcode/gcode.h`` ``GcodeSuite::set_relative_mode``: G91 sets every axis
      relative, E included; G90 clears them all): E5 is relative and adds to 0, G90 makes
      E absolute, E3 retracts from 5.
    - Klipper (``gcode_move.py`` ``cmd_G1``: E relative while ``not absolute_coord``): the
      same.
    - RepRapFirmware (``src/GCodes/GCodes2.cpp``, G91 sets ``axesRelative`` only): E5 is
      absolute all along; E3 then retracts from 5.
    Every flavour: extruding, retract, extruding."""
    path = write(tmp_path, G91_THEN_G90)
    assert trace_extrudes(path, flavor) == [False, True, False, True]
    assert extruding(path, flavor) == [[0.0, 10.0], [20.0, 30.0]]


def test_g90_after_m83_marlin_makes_e_absolute(tmp_path: Path) -> None:
    """Marlin, ``gcode/gcode.cpp`` ``process_parsed_command``: ``case 90:
    set_relative_mode(false)``, which sets ``axis_relative = 0`` and so clears ``E_MODE_REL``
    that M83 (``set_e_relative``) set: E is absolute again. After ``M83``, ``G1 X10 E1`` the
    extruder is at 1; ``G1 X20 E1`` and ``G1 X30 E1`` do not grow it: travel."""
    path = write(tmp_path, M83_THEN_G90)
    assert trace_extrudes(path, "marlin") == [False, True, False, False]
    assert extruding(path, "marlin") == [[0.0, 10.0]]


@pytest.mark.parametrize("flavor", ["klipper", "reprap"])
def test_g90_after_m83_klipper_and_reprap_keep_e_relative(tmp_path: Path, flavor: str) -> None:
    """Klipper, ``klippy/extras/gcode_move.py``: ``cmd_G90`` sets ``absolute_coord`` only
    and ``cmd_M83`` ``absolute_extrude = False``, which ``cmd_G1`` keeps reading as relative.
    RepRapFirmware, ``src/GCodes/GCodes2.cpp`` ``HandleGcode`` ``case 90`` sets
    ``axesRelative`` only; ``HandleMcode`` ``case 83`` set ``drivesRelative``. Each E1 then
    extrudes: one run 0-30."""
    path = write(tmp_path, M83_THEN_G90)
    assert trace_extrudes(path, flavor) == [False, True, True, True]
    assert extruding(path, flavor) == [[0.0, 10.0, 20.0, 30.0]]


def test_klipper_g91_keeps_e_relative_after_m82(tmp_path: Path) -> None:
    """Klipper, ``gcode_move.py`` ``cmd_G1``: ``absolute_coord = self.absolute_coord`` and
    for E ``if not self.absolute_extrude: absolute_coord = False`` — under G91 E is relative
    whatever M82 said. Marlin (``set_e_absolute`` after ``set_relative_mode(true)``) and
    RepRapFirmware (``drivesRelative = false``) read ``G91 M82`` as absolute E.
    ``G1 X10 E2`` then ``G1 X10 E1``: relative, both extrude; absolute, the second retracts."""
    path = write(tmp_path, "G0 X0 Y0\nG91\nM82\nG1 X10 E2\nG1 X10 E1\n")
    assert trace_extrudes(path, "klipper") == [False, True, True]
    assert trace_extrudes(path, "marlin") == [False, True, False]
    assert trace_extrudes(path, "reprap") == [False, True, False]


@pytest.mark.parametrize("flavor", ["marlin", "klipper", "reprap"])
def test_g92_e_sets_the_absolute_position(tmp_path: Path, flavor: str) -> None:
    """``G92 E`` names the extruder position in every flavour (Marlin ``gcode/geometry/
    G92.cpp`` ``GcodeSuite::G92``: ``current_position.e = v``; Klipper ``cmd_G92``:
    ``base_position[3] = last_position[3] - offset``; RepRapFirmware ``GCodes3.cpp``
    ``SetPositions``: ``latestVirtualExtruderPosition = gb.GetDistance()``). After
    ``G92 E10`` an ``E9`` retracts, an ``E11`` extrudes."""
    path = write(tmp_path, "G0 X0 Y0\nG1 X10 E20\nG92 E10\nG1 X20 E9\nG1 X30 E11\n")
    assert trace_extrudes(path, flavor) == [False, True, False, True]


def test_fast_and_general_lines_agree(tmp_path: Path) -> None:
    """The same moves written as common lines (read the fast way) and with the words in
    another order (read the general way) give the same runs in every flavour."""
    fast = M83_THEN_M82 + M83_THEN_G90 + G91_THEN_G90
    slow = "".join(
        line.replace("G1 X", "G1 F1200 X") + "\n" for line in fast.splitlines()
    )  # F first: not a common line
    for flavor in FLAVOR_RULES:
        a = read_gcode(write(tmp_path, fast, "a.gcode"), flavor=flavor)  # type: ignore[arg-type]
        b = read_gcode(write(tmp_path, slow, "b.gcode"), flavor=flavor)  # type: ignore[arg-type]
        np.testing.assert_array_equal(a.points, b.points)
        np.testing.assert_array_equal(a.run_starts, b.run_starts)


# ------------------------------------------------------------------ the flavour stated in a file
@pytest.mark.parametrize(
    ("text", "flavor"),
    [
        (";FLAVOR:Marlin\n", "marlin"),
        (";FLAVOR:RepRap\n", "reprap"),  # CuraEngine flavorToString: "RepRap (RepRap)"
        (";FLAVOR:Griffin\n", "marlin"),
        ("; gcode_flavor = reprapfirmware\n", "reprap"),
        ("; gcode_flavor = klipper\r\n", "klipper"),
        ("; gcode_flavor = marlin2\n", "marlin"),
        ("; gcode_flavor = reprap\n", "marlin"),  # PrusaSlicer's "RepRap/Sprinter"
        ("; gcode_flavor = smoothie\n", "marlin"),
        ("G1 X1 ; gcode_flavor = klipper\n", "marlin"),  # not a statement of its own
        ("", "marlin"),
    ],
)
def test_flavor_in_header(text: str, flavor: str) -> None:
    """What each slicer writes: Cura ``;FLAVOR:`` at the top, PrusaSlicer and its family
    ``; gcode_flavor = `` in the configuration block at the end (here after 1 MB of moves)."""
    assert flavor_in_header(io.BytesIO(text.encode()))[0] == flavor
    moves = b"G1 X1 Y1 E1\n" * 100_000
    assert flavor_in_header(io.BytesIO(moves + text.encode()))[0] == flavor


def test_corpus_files_state_their_flavor() -> None:
    """Cura writes ``;FLAVOR:Marlin`` as its first line; PrusaSlicer and Slic3r with their
    defaults ``; gcode_flavor = reprap`` (RepRap/Sprinter) near the end: all Marlin's rules."""
    sliced = [p for s in ("prusaslicer", "slic3r", "cura") for p in CORPUS.glob(f"*-{s}.gcode")]
    assert len(sliced) == 6
    for path in sliced:
        with path.open("rb") as handle:
            flavor, stated = flavor_in_header(handle)
        assert flavor == "marlin"
        assert stated in (";FLAVOR:Marlin", "; gcode_flavor = reprap")


def test_auto_takes_the_stated_flavor(tmp_path: Path) -> None:
    """``flavor = "auto"`` reads ``M83_THEN_G90`` by the rules the file states."""
    for stated, runs in (
        ("; gcode_flavor = klipper", [[0.0, 10.0, 20.0, 30.0]]),
        (";FLAVOR:RepRap", [[0.0, 10.0, 20.0, 30.0]]),
        (";FLAVOR:Marlin", [[0.0, 10.0]]),
        ("; generated by hand", [[0.0, 10.0]]),  # none stated: Marlin
    ):
        path = write(tmp_path, stated + "\n" + M83_THEN_G90)
        assert extruding(path, "auto") == runs


def study_with_path(tmp_path: Path, path_lines: str) -> Path:
    """A small study file whose ``[study.path]`` table is ``path_lines``."""
    zigzag = zigzag_study()
    start = zigzag.index("[study.path]\n")
    end = zigzag.index("[study.placements]")
    text = zigzag[:start] + "[study.path]\n" + path_lines + "\n" + zigzag[end:]
    return write(tmp_path, text, "study.toml")


def test_study_file_flavor(tmp_path: Path) -> None:
    """``[study.path] flavor`` reaches the reader; a wrong value is one line."""
    write(tmp_path, M83_THEN_G90, "part.gcode")
    for flavor, n in (("marlin", 2), ("klipper", 4), ("auto", 2)):
        study = study_with_path(
            tmp_path, f'kind = "gcode"\nfile = "part.gcode"\nflavor = "{flavor}"'
        )
        assert len(load_study(study).cases[0].path.points) == n
    study = study_with_path(tmp_path, 'kind = "gcode"\nfile = "part.gcode"\nflavor = "grbl"')
    with pytest.raises(InputError, match=r"flavor.*expected one of") as err:
        load_study(study)
    assert "\n" not in str(err.value)


def test_bad_flavor_argument(tmp_path: Path) -> None:
    path = write(tmp_path, M83_THEN_G90)
    with pytest.raises(InputError, match=r"argument: flavor: expected one of \['auto'"):
        read_gcode(path, flavor="prusa")  # type: ignore[arg-type]


# ------------------------------------------------------------------ other probes
@pytest.mark.parametrize("special", ["H1", "H2", "H3", "H4"])
@pytest.mark.parametrize("flavor", ["marlin", "klipper", "reprap"])
def test_reprap_special_moves_are_refused(tmp_path: Path, special: str, flavor: str) -> None:
    """RepRapFirmware, ``src/GCodes/GCodes.cpp`` ``DoStraightMove``: ``H`` other than 0 makes
    ``moveType``; 1, 3 and 4 move until an endstop triggers (``EnableAxisEndstops``), 2 moves
    motors in raw coordinates. Where the tool ends is not in the file: refused in one line,
    in every flavour (Marlin and Klipper ignore H, but a file that writes it is written for
    RepRapFirmware). ``G1 H0`` is a plain move, and ``G43 H1`` names a tool length offset."""
    path = write(tmp_path, f"G1 X0 Y0 E1\nG1 {special} X-255 F3000\nG1 X5 E2\n")
    with pytest.raises(InputError) as err:
        read_gcode(path, flavor=flavor)  # type: ignore[arg-type]
    assert str(err.value) == (
        f"{path}: line 2: cannot parse 'G1 {special} X-255 F3000': G1 {special} is a "
        "RepRapFirmware special move (H1, H3, H4: until an endstop triggers; H2: single "
        "motors) and is not supported: where it ends is not in the file (home with G28)"
    )
    plain = write(tmp_path, "G1 X0 Y0 E1\nG1 H0 X10\nG43 H1 G1 X20 E2\n", "plain.gcode")
    assert read_gcode(plain).points[:, 0].tolist() == [10.0, 20.0]


def test_bambu_g29_1_is_no_move(tmp_path: Path) -> None:
    """Bambu Studio's start G-code ``G29.1 Z{+0.0} ; clear z-trim value first`` sets a Z
    offset: no move, and unlike G29 the position stays known."""
    path = write(tmp_path, "G0 X0 Y0 Z0.2\nG29.1 Z-0.04\nG1 X5 E2\nG1 X5 Y5 E3\n")
    toolpath = read_gcode(path)
    np.testing.assert_array_equal(toolpath.points, [[0, 0, 0.2], [5, 0, 0.2], [5, 5, 0.2]])
    assert toolpath.n_runs == 1
    assert [s.what for s in trace_gcode(path).steps] == ["line", "line", "line"]


@pytest.mark.parametrize(
    ("line", "why"),
    [
        ("G17 C1", "word C is not supported here: G17 takes no C word and the line does not move"),
        (
            "G90 G21 U0",
            "word U is not supported here: G90 G21 takes no U word and the line does not move",
        ),
        (
            "G1 X5 C1",
            "rotary or extra axis C is not supported: it changes the tool's pose or adds "
            "an axis the path cannot hold",
        ),
        (
            "C1",
            "rotary or extra axis C is not supported: it changes the tool's pose or adds an "
            "axis the path cannot hold",
        ),
    ],
)
def test_word_or_axis(tmp_path: Path, line: str, why: str) -> None:
    """A letter A B C U V W on a line that does not move is a word of its command, not an axis;
    on a move (or a modal move, ``C1`` after ``G1``) it is an extra axis."""
    path = write(tmp_path, f"G1 X0 Y0\n{line}\nG1 X5\n")
    with pytest.raises(InputError) as err:
        read_gcode(path)
    assert str(err.value) == f"{path}: line 2: cannot parse '{line}': {why}"


def test_cr_only_line_ends_are_refused(tmp_path: Path) -> None:
    """A file with classic Mac OS line ends (CR only) is refused at line 1 with what it is;
    a CR inside one line of an LF file is refused at that line; CRLF reads as LF."""
    text = "G21\nG90\nG1 X0 Y0 E1\nG1 X10 E2\nG1 X10 Y10 E3\n"
    path = write(tmp_path, text.replace("\n", "\r"))
    with pytest.raises(InputError) as err:
        read_gcode(path)
    assert str(err.value) == (
        f"{path}: line 1: the file uses CR-only line ends (classic Mac OS): expected LF or "
        "CRLF line ends (convert it, e.g. with tr '\\r' '\\n')"
    )
    mixed = write(tmp_path, text.replace("G1 X10 E2\n", "G1 X10\rE2\n"), "mixed.gcode")
    with pytest.raises(InputError, match=r"line 4: .*a carriage return inside a line: expected"):
        read_gcode(mixed)
    crlf = write(tmp_path, text.replace("\n", "\r\n"), "crlf.gcode")
    plain = write(tmp_path, text, "plain.gcode")
    np.testing.assert_array_equal(read_gcode(crlf).points, read_gcode(plain).points)
