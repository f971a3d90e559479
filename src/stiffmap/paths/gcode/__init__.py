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

This module is the reader's face: the two entry points, the file's opening and the feed runs.
Its parts, bottom up: :mod:`.lexer` (blocks, the line expressions, words, comments, a line's
error), :mod:`.dialect` (the tables of codes read, read past and refused), :mod:`.machine`
(the modal state and the moves buffer), :mod:`.arcs` and :mod:`.canned` (the moves of arcs and
canned cycles), :mod:`.reader` (the fast path over common lines, in one function, and the
general way). The modules are internal: the names of ``__all__`` are the API.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from os import PathLike
from typing import Literal

import numpy as np

from stiffmap.errors import InputError
from stiffmap.limits import MAX_STREAM_BYTES, open_input
from stiffmap.paths.gcode.lexer import LINE, PLAIN_ARC, LineError, blocks
from stiffmap.paths.gcode.machine import EXTRUDES, FEED, INNER, LineStep
from stiffmap.paths.gcode.reader import Reader
from stiffmap.paths.gcode_flavors import FLAVOR_RULES, FLAVORS, flavor_in_header
from stiffmap.paths.toolpath import (
    DEFAULT_THRESHOLD_DEG,
    DUPLICATE_TOL,
    Toolpath,
    check_number,
    find_turning,
    threshold_rad,
)
from stiffmap.validate import display_name

__all__ = ["FEED_MODES", "FLAVORS", "GcodeTrace", "LineStep", "read_gcode", "trace_gcode"]

FEED_MODES = ("auto", "extrusion", "motion")
"""Values of ``read_gcode(feed=...)``."""

_CHUNK = 1 << 13
"""Moves measured at a time when finding the runs that do not move."""
_BOM = b"\xef\xbb\xbf"
_CR_PROBE = 1 << 16
"""Bytes at the start searched for a carriage return that ends a line without a line feed."""
_LINE, _PLAIN_ARC = LINE, PLAIN_ARC
"""The fast path's expressions (:mod:`.lexer`) by their names from before the reader was split
into modules: ``tests/paths/test_gcode_lines.py`` and ``bench_gcode.py`` (of any baseline) read
them here."""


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
        feed = "extrusion" if np.any(kinds & EXTRUDES) else "motion"
    is_feed = (kinds[1:] & (EXTRUDES if feed == "extrusion" else FEED)) != 0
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
) -> Reader:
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
        reader = Reader(chord_tol, FLAVOR_RULES[flavor], trace)
        try:
            reader.read(blocks(handle))
        except LineError as exc:
            raise InputError(source, f"line {exc.number}", exc.problem) from None
    if not reader.saw_code:
        raise InputError(source, None, "no G-code in the file: it is empty or holds only comments")
    return reader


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
            kinds[a + 1 : a + _CHUNK + 1] < INNER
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
