"""Read the feed moves of a G-code file as a :class:`~stiffmap.paths.toolpath.Toolpath`.

Two dialects are understood: printer G-code (Marlin, RepRapFirmware, Klipper, as written by
PrusaSlicer, SuperSlicer, OrcaSlicer, Cura, Slic3r, ...) and RS-274 CAM output (Fanuc, Haas,
LinuxCNC, Mach3, GRBL style). What is read, read past and refused is listed in
:func:`read_gcode` and in ``docs/gcode.md``.

The file is read in blocks of whole lines. A common line (``G0``/``G1`` with X Y Z E F S
words in any order, or a ``;`` comment) costs one step of a precompiled regular expression;
a plain M-code line or G2/G3 arc line one more; other lines are split into words (the
general way, which :func:`trace_gcode` takes for every line: the tests hold both to the same
moves). The E-mode rules of the file's firmware come from :mod:`stiffmap.paths.gcode_flavors`.
Every move's end point goes to a flat ``array('d')`` buffer, with one byte saying what kind
of move it was and one integer, its line; which moves are feed (``feed``, ``clip``) is
decided at the end with NumPy. Memory grows with the number of moves, not with the file.
"""

from __future__ import annotations

import math
import re
from array import array
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from os import PathLike
from typing import BinaryIO, Literal

import numpy as np

from stiffmap.errors import InputError
from stiffmap.limits import MAX_STREAM_BYTES, open_input
from stiffmap.paths.gcode_flavors import FLAVOR_RULES, FLAVORS, FlavorRules, flavor_in_header
from stiffmap.paths.toolpath import (
    DEFAULT_THRESHOLD_DEG,
    DUPLICATE_TOL,
    MAX_COORDINATE_MM,
    Toolpath,
    check_number,
    find_turning,
    threshold_rad,
)
from stiffmap.validate import display_name

__all__ = ["FEED_MODES", "FLAVORS", "GcodeTrace", "LineStep", "read_gcode", "trace_gcode"]

FEED_MODES = ("auto", "extrusion", "motion")
"""Values of ``read_gcode(feed=...)``."""

_NUMBER = rb"[+-]?+(?:[0-9]++(?:\.[0-9]*+)?+|\.[0-9]++)"
_WORD = re.compile(rb"([A-Z])[ \t]*+(" + _NUMBER + rb")?+|(\S)")
"""A word (a letter and its number, the number possibly missing) or a stray character."""


def _fast_word(letter: bytes, capture: bool) -> bytes:
    """Pattern of one optional word of a common line, its number captured or not."""
    number = b"(" + _NUMBER + b")" if capture else _NUMBER
    return b"(?:" + letter + number + rb"[ \t]*+)?+"


def _once(letter: bytes) -> bytes:
    """Pattern of a word whose number is captured, with no word of the same letter after it
    (before the line's ``;`` comment)."""
    return letter + b"(" + _NUMBER + rb")(?![^;\n]*" + letter + b")"


_PLAIN_END = rb")[ \t]*+)*+(?:;[\x01-\x09\x0b\x0c\x0e-\x7f]*+)?+\r?+"
_LINE = re.compile(
    rb"[ \t]*+(?:;[\x01-\x09\x0b-\x7f]*+)?+\r?+\n"
    + rb"|[ \t]*+(?=[NGXYZEF])(?:N[0-9]++[ \t]*+)?+(?:G0?([01])[ \t]*+)?+"
    + b"".join(_fast_word(letter, letter != b"F") for letter in (b"X", b"Y", b"Z", b"E", b"F"))
    + rb"(?:;[\x01-\x09\x0b-\x7f]*+)?+\r?+\n"
    + rb"|()[ \t]*+(?:N[0-9]++[ \t]*+)?+(?:G0?([01])[ \t]*+)?+(?:(?:"
    + b"|".join(_once(letter) for letter in (b"X", b"Y", b"Z", b"E"))
    + b"|[FS]"
    + _NUMBER
    + _PLAIN_END
    + rb"\n|([^\n]*)\n"
)
"""One line and its newline. A blank or ``;`` comment line gives no group; a common line
``N.. G0/G1 X.. Y.. Z.. E.. F.. ;...`` (ASCII, upper case, words in this order) gives groups
1-5: motion digit, X, Y, Z, E; a line that is common but for the order of its words (``G0``,
``G1`` or no G word, X Y Z E each once, F, S, spaces optional: Cura's ``G0 F.. X..``, a
laser's ``G1X..Y..S..``) gives an empty group 6 and the same in groups 7-11; any other line
gives group 12, its text.
Possessive quantifiers spare the regular expression engine from saving backtracking state."""
_PLAIN_M = re.compile(
    rb"[ \t]*+(?:N[0-9]++[ \t]*+)?+M([0-9]++)(?:[ \t]++[A-FH-LN-Z](?:"
    + _NUMBER
    + rb")?+)*+"
    + rb"[ \t]*+(?:;[\x01-\x09\x0b\x0c\x0e-\x7f]*+)?+\r?+"
)
"""(The whole text of) a plain M-code line: one M code and words of other letters but G and M
(``M104 S215``, ``M106 S255``, ``M204 P800 T500``, ``M73 P1 R70``); group 1 its number."""
_PLAIN_ARC = re.compile(
    rb"[ \t]*+(?:N[0-9]++[ \t]*+)?+(?:G0?([23])[ \t]*+)?+(?:(?:"
    + b"|".join(_once(letter) for letter in (b"X", b"Y", b"Z", b"E", b"I", b"J", b"K", b"R"))
    + b"|[FS]"
    + _NUMBER
    + _PLAIN_END
)
"""(The whole text of) a plain arc line: ``G2``/``G3`` (or no G word) and X Y Z E I J K R (each
once) F S in any order; groups: the motion digit, X, Y, Z, E, I, J, K, R."""
_ANY_LINE = re.compile(rb"(){0}" * 11 + rb"([^\n]*)\n")
"""Every line and its newline as group 12 (groups 1-11 never match): all go the general way."""

_HEAD = re.compile(rb"[ \t]*+(?:N[ \t]*+[0-9]++[ \t]*+)?+([MT])[ \t]*+([0-9]++(?:\.[0-9]*+)?+)?")
"""A line whose command is an M or T code: its letter and number."""
_IDENTIFIER = re.compile(rb"[ \t]*+([A-Z_][A-Z_][A-Z0-9_]*+)(?![A-Z0-9_])")
"""A line starting with a name of two letters or more: a Klipper or RepRapFirmware command."""
_PROGRAM_NUMBER = re.compile(rb"[ \t]*+(?:N[0-9]++[ \t]*+)?+O[ \t]*+[0-9]++[ \t]*+")
"""A Fanuc-style program number line ``O1234``."""

_META = frozenset(
    b"IF ELIF ELSE WHILE BREAK CONTINUE VAR SET GLOBAL ECHO ABORT RETURN SKIP".split()
)
"""RepRapFirmware meta commands: control flow and variables, which change what runs."""
_MESSAGE_M = frozenset({16.0, 23.0, 28.0, 29.0, 30.0, 32.0, 33.0, 117.0, 118.0, 291.0, 292.0})
"""M-codes whose text after the number is a message or a file name, not words."""
_HEATERS_M = frozenset({104.0, 109.0, 140.0, 190.0})
"""Heater M-codes: a file that sets them is printer G-code (G80 there is bed levelling)."""

_CONTROL = re.compile(rb"[\x00-\x08\x0a-\x0c\x0e-\x1f\x7f]")
"""A control character other than a tab or a carriage return."""
_CHUNK = 1 << 13
"""Moves measured at a time when finding the runs that do not move."""
_BOM = b"\xef\xbb\xbf"
_BLOCK = 1 << 20
"""Bytes read at a time; a line longer than this means the file is not G-code."""
_CR_PROBE = 1 << 16
"""Bytes at the start searched for a carriage return that ends a line without a line feed."""

_INCH = 25.4
_ARC_RADIUS_TOL = 0.01
"""Largest difference (mm) between an arc's start and end radius, or 1e-3 of the radius."""
_MAX_CHORD_ANGLE = math.pi / 2
"""Largest angle (rad) one chord of a linearised arc spans, however loose the tolerance."""
_FEW_CHORDS = 64
"""Arcs of at most this many chords are cut without NumPy."""
_MAX_ARC_CHORDS = 1_000_000
"""Most chords one arc may be cut into (a full circle of 1e9 mm radius at 0.01 mm needs 0.7e6)."""
_MAX_POINTS = 10_000_000
"""Most points a file with arcs or canned cycles may make: they must not turn a small file
into a huge path."""
_PECK_CLEARANCE_IN = 0.010
"""G83 rapids back to this far (inch, 0.254 mm) above the last peck; G73 retracts by it
(LinuxCNC's value)."""

_FEED = 1
"""Kind bit: a feed-rate move (G1, G2, G3, a canned cycle's feed)."""
_EXTRUDES = 2
"""Kind bit: the move's E grows (it deposits material)."""
_INNER = 4
"""Kind bit: an arc's chord point other than its end."""

_MOTION = frozenset({0.0, 1.0, 2.0, 3.0})
_ARCS = (2.0, 3.0)
_CANNED = frozenset({73.0, 74.0, 81.0, 82.0, 83.0, 84.0, 85.0, 86.0, 89.0})
_PLANES = {17.0: (0, 1, 2), 18.0: (2, 0, 1), 19.0: (1, 2, 0)}
"""Arc plane: indices (u, v, w) of its first and second axis and its normal, u x v = w."""
_PASSIVE = frozenset(
    {4.0, 11.0, 40.0, 43.0, 44.0, 49.0, 54.0, 61.0, 61.1, 64.0, 93.0, 94.0, 95.0, 96.0, 97.0}
)
"""G-codes that do not change the path's geometry; they and their words are read past."""
_MODAL = frozenset({17.0, 18.0, 19.0, 20.0, 21.0, 90.0, 91.0, 90.1, 91.1, 98.0, 99.0, 80.0})
_SUPPORTED = " ".join(
    f"G{code:g}"
    for code in sorted(
        {*_MOTION, *_CANNED, *_PASSIVE, *_MODAL, 10.0, 28.0, 29.0, 29.1, 92.0, 92.1, 92.2, 92.3}
    )
)
_REFUSED = {
    **dict.fromkeys(
        (41.0, 42.0, 41.1, 42.1),
        "cutter compensation (G41/G42) is not supported: the tool-centre path depends on the "
        "tool's radius; give the centre path (G40)",
    ),
    53.0: "machine coordinates (G53) are not supported: the machine origin is not in the file",
    **{
        code: f"work offset G{code:g} is not supported: its values are not in the file "
        "(give the path in G54)"
        for code in (54.1, 55.0, 56.0, 57.0, 58.0, 59.0, 59.1, 59.2, 59.3)
    },
    87.0: "back boring (G87) is not supported",
    88.0: "boring with a manual retract (G88) is not supported: the retract is not in the file",
}
_ROTARY = b"ABCUVW"
_WORD_ONCE = frozenset(b"XYZIJKRPQLEABCUVW")
"""Letters that may appear once per line."""
_BEYOND = "expected coordinates within ±1e9 mm"
_G_IS = ord("G")


def read_gcode(
    path: str | PathLike[str],
    *,
    chord_tol: float = 0.01,
    threshold_deg: float = DEFAULT_THRESHOLD_DEG,
    feed: Literal["auto", "extrusion", "motion"] = "auto",
    clip: Mapping[str, tuple[float, float]] | None = None,
    flavor: Literal["auto", "marlin", "klipper", "reprap"] = "auto",
) -> Toolpath:
    """Read the feed moves of a G-code file (printer or RS-274 CAM dialect).

    Read, as the machine executes it: G0 (rapid) and G1 (feed) moves with X Y Z; G2/G3 arcs in
    G17 (XY, centre I J), G18 (ZX, K I) and G19 (YZ, J K) by their centre or radius R
    (negative R: the arc longer than a half circle; a centre with the end at the start: a full
    circle), helical along the plane's normal, cut into chords whose sagitta is at most
    ``chord_tol`` (and at most 90° each); G90/G91 absolute/relative coordinates; G90.1/G91.1
    absolute/relative arc centres; G20/G21 inch/mm; G92 X Y Z (the position is renamed, the
    tool does not move; G92.1/G92.2/G92.3 cancel, suspend and restore that offset); G28 (a
    rapid to 0 of the axes it names, all if none, in the file's coordinates before any G92);
    canned cycles G73 G74 G81-G86 G89 in G17 (each hole's rapids and feeds, G98/G99 retract,
    L repeats, R Z Q sticky); modal motion and canned cycles; E words, absolute or relative
    as the firmware ``flavor`` sets them with M82, M83, G90 and G91 (see below), and G92 E;
    Bambu's G29.1 (a Z offset: no move); comments ``; ...`` and ``( ... )``; ``%`` lines.

    Read past: the words of M and T codes (``M205 X5``, ``M201 X500``, ``M84 X Y E``,
    ``M73 P1 R70`` never move the tool) and the text of message codes (M117, M118, M23, ...);
    Klipper commands (``EXCLUDE_OBJECT_START NAME=...``) and a Fanuc program number
    ``O1234``; F S T H D words; G4 G10 (firmware retract, without L or axes) G11 G40 G43 G44
    G49 G54 G61 G61.1 G64 G80 G93-G97 and their words; G29 (bed levelling, after which the
    position is unknown: moves are travel until X, Y and Z are all given absolutely; the same
    after G80 in a file that set a heater, where G80 is Prusa's mesh levelling).

    Refused, in one line naming the line and the feature: G41/G42 cutter compensation, G53,
    work offsets G54.1 G55-G59.3 and G10 L (their values are not in the file), G87 G88,
    O-word subroutines and control flow, ``#`` parameters and ``[...]`` or ``{...}``
    expressions, RepRapFirmware meta commands (``if``, ``while``, ``var``, ...), M98
    subprogram calls, rotary and extra axes A B C U V W on a move (elsewhere: ``word C``),
    RepRapFirmware's special moves ``G0``/``G1`` with ``H1``-``H4`` (until an endstop
    triggers, or raw motor moves: the end point is not in the file), whatever the flavour,
    a file with CR-only line ends, and any other G-code.

    ``flavor`` decides how M82/M83/G90/G91 set E's mode (:mod:`stiffmap.paths.gcode_flavors`):
    ``"marlin"`` (G90/G91 set E too, the last of G90/G91/M82/M83 wins), ``"klipper"`` (E is
    relative while G91 or M83 is in force), ``"reprap"`` (only M82/M83; a relative E does not
    move the position absolute E words are measured from); ``"auto"`` (default) takes the
    flavour the slicer states in the file (``; gcode_flavor = ...``, ``;FLAVOR:...``) and
    ``"marlin"`` when it states none. In Marlin and Klipper a relative E adds to the
    extruder's position: after ``M83``, ``G1 X10 E5``, ``M82``, the extruder is at 5 and
    ``G1 X20 E3`` retracts.

    Which moves are feed (``feed``): ``"motion"`` takes every G1/G2/G3 move and the feed moves
    of canned cycles (CAM files); ``"extrusion"`` takes every move along which E grows (it
    deposits material), and none that retracts, primes without moving or only travels;
    ``"auto"`` is ``"extrusion"`` when any move of the file extrudes, ``"motion"`` otherwise.
    ``clip`` keeps a feed move only when both its ends lie within the given ranges, a mapping
    of ``"x"``, ``"y"``, ``"z"`` to ``(low, high)`` in mm in the file's coordinates (e.g.
    ``{"z": (0.3, 50.0)}`` drops a first layer's skirt, ``{"x": ..., "y": ..., "z": ...}`` a
    box).

    The position is the origin (0, 0, 0) until the file sets it. Consecutive feed moves make a
    continuous run; any other move ends it, and its end point is kept in ``Toolpath.travel``.
    A run that does not move is dropped. Turning points come from the feed runs only: each
    run's first and last point and its corners sharper than ``threshold_deg`` (see
    :func:`stiffmap.paths.toolpath.turning_points`).

    Parameters
    ----------
    path : str or PathLike
        G-code file (UTF-8 or ASCII text).
    chord_tol : float
        Largest distance (mm) between an arc and the chords that replace it.
    threshold_deg : float
        Turning threshold in degrees.
    feed : {"auto", "extrusion", "motion"}
        Which moves are feed, see above.
    clip : mapping of str to (float, float), optional
        Ranges (mm, file coordinates) of x, y and z that feed moves must lie within.
    flavor : {"auto", "marlin", "klipper", "reprap"}
        The firmware whose E-mode rules the file is read by, see above.

    Returns
    -------
    Toolpath
        The feed runs in mm, in the file's coordinates; ``lines`` gives each point's file
        line (see :func:`trace_gcode` for every move and its modes).

    Raises
    ------
    InputError
        The file cannot be opened or is not text; a line cannot be parsed or uses a refused
        feature (the error names the line number, its text and the feature); a coordinate
        beyond ±1e9 mm; an arc that needs more than a million chords at ``chord_tol``; the file
        has no feed move that moves the tool; a bad ``feed``, ``clip`` or ``flavor``.
    """
    chord_tol = check_number("chord_tol", chord_tol, "argument")
    threshold = threshold_rad(threshold_deg)
    if feed not in FEED_MODES:
        raise InputError("argument", "feed", f"expected one of {list(FEED_MODES)}, got {feed!r}")
    _check_flavor(flavor)
    box = _clip_box(clip)
    source = display_name(path)
    reader = _read(path, source, chord_tol, flavor)
    points, kinds, line_of = reader.moves()
    if feed == "auto":
        feed = "extrusion" if np.any(kinds & _EXTRUDES) else "motion"
    is_feed = (kinds[1:] & (_EXTRUDES if feed == "extrusion" else _FEED)) != 0
    if box is not None:
        inside = np.all((points >= box[0]) & (points <= box[1]), axis=1)
        is_feed &= inside[:-1] & inside[1:]
    feed_points, run_starts, travel, lines = _runs(points, kinds, is_feed, line_of)
    if len(run_starts) == 0:
        what = {
            "motion": "no feed move (G1/G2/G3) that moves the tool",
            "extrusion": "no extruding move (E growing) that moves the tool",
        }[feed]
        raise InputError(source, None, what + (" within clip" if box is not None else ""))
    index, before, after = find_turning(feed_points, run_starts, threshold, source)
    return Toolpath(
        points=feed_points,
        run_starts=run_starts,
        turning_index=index,
        direction_before=before,
        direction_after=after,
        travel=travel,
        lines=lines,
        source=source,
    )


def _check_flavor(flavor: object) -> None:
    """Refuse a ``flavor`` argument that is not one of :data:`FLAVORS`."""
    if not isinstance(flavor, str) or flavor not in FLAVORS:
        raise InputError("argument", "flavor", f"expected one of {list(FLAVORS)}, got {flavor!r}")


def _read(
    path: str | PathLike[str], source: str, chord_tol: float, flavor: str, trace: bool = False
) -> _Reader:
    """A reader after it read the file ``path`` (named ``source`` in errors) by the rules of
    ``flavor`` (``"auto"``: the one the file states)."""
    handle = open_input(path, source, "G-code", MAX_STREAM_BYTES)
    with handle:
        head = handle.read(len(_BOM))
        if head.startswith((b"\xff\xfe", b"\xfe\xff", b"\x00\x00\xfe")):
            raise InputError(
                source, "line 1", "UTF-16 or UTF-32 text (byte-order mark), expected UTF-8 or ASCII"
            )
        if head != _BOM:
            handle.seek(0)
        start = handle.tell()
        first = handle.read(_CR_PROBE)
        handle.seek(start)
        lone = first.find(b"\r")
        while lone != -1 and first[lone + 1 : lone + 2] == b"\n":
            lone = first.find(b"\r", lone + 1)
        if lone != -1 and lone + 1 < len(first) and b"\n" not in first:
            raise InputError(
                source, "line 1", "the file uses CR-only line ends (classic Mac OS): expected "
                "LF or CRLF line ends (convert it, e.g. with tr '\\r' '\\n')"
            )  # fmt: skip
        if flavor == "auto":
            flavor = flavor_in_header(handle)[0]
        reader = _Reader(chord_tol, FLAVOR_RULES[flavor], trace)
        try:
            reader.read(_blocks(handle))
        except _LineError as exc:
            raise InputError(source, f"line {exc.number}", exc.problem) from None
    if not reader.saw_code:
        raise InputError(source, None, "no G-code in the file: it is empty or holds only comments")
    return reader


@dataclass(frozen=True)
class LineStep:
    """One line of a G-code file that moves the tool or sets its position, as read.

    Attributes
    ----------
    line : int
        Line number in the file, from 1.
    first, stop : int
        Its moves are ``GcodeTrace.points[first:stop]`` (none for a G92).
    what : str
        ``"line"`` (G0/G1), ``"arc"`` (G2/G3), ``"home"`` (G28), ``"set"`` (G92, G92.1-3),
        ``"canned"`` (a canned cycle) or ``"lost"`` (G29 or Prusa's G80: position unknown).
    code : float
        The G-code number (0, 1, 2, 3, 28, 92, 92.1, 81, ...).
    absolute, scale, offset, plane, centre_absolute
        The modes the line ran in: G90 (True) or G91; mm per file unit (1 or 25.4); the G92
        offset (mm, ``position = word * scale + offset``), after the line; G17/G18/G19 as
        17.0/18.0/19.0; G90.1 (True) or G91.1.
    named : str
        The axes among X, Y, Z the line names.
    """

    line: int
    first: int
    stop: int
    what: str
    code: float
    absolute: bool
    scale: float
    offset: tuple[float, ...]
    plane: float
    centre_absolute: bool
    named: str


@dataclass(frozen=True)
class GcodeTrace:
    """Every move of a G-code file and the line that made it, as :func:`trace_gcode` read it.

    Attributes
    ----------
    points : ndarray, shape (P, 3)
        The start position (the origin) and every move's end point (mm), in file order, in
        the file's coordinates; an arc's chord points and a canned cycle's moves included.
    kinds : ndarray, shape (P,)
        Whether each move is a feed move (bit 1), extrudes (bit 2), ends an arc's inner chord
        (bit 4).
    lines : ndarray, shape (P,)
        The file line (from 1) of each move; 0 for the start position.
    steps : list of LineStep
        The lines that move the tool or set its position, in file order.
    """

    points: np.ndarray
    kinds: np.ndarray
    lines: np.ndarray
    steps: list[LineStep]


def trace_gcode(
    path: str | PathLike[str],
    *,
    chord_tol: float = 0.01,
    flavor: Literal["auto", "marlin", "klipper", "reprap"] = "auto",
) -> GcodeTrace:
    """Every move of a G-code file with the line and the modes that made it.

    The same interpretation as :func:`read_gcode` (the same moves, the same refusals), every
    line read the general way so that each line's modes are known: a few times slower than
    :func:`read_gcode`. :mod:`stiffmap.paths.gcode_rewrite` writes a file's lines from it.

    Raises
    ------
    InputError
        As :func:`read_gcode`.
    """
    chord_tol = check_number("chord_tol", chord_tol, "argument")
    _check_flavor(flavor)
    reader = _read(path, display_name(path), chord_tol, flavor, trace=True)
    points, kinds, lines = reader.moves()
    assert reader.trace is not None
    return GcodeTrace(points, kinds, lines, reader.trace)


def _clip_box(clip: Mapping[str, tuple[float, float]] | None) -> np.ndarray | None:
    """``clip`` as a ``(2, 3)`` array of low and high corners (mm), or None."""
    if clip is None:
        return None
    if not isinstance(clip, Mapping) or not clip or set(clip) - {"x", "y", "z"}:
        raise InputError(
            "argument", "clip", f"expected ranges of 'x', 'y' and/or 'z', got {clip!r}"
        )
    box = np.array([[-math.inf] * 3, [math.inf] * 3])
    for axis, pair in clip.items():
        name = f"clip.{axis}"
        if not isinstance(pair, list | tuple) or len(pair) != 2:
            raise InputError("argument", name, f"expected [low, high] in mm, got {pair!r}")
        low, high = (check_number(name, v, "argument", positive=False) for v in pair)
        if not low <= high:
            raise InputError("argument", name, f"expected low <= high, got {list(pair)}")
        box[:, "xyz".index(axis)] = low, high
    return box


def _runs(
    points: np.ndarray, kinds: np.ndarray, is_feed: np.ndarray, line_of: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Feed points (N, 3), run starts (R,), travel end points (M, 3) and the feed points' file
    lines (N,) of the moves.

    ``points (P, 3)`` are the start point and every move's end, ``kinds (P,)`` their kind bits,
    ``is_feed (P - 1,)`` whether the move ending at ``points[k + 1]`` is feed and ``line_of
    (P,)`` the line of each. Runs that do not move are dropped.
    """
    n = len(points)
    moved = np.zeros(n - 1, bool)
    for a in range(0, n - 1, _CHUNK):  # in chunks: temporary memory stays small
        step = np.diff(points[a : a + _CHUNK + 1], axis=0)
        moved[a : a + len(step)] = np.einsum("ij,ij->i", step, step) > DUPLICATE_TOL**2
    moved &= is_feed
    edges = np.diff(is_feed.view(np.int8), prepend=np.int8(0), append=np.int8(0))
    first = np.flatnonzero(edges == 1)  # point index where each run begins
    last = np.flatnonzero(edges == -1)  # point index where it ends
    del edges
    still = ~np.logical_or.reduceat(moved, first) if len(first) else np.zeros(0, bool)
    del moved
    if np.any(still):
        mark = np.zeros(n, np.int64)
        np.add.at(mark, first[still], 1)
        np.add.at(mark, last[still], -1)
        is_feed = is_feed & (np.cumsum(mark)[:-1] == 0)
        first, last = first[~still], last[~still]
    is_travel = np.empty(n - 1, bool)
    for a in range(0, n - 1, _CHUNK):
        is_travel[a : a + _CHUNK] = ~is_feed[a : a + _CHUNK] & (
            kinds[a + 1 : a + _CHUNK + 1] < _INNER
        )
    travel = points[1:][is_travel]
    if len(first) and np.all(first[1:] == last[:-1] + 1):  # one stretch: a view, no copy
        stretch = slice(first[0], last[-1] + 1)
        return points[stretch], first - first[0], travel, line_of[stretch]
    keep = np.zeros(n, bool)
    keep[:-1] |= is_feed
    keep[1:] |= is_feed
    index = np.flatnonzero(keep)
    starts = np.searchsorted(index, first).astype(np.int64)
    return points[index], starts, travel, line_of[index]


class _LineError(Exception):
    """A problem with one line; ``number`` (from 1) is filled in by whoever knows it."""

    def __init__(self, raw: bytes, why: str, *, quote: bool = True, number: int = 0) -> None:
        text = raw[:200].decode("utf-8", "replace").replace("\t", " ").strip()
        text = "".join(c if c.isprintable() else "?" for c in text)
        if len(text) > 80:
            text = text[:77] + "..."
        self.problem = f"cannot parse '{text}': {why}" if quote else why
        self.number = number
        super().__init__(self.problem)


def _blocks(handle: BinaryIO) -> Iterator[bytes]:
    """The file in blocks of whole lines, each ending with a newline."""
    carry = b""
    lines = 0
    while True:
        if len(carry) > _BLOCK:
            raise _LineError(
                carry,
                f"longer than {_BLOCK} bytes: not a G-code file",
                quote=False,
                number=lines + 1,
            )
        data = handle.read(_BLOCK)
        if not data:
            if carry:
                yield carry + b"\n"
            return
        data = carry + data
        cut = data.rfind(b"\n") + 1
        block, carry = data[:cut], data[cut:]
        if block:
            lines += block.count(b"\n")
            yield block


class _Reader:
    """The machine's state while a file is read, and the moves so far."""

    def __init__(self, chord_tol: float, rules: FlavorRules, trace: bool = False) -> None:
        self.chord_tol = chord_tol
        self.rules = rules
        self.points = array("d", (0.0, 0.0, 0.0))
        self.kinds = bytearray(1)
        self.pos = [0.0, 0.0, 0.0]  # mm, in the frame before any G92
        self.offset = [0.0, 0.0, 0.0]  # G92: position = file coordinate * scale + offset
        self.saved_offset = [0.0, 0.0, 0.0]
        self.scale = 1.0
        self.absolute = True
        self.centre_absolute = False
        self.e = 0.0  # the extruder position absolute E words are measured from
        self.e_flag = False  # E set relative (M83; in Marlin also G91)
        self.e_relative = False  # E words are relative (self.rules decides from the two)
        self.motion: float | None = None
        self.plane = 17.0
        self.retract_to_r = False  # G99 (else G98)
        self.sticky: dict[int, float] = {}  # canned cycle R Z Q words (file units)
        self.lost = [False, False, False]  # axes whose position is unknown (after G29)
        self.printer = False
        self.saw_code = False
        self.line_of = array("q", (0,))  # file line of each move (0: the start position)
        self.line = 0  # the line being read
        self.trace: list[LineStep] | None = [] if trace else None
        self.step: tuple[str, float] | None = None  # what a traced line did
        self.named: dict[int, None] = {}  # the letters of the last G line

    def moves(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Start point and move end points ``(P, 3)`` (mm), their kind bits ``(P,)`` and the
        file line of each ``(P,)`` (0 for the start point)."""
        points = np.frombuffer(self.points, dtype=np.float64).reshape(-1, 3)
        lines = np.frombuffer(self.line_of, dtype=np.int64)
        return points, np.frombuffer(self.kinds, dtype=np.uint8), lines

    def traced(self, raw: bytes) -> None:
        """:meth:`general`, then a :class:`LineStep` for a line that moves or sets the
        position, with the modes it ran in."""
        first = len(self.kinds)
        self.step = None
        self.named = {}
        self.general(raw)
        if self.step is None and len(self.kinds) == first:
            return
        what, code = self.step or ("line", float(self.motion or 0.0))
        assert self.trace is not None
        self.trace.append(
            LineStep(
                line=self.line, first=first, stop=len(self.kinds), what=what, code=code,
                absolute=self.absolute, scale=self.scale, offset=tuple(self.offset),
                plane=self.plane, centre_absolute=self.centre_absolute,
                named="".join(a for a in "XYZ" if ord(a) in self.named),
            )
        )  # fmt: skip

    def read(self, blocks: Iterable[bytes]) -> None:
        """Read every line of ``blocks``; raises :class:`_LineError` with the line number.

        Common lines work on local copies of the state; any other line goes to
        :meth:`general`, with the state written back before and read again after it.
        """
        lines_before = 0
        scan = (_ANY_LINE if self.trace is not None else _LINE).finditer
        quick = self.trace is None  # plain M-code and arc lines without the general way
        plain_arc, plain_m = _PLAIN_ARC.fullmatch, _PLAIN_M.fullmatch
        extend = self.points.extend
        append = self.kinds.append
        append_line = self.line_of.append
        top = MAX_COORDINATE_MM
        x, y, z = self.pos
        motion, e = self.motion, self.e
        scale, absolute, e_relative = self.scale, self.absolute, self.e_relative
        accumulate = self.rules.relative_e_accumulates
        dx, dy, dz = self.offset
        slow = lost = False
        for block in blocks:
            line = None
            try:
                for number, line in enumerate(scan(block), lines_before + 1):
                    g, xs, ys, zs, es, other, g2, x2, y2, z2, e2, raw = line.groups()
                    if other is not None:  # a common line but for the order of its words
                        g, xs, ys, zs, es = g2, x2, y2, z2, e2
                    elif raw is not None:
                        found = plain_m(raw) if quick else None
                        if found is not None and found[1] != b"98":  # M98: refused below
                            self.saw_code = True
                            self.m_code(float(found[1]))
                            e_relative = self.e_relative
                            continue
                        if quick and not lost:
                            found = plain_arc(raw)
                            if found is not None and (found[1] is not None or motion in _ARCS):
                                self.pos, self.motion, self.e = [x, y, z], motion, e
                                self.line = number
                                self.saw_code = True
                                self.plain_arc(raw, found)
                                x, y, z = self.pos
                                motion, e = self.motion, self.e
                                slow = True
                                continue
                    if raw is None:
                        if g is None and xs is None and ys is None and zs is None and es is None:
                            if line[0].lstrip()[:1] not in (b"", b";"):
                                self.saw_code = True  # an N word or an F word alone
                            continue
                        if g is not None:
                            motion = 0.0 if g == b"0" else 1.0
                            slow = lost
                        if not slow:
                            self.saw_code = True
                            kind = 1 if motion == 1.0 else 0
                            if es is not None:
                                ew = float(es)
                                if e_relative:
                                    if ew > 0.0:
                                        kind = kind | 2
                                    if accumulate:
                                        e += ew
                                elif ew > e:
                                    kind = kind | 2
                                    e = ew
                                else:
                                    e = ew
                            if xs is None and ys is None and zs is None:
                                continue
                            if motion is None:
                                raise _LineError(
                                    line[0], "coordinates before any motion command (G0/G1/G2/G3)"
                                )
                            if absolute:
                                if xs is not None:
                                    x = float(xs) * scale + dx
                                if ys is not None:
                                    y = float(ys) * scale + dy
                                if zs is not None:
                                    z = float(zs) * scale + dz
                            else:
                                if xs is not None:
                                    x += float(xs) * scale
                                if ys is not None:
                                    y += float(ys) * scale
                                if zs is not None:
                                    z += float(zs) * scale
                            if not (-top <= x <= top and -top <= y <= top and -top <= z <= top):
                                raise _LineError(line[0], _BEYOND)
                            extend((x, y, z))
                            append(kind)
                            append_line(number)
                            continue
                        raw = line[0][:-1]
                    self.pos, self.motion, self.e = [x, y, z], motion, e
                    self.line = number
                    if self.trace is None:
                        self.general(raw)
                    else:
                        self.traced(raw)
                    x, y, z = self.pos
                    motion, e = self.motion, self.e
                    scale, absolute, e_relative = self.scale, self.absolute, self.e_relative
                    dx, dy, dz = self.offset
                    lost = True in self.lost
                    slow = lost or (motion is not None and motion > 1.0)
            except _LineError as exc:
                start = 0 if line is None else line.start()
                exc.number = lines_before + block.count(b"\n", 0, start) + 1
                raise
            lines_before += block.count(b"\n")
        self.pos, self.motion, self.e = [x, y, z], motion, e

    def target(self, xw: float | None, yw: float | None, zw: float | None, raw: bytes) -> list:
        """The end point (mm) of a move given X Y Z words (file units, None if not given)."""
        pos, scale = self.pos, self.scale
        out = pos.copy()
        for axis, word in enumerate((xw, yw, zw)):
            if word is not None:
                if self.absolute:
                    out[axis] = word * scale + self.offset[axis]
                    self.lost[axis] = False
                else:
                    out[axis] = pos[axis] + word * scale
                if not -MAX_COORDINATE_MM <= out[axis] <= MAX_COORDINATE_MM:
                    raise _LineError(raw, _BEYOND)
        return out

    def move(self, end: list, kind: int) -> None:
        """Record a straight move to ``end`` (mm); a move while the position is unknown is
        travel."""
        if True in self.lost:
            kind = 0
        self.points.extend(end)
        self.kinds.append(kind)
        self.line_of.append(self.line)
        self.pos = end

    def general(self, raw: bytes) -> None:
        """Interpret a line that is not of the common form."""
        if b"\0" in raw:
            raise _LineError(raw, "not a text file: it holds NUL bytes", quote=False)
        cr = raw.find(b"\r")
        if cr != -1 and cr < len(raw) - 1:
            raise _LineError(raw, "a carriage return inside a line: expected LF or CRLF line ends")
        try:
            raw.decode("utf-8")
        except UnicodeDecodeError:
            raise _LineError(
                raw, "not a text file: bytes that are not UTF-8", quote=False
            ) from None
        code = raw.upper()
        head = _HEAD.match(code)
        if head is not None and head[1] == b"M" and head[2] and float(head[2]) in _MESSAGE_M:
            self.saw_code = True
            return
        if b"(" in code or b";" in code:
            code = _strip_comments(code)
            if code is None:
                raise _LineError(raw, "a '(' comment is not closed")
        stripped = code.strip()
        if not stripped or stripped == b"%":
            return
        self.saw_code = True
        name = _IDENTIFIER.match(code)
        if name is not None:
            if name[1] in _META:
                raise _LineError(
                    raw,
                    "RepRapFirmware meta commands (if, while, var, ...) are not supported",
                )
            return  # a Klipper or firmware command: no motion of the part's path
        control = _CONTROL.search(code)
        if control is not None:
            raise _LineError(raw, f"unexpected control character 0x{control[0][0]:02x}")
        if b"#" in code or b"[" in code or b"{" in code:
            raise _LineError(
                raw, "# parameters and [ ] or { } expressions are not supported: give numbers"
            )
        if stripped[:1] == b"O":
            if _PROGRAM_NUMBER.fullmatch(stripped):
                return
            raise _LineError(raw, "O-word subroutines and control flow are not supported")
        found = _WORD.findall(code)
        if head is not None and not any(letter == b"G" and value for letter, value, _ in found):
            self.m_or_t(raw, found)
            return
        gs: list[float] = []
        words: dict[int, float] = {}
        named: dict[int, None] = {}  # letters in line order
        for letter, value, bad in found:
            if bad:
                if bad[0] >= 0x80:
                    raise _LineError(raw, "unexpected non-ASCII character")
                if not bad.decode("ascii").isprintable():
                    raise _LineError(raw, f"unexpected control character 0x{bad[0]:02x}")
                raise _LineError(raw, f"unexpected character '{bad.decode('ascii')}'")
            key = letter[0]
            if key == _G_IS:
                if value:
                    gs.append(float(value))
                continue
            named[key] = None
            if not value:
                continue
            if key in _WORD_ONCE:
                if key in words:
                    raise _LineError(raw, f"{letter.decode()} is given twice")
                words[key] = float(value)
        self.g_line(raw, gs, words, named, found)

    def m_or_t(self, raw: bytes, found: list) -> None:
        """A line whose command is an M or T code: its words are its own, read past."""
        for letter, value, _ in found:
            if letter == b"M" and value:
                if float(value) == 98.0:
                    raise _LineError(raw, "subprogram calls (M98) are not supported")
                self.m_code(float(value))

    def m_code(self, number: float) -> None:
        """An M code other than M98: M82/M83 set E's mode, a heater code marks a printer."""
        if number in (82.0, 83.0):
            self.e_flag = number == 83.0
            self.e_mode()
        elif number in _HEATERS_M:
            self.printer = True

    def g_line(
        self,
        raw: bytes,
        gs: list[float],
        words: dict[int, float],
        named: dict[int, None],
        found: list,
    ) -> None:
        """A line with G-codes (or with words only, repeating the modal motion)."""
        self.named = named
        motion: float | None = None
        command: float | None = None  # a non-modal code that takes the axis words
        for value in gs:
            if value in _MOTION or value in _CANNED:
                if motion is not None:
                    raise _LineError(raw, "two motion commands on one line")
                motion = value
            elif value in _MODAL:
                self.modal(value)
            elif value in _PASSIVE:
                if value in (4.0, 11.0):
                    command = value
            elif value in (10.0, 28.0, 29.0, 29.1, 92.0, 92.1, 92.2, 92.3):
                if command is not None and command not in (4.0, 11.0):
                    raise _LineError(raw, f"G{command:g} and G{value:g} on one line")
                command = value
            elif value in _REFUSED:
                raise _LineError(raw, _REFUSED[value])
            else:
                raise _LineError(raw, f"unsupported G-code G{value:g} (supported: {_SUPPORTED})")
        self.m_or_t(raw, found)  # after the G-codes: G90 M83 leaves E relative
        if command in (4.0, 11.0, 29.0, 29.1):  # G29.1 (Bambu): a Z offset, no move
            if command == 29.0:
                self.lose_position()
            return
        if command is None and 80.0 in gs and self.printer:
            self.lose_position()  # Prusa's G80: mesh bed levelling, its words are a region
            return
        if command is not None and motion is not None:
            raise _LineError(raw, f"G{command:g} and a motion command on one line")
        if command != 28.0:
            for key in named:
                if key not in words and key in _WORD_ONCE:
                    raise _LineError(raw, f"'{chr(key)}' is not followed by a number")
        extrudes = self.extrude(words.get(ord("E")), command == 92.0)
        if command == 10.0:
            if ord("L") in words or any(ord(a) in words for a in "XYZ"):
                raise _LineError(
                    raw,
                    "G10 L or G10 with axes (setting work or tool offsets) is not supported: "
                    "the values would change the path",
                )
            return
        if command == 28.0:
            every = not any(ord(a) in named for a in "XYZ")
            homed = [every or ord(a) in named for a in "XYZ"]
            end = [0.0 if h else p for h, p in zip(homed, self.pos, strict=True)]
            self.lost = [lost and not h for lost, h in zip(self.lost, homed, strict=True)]
            self.move(end, 0)
            self.step = ("home", 28.0)
            return
        if command is not None:
            self.set_position(raw, command, words)
            return
        on_line = motion
        if motion is not None:
            self.motion = motion
        xw, yw, zw = words.get(88), words.get(89), words.get(90)
        has_xyz = xw is not None or yw is not None or zw is not None
        for axis in _ROTARY:
            if axis in words or axis in named:
                if on_line is None and gs and not has_xyz:
                    codes = " ".join(f"G{g:g}" for g in gs)
                    raise _LineError(
                        raw, f"word {chr(axis)} is not supported here: {codes} takes no "
                        f"{chr(axis)} word and the line does not move"
                    )  # fmt: skip
                raise _LineError(
                    raw,
                    f"rotary or extra axis {chr(axis)} is not supported: it changes the tool's "
                    "pose or adds an axis the path cannot hold",
                )
        motion = self.motion
        if ord("H") in named and motion in (0.0, 1.0) and 43.0 not in gs and 44.0 not in gs:
            special = next((float(v) for letter, v, _ in found if letter == b"H" and v), 0.0)
            if special != 0.0:
                raise _LineError(
                    raw, f"G{motion:g} H{special:g} is a RepRapFirmware special move (H1, H3, "
                    "H4: until an endstop triggers; H2: single motors) and is not supported: "
                    "where it ends is not in the file (home with G28)"
                )  # fmt: skip
        if motion is None:
            if has_xyz:
                raise _LineError(raw, "coordinates before any motion command (G0/G1/G2/G3)")
            return
        if motion in _CANNED:
            if has_xyz or ord("R") in words:
                self.canned(raw, motion, words)
            return
        centre = [words.get(ord(a)) for a in "IJK"]
        radius = words.get(ord("R"))
        arc = motion >= 2.0
        if not has_xyz and not (arc and (radius is not None or any(c is not None for c in centre))):
            return
        end = self.target(xw, yw, zw, raw)
        kind = (_FEED if motion != 0.0 else 0) | (_EXTRUDES if extrudes else 0)
        if not arc:
            self.move(end, kind)
            return
        if ord("P") in words and words[ord("P")] != 1.0:
            raise _LineError(raw, "arcs of several turns (P) are not supported")
        self.arc(raw, motion, end, centre, radius, kind)

    def plain_arc(self, raw: bytes, found: re.Match[bytes]) -> None:
        """A line that :data:`_PLAIN_ARC` matched, read as :meth:`g_line` reads it."""
        digit, *numbers = found.groups()
        xw, yw, zw, ew, iw, jw, kw, rw = (None if n is None else float(n) for n in numbers)
        if digit is not None:
            self.motion = 2.0 if digit == b"2" else 3.0
        extrudes = self.extrude(ew, False)
        centre = [iw, jw, kw]
        if xw is None and yw is None and zw is None and rw is None and centre == [None] * 3:
            return
        end = self.target(xw, yw, zw, raw)
        self.arc(raw, self.motion, end, centre, rw, _FEED | (_EXTRUDES if extrudes else 0))

    def arc(
        self,
        raw: bytes,
        motion: float,
        end: list[float],
        centre: list[float | None],
        radius: float | None,
        kind: int,
    ) -> None:
        """Record the chords of an arc (G2 ``motion`` 2.0, G3 3.0) from the position to ``end``
        (mm), its centre words I J K and radius R (file units, None if not given)."""
        u, v, w = _PLANES[self.plane]
        offsets = (centre[u], centre[v])
        other = centre[w]
        if other is not None and other != 0.0:
            letter = "IJK"[w]
            raise _LineError(raw, f"{letter} does not belong to the arc's plane G{self.plane:g}")
        try:
            chords = _arc_points(
                self.pos, end, (u, v, w), offsets, radius, self.arc_centre(u, v), self.scale,
                motion == 2.0, self.chord_tol,
            )  # fmt: skip
        except ValueError as exc:
            raise _LineError(raw, str(exc)) from None
        count = len(chords) // 3
        if len(self.kinds) + count > _MAX_POINTS:
            raise _LineError(
                raw,
                f"the arcs make more than {_MAX_POINTS} points at chord_tol "
                f"{self.chord_tol:g} mm: expected a larger chord_tol",
            )
        if True in self.lost:
            kind = 0
        self.points.extend(chords)
        self.kinds.extend(bytes([kind | _INNER]) * (count - 1))
        self.kinds.append(kind)
        self.line_of.extend(array("q", (self.line,)) * count)
        self.pos = end
        self.step = ("arc", motion)

    def arc_centre(self, u: int, v: int) -> tuple[float, float] | None:
        """In G90.1, the (u, v) offset that turns absolute I J K into mm; None in G91.1."""
        return (self.offset[u], self.offset[v]) if self.centre_absolute else None

    def modal(self, value: float) -> None:
        """A modal G-code that sets a mode."""
        if value in (90.0, 91.0):
            self.absolute = value == 90.0
            if self.rules.g90_sets_e:
                self.e_flag = not self.absolute
            self.e_mode()
        elif value == 21.0:
            self.scale = 1.0
        elif value == 20.0:
            self.scale = _INCH
        elif value in _PLANES:
            self.plane = value
        elif value == 90.1:
            self.centre_absolute = True
        elif value == 91.1:
            self.centre_absolute = False
        elif value in (98.0, 99.0):
            self.retract_to_r = value == 99.0
        elif value == 80.0:
            self.motion = None

    def e_mode(self) -> None:
        """Whether E words are relative, from M82/M83 and G90/G91 by the flavour's rules."""
        self.e_relative = self.e_flag or (self.rules.g91_makes_e_relative and not self.absolute)

    def extrude(self, e: float | None, set_only: bool) -> bool:
        """Take an E word: whether E grows (set_only: G92 E, a new value, no growth)."""
        if e is None:
            return False
        if set_only:
            self.e = e
            return False
        if self.e_relative:
            if self.rules.relative_e_accumulates:
                self.e += e
            return e > 0.0
        grows = e > self.e
        self.e = e
        return grows

    def lose_position(self) -> None:
        """After bed levelling the position is unknown until X, Y and Z are given."""
        self.lost = [True, True, True]
        self.move(self.pos, 0)
        self.step = ("lost", 29.0)

    def set_position(self, raw: bytes, command: float, words: dict[int, float]) -> None:
        """G92 X Y Z (E is taken already), G92.1, G92.2, G92.3."""
        self.step = ("set", command)
        if command == 92.1:
            self.offset = [0.0, 0.0, 0.0]
            self.saved_offset = [0.0, 0.0, 0.0]
        elif command == 92.2:
            self.saved_offset, self.offset = self.offset, [0.0, 0.0, 0.0]
        elif command == 92.3:
            self.offset = self.saved_offset.copy()
        else:
            for axis in _ROTARY:
                if axis in words:
                    raise _LineError(raw, f"rotary or extra axis {chr(axis)} is not supported")
            given = [words.get(ord(a)) for a in "XYZ"]
            if all(g is None for g in given) and ord("E") not in words:
                raise _LineError(
                    raw,
                    "G92 without axes is not supported: firmwares differ (all axes to zero, "
                    "or nothing)",
                )
            for axis, word in enumerate(given):
                if word is not None:
                    self.offset[axis] = self.pos[axis] - word * self.scale

    def canned(self, raw: bytes, cycle: float, words: dict[int, float]) -> None:
        """One hole (or L holes) of a canned cycle, as its rapids and feeds."""
        self.step = ("canned", cycle)
        if self.plane != 17.0:
            raise _LineError(raw, "canned cycles are supported in the XY plane (G17) only")
        for key in b"RZQ":
            if key in words:
                self.sticky[key] = words[key]
        r_word, z_word = self.sticky.get(ord("R")), self.sticky.get(ord("Z"))
        if r_word is None or z_word is None:
            raise _LineError(raw, f"G{cycle:g} needs its retract plane R and its depth Z")
        peck = self.sticky.get(ord("Q"))
        if cycle in (73.0, 83.0) and not (peck is not None and peck > 0.0):
            raise _LineError(raw, f"G{cycle:g} needs a positive peck depth Q")
        repeats = words.get(ord("L"), 1.0)
        if repeats != int(repeats) or not 1 <= repeats <= 10_000:
            raise _LineError(raw, "expected a repeat count L from 1 to 10000")
        scale = self.scale
        old_z = self.pos[2]
        if self.absolute:
            r = r_word * scale + self.offset[2]
            bottom = z_word * scale + self.offset[2]
        else:
            r = old_z + r_word * scale
            bottom = r + z_word * scale
        for value in (r, bottom):
            if not abs(value) <= MAX_COORDINATE_MM:
                raise _LineError(raw, _BEYOND)
        clear = r if self.retract_to_r else max(old_z, r)
        clearance = _PECK_CLEARANCE_IN * _INCH
        xw, yw = words.get(88), words.get(89)
        if len(self.kinds) + 4 * int(repeats) > _MAX_POINTS:
            raise _LineError(raw, f"the canned cycles make more than {_MAX_POINTS} points")
        if old_z < r:
            self.move([self.pos[0], self.pos[1], r], 0)
        for _ in range(int(repeats)):
            x, y, _z = self.target(xw, yw, None, raw)
            self.move([x, y, self.pos[2]], 0)
            self.move([x, y, r], 0)
            if cycle in (73.0, 83.0):
                depth = r
                while depth > bottom:
                    depth = max(depth - (peck or 0.0) * scale, bottom)
                    self.move([x, y, depth], _FEED)
                    if depth > bottom:
                        if cycle == 83.0:
                            self.move([x, y, r], 0)
                            self.move([x, y, depth + clearance], 0)
                        else:
                            self.move([x, y, depth + clearance], 0)
                    if len(self.kinds) > _MAX_POINTS:
                        raise _LineError(
                            raw, f"the canned cycles make more than {_MAX_POINTS} points"
                        )
            else:
                self.move([x, y, bottom], _FEED)
            if cycle in (74.0, 84.0, 85.0, 89.0):
                self.move([x, y, r], _FEED)
            self.move([x, y, clear], 0)


def _strip_comments(code: bytes) -> bytes | None:
    """``code`` without its ``( ... )`` and ``; ...`` comments; None if a ``(`` is not closed.

    Linear in the length of the line (a regular expression would retry every ``(``)."""
    out = []
    start = 0
    semicolon = code.find(b";")
    while True:
        if semicolon != -1 and semicolon < start:
            semicolon = code.find(b";", start)
        paren = code.find(b"(", start)
        if semicolon != -1 and (paren == -1 or semicolon < paren):
            out.append(code[start:semicolon])
            break
        if paren == -1:
            out.append(code[start:])
            break
        close = code.find(b")", paren + 1)
        if close == -1:
            return None
        out.append(code[start:paren])
        start = close + 1
    return b"".join(out)


def _arc_points(
    start: list[float],
    end: list[float],
    plane: tuple[int, int, int],
    offsets: tuple[float | None, float | None],
    r: float | None,
    centre_base: tuple[float, float] | None,
    scale: float,
    clockwise: bool,
    chord_tol: float,
) -> array:
    """Chord end points of an arc from ``start`` to ``end`` (mm), end included: ``3 M`` values
    x0 y0 z0 x1 ... (an ``array('d')``, M chords).

    ``plane`` gives the indices (u, v, w) of the arc plane's axes and its normal (u x v = w);
    the arc is clockwise or not as seen from +w. ``offsets`` are the centre's (u, v) words and
    ``r`` the signed radius, in file units (times ``scale`` gives mm); the centre words are
    offsets from the start, or with ``centre_base`` (G90.1) absolute, ``centre_base`` (mm)
    added. Raises ValueError saying what is wrong with the arc.
    """
    u, v, w = plane
    us, vs, ws = start[u], start[v], start[w]
    ue, ve, we = end[u], end[v], end[w]
    i, j = offsets
    for word in (i, j, r):
        if word is not None and not abs(word * scale) <= MAX_COORDINATE_MM:
            raise ValueError(f"{_BEYOND} (I, J, K and R too)")
    chord = math.hypot(ue - us, ve - vs)
    if r is not None:
        if i is not None or j is not None:
            raise ValueError("give the arc's radius R or its centre (I J K), not both")
        radius = abs(r) * scale
        if chord <= DUPLICATE_TOL:
            raise ValueError("an R arc cannot end where it starts (use I J K for a full circle)")
        half = chord / 2.0
        if half - radius > max(_ARC_RADIUS_TOL, 1e-3 * radius):
            raise ValueError(f"radius {radius:g} mm is less than half the chord ({half:g} mm)")
        h = math.sqrt(max(radius * radius - half * half, 0.0))
        if clockwise == (r > 0):  # centre right of the chord
            h = -h
        cu = (us + ue) / 2.0 - h * (ve - vs) / chord
        cv = (vs + ve) / 2.0 + h * (ue - us) / chord
    else:
        if i is None and j is None:
            raise ValueError("an arc needs its centre (I J K) or radius (R)")
        if centre_base is None:
            cu = us + (i or 0.0) * scale
            cv = vs + (j or 0.0) * scale
        else:
            cu = us if i is None else i * scale + centre_base[0]
            cv = vs if j is None else j * scale + centre_base[1]
    r0 = math.hypot(us - cu, vs - cv)
    r1 = math.hypot(ue - cu, ve - cv)
    if r0 <= DUPLICATE_TOL:
        raise ValueError("the arc's centre is at its start point")
    if abs(r1 - r0) > max(_ARC_RADIUS_TOL, 1e-3 * r0):
        raise ValueError(
            f"the end point is not on the arc (radius {r0:g} mm at the start, {r1:g} mm at the end)"
        )
    a0 = math.atan2(vs - cv, us - cu)
    a1 = math.atan2(ve - cv, ue - cu)
    if chord <= DUPLICATE_TOL:
        sweep = 2.0 * math.pi
    else:
        sweep = (a1 - a0) % (2.0 * math.pi) if not clockwise else (a0 - a1) % (2.0 * math.pi)
    if clockwise:
        sweep = -sweep
    radius = max(r0, r1)
    step = 2.0 * math.acos(max(1.0 - chord_tol / radius, -1.0))
    chords = abs(sweep) / min(step, _MAX_CHORD_ANGLE) if step > 0.0 else math.inf
    if chords > _MAX_ARC_CHORDS:
        raise ValueError(
            f"the arc (radius {radius:g} mm) needs more than {_MAX_ARC_CHORDS} chords at "
            f"chord_tol {chord_tol:g} mm: expected a larger chord_tol"
        )
    n = max(1, math.ceil(chords))
    if n <= _FEW_CHORDS:  # NumPy's calls cost more than a loop over a few chords
        flat = [0.0] * (3 * n)
        cos, sin = math.cos, math.sin
        for k in range(n - 1):
            t = (k + 1) / n
            angle = a0 + sweep * t
            rad = r0 + (r1 - r0) * t
            flat[3 * k + u] = cu + rad * cos(angle)
            flat[3 * k + v] = cv + rad * sin(angle)
            flat[3 * k + w] = ws + (we - ws) * t
        flat[-3:] = end
        return array("d", flat)
    t = np.arange(1, n + 1) / n
    angle = a0 + sweep * t
    rad = r0 + (r1 - r0) * t
    out = np.empty((n, 3))
    out[:, u] = cu + rad * np.cos(angle)
    out[:, v] = cv + rad * np.sin(angle)
    out[:, w] = ws + (we - ws) * t
    out[-1] = end
    return array("d", out.tobytes())
