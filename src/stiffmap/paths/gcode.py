"""Read the feed moves of a G-code file as a :class:`~stiffmap.paths.Toolpath`.

The file is read in blocks of whole lines and scanned with one precompiled regular
expression; coordinates accumulate in flat ``array('d')`` buffers that become the NumPy
arrays without a copy. Memory grows with the number of points, not with the file.
"""

from __future__ import annotations

import math
import re
from array import array
from collections.abc import Iterable, Iterator
from os import PathLike
from typing import BinaryIO

import numpy as np

from stiffmap.errors import InputError
from stiffmap.paths.toolpath import (
    _DUPLICATE_TOL,
    DEFAULT_THRESHOLD_DEG,
    MAX_COORDINATE_MM,
    Toolpath,
    _check_number,
    _find_turning,
    _threshold_rad,
)
from stiffmap.validate import display_name

__all__ = ["read_gcode"]

_NUMBER = rb"[+-]?+(?:[0-9]++(?:\.[0-9]*+)?+|\.[0-9]++)"
_WORD = re.compile(rb"([A-Z])[ \t]*(" + _NUMBER + rb")|(\S)")


def _fast_word(letter: bytes, capture: bool) -> bytes:
    """Pattern of one optional word of a common line, its number captured or not."""
    number = b"(" + _NUMBER + b")" if capture else _NUMBER
    return b"(?:" + letter + number + rb"[ \t]*+)?+"


_LINE = re.compile(
    rb"[ \t]*+(?=[NGXYZEF])(?:N[0-9]++[ \t]*+)?+(?:G0?([01])[ \t]*+)?+"
    + b"".join(_fast_word(letter, letter in b"XYZ") for letter in (b"X", b"Y", b"Z", b"E", b"F"))
    + rb"(?:;[\x01-\x09\x0b-\x7f]*+)?+\r?+\n"
    + rb"|([^\n]*)\n"
)
"""One line and its newline. A common line ``N.. G0/G1 X.. Y.. Z.. E.. F.. ;...`` (ASCII,
upper case, words in this order) gives groups 1-4: motion digit, X, Y, Z; any other line
gives group 5, its text. Possessive quantifiers spare the regex engine from saving
backtracking state."""
_AXES = {b"X": 0, b"Y": 1, b"Z": 2, b"I": 3, b"J": 4, b"R": 5}
_BOM = b"\xef\xbb\xbf"
_BLOCK = 1 << 20
"""Bytes read at a time; a line longer than this means the file is not G-code."""

_INCH = 25.4
_ARC_RADIUS_TOL = 0.01
"""Largest difference (mm) between an arc's start and end radius, or 1e-3 of the radius."""
_MAX_CHORD_ANGLE = math.pi / 2
"""Largest angle (rad) one chord of a linearised arc spans, however loose the tolerance."""
_MAX_ARC_CHORDS = 1_000_000
"""Most chords one arc may be cut into (a full circle of 1e9 mm radius at 0.01 mm needs 0.7e6)."""
_MAX_POINTS = 10_000_000
"""Most points a file with arcs may make: arcs must not turn a small file into a huge path."""

_MOTION = {0.0: 0, 1.0: 1, 2.0: 2, 3.0: 3}
_PASSIVE = frozenset({4.0, 40.0, 49.0, 54.0, 61.0, 61.1, 64.0, 80.0, 91.1, 93.0, 94.0, 95.0})
"""G-codes that do not change the path's geometry; they are read past."""
_SUPPORTED = " ".join(
    f"G{code:g}" for code in sorted({0, 1, 2, 3, 17, 20, 21, 28, 90, 91, 92, *_PASSIVE})
)


def read_gcode(
    path: str | PathLike[str],
    *,
    chord_tol: float = 0.01,
    threshold_deg: float = DEFAULT_THRESHOLD_DEG,
) -> Toolpath:
    """Read the feed moves of a G-code file.

    Understood: G0 (travel) and G1 (feed) linear moves with X Y Z; G2/G3 arcs in the XY plane
    (G17) given by I J (centre offsets from the start) or R (negative R: the arc longer than a
    half circle; I J with the end at the start: a full circle), helical when Z changes, cut
    into chords whose sagitta is at most ``chord_tol`` (and at most 90° each); G90/G91
    absolute/relative coordinates; G20/G21 inches/mm; modal motion (a line with coordinates
    only repeats the last G0/G1/G2/G3); comments ``; ...`` and ``( ... )``; ``%`` lines.
    F, E, S, M, T, N and any other word are read past, and so are the G-codes that do not
    change the geometry (G4 G40 G49 G54 G61 G61.1 G64 G80 G91.1 G93 G94 G95, and G92 E...).
    G28 (home) is a travel move to the machine origin, 0, of the axes it names (all of them
    if it names none). Any other G-code fails rather than give a wrong path.

    The position is the origin (0, 0, 0) until the file sets it. Feed moves (G1/G2/G3) make
    continuous runs; a travel (G0) move ends the run, and its end point is kept in
    ``Toolpath.travel``. A run that does not move is dropped. Turning points come from the
    feed runs only: each run's first and last point and its corners sharper than
    ``threshold_deg`` (see :func:`stiffmap.paths.turning_points`).

    Parameters
    ----------
    path : str or PathLike
        G-code file (UTF-8 or ASCII text).
    chord_tol : float
        Largest distance (mm) between an arc and the chords that replace it.
    threshold_deg : float
        Turning threshold in degrees.

    Returns
    -------
    Toolpath
        The feed runs in mm, in the file's coordinates.

    Raises
    ------
    InputError
        The file cannot be opened or is not text; a line cannot be parsed (the error names
        the line number and text); a coordinate beyond ±1e9 mm; an arc that needs more than a
        million chords at ``chord_tol``; the file has no feed move that moves the tool.
    """
    chord_tol = _check_number("chord_tol", chord_tol, "argument")
    threshold = _threshold_rad(threshold_deg)
    source = display_name(path)
    try:
        handle = open(path, "rb")
    except OSError as exc:
        raise InputError(source, None, f"cannot open the file: {exc.strerror or exc}") from None
    except ValueError:  # a NUL character in the name
        raise InputError(source, None, "cannot open the file: its name holds a NUL") from None
    with handle:
        head = handle.read(len(_BOM))
        if head.startswith((b"\xff\xfe", b"\xfe\xff", b"\x00\x00\xfe")):
            raise InputError(
                source, "line 1", "UTF-16 or UTF-32 text (byte-order mark), expected UTF-8 or ASCII"
            )
        if head != _BOM:
            handle.seek(0)
        try:
            points, run_starts, travel = _parse(_blocks(handle), chord_tol)
        except _LineError as exc:
            raise InputError(source, f"line {exc.number}", exc.problem) from None
    if points is None:
        raise InputError(source, None, "no G-code in the file: it is empty or holds only comments")
    if len(run_starts) == 0:
        raise InputError(source, None, "no feed move (G1/G2/G3) that moves the tool")
    index, before, after = _find_turning(points, run_starts, threshold, source)
    return Toolpath(
        points=points,
        run_starts=run_starts,
        turning_index=index,
        direction_before=before,
        direction_after=after,
        travel=travel,
        source=source,
    )


class _LineError(Exception):
    """A problem with one line; ``number`` (from 1) is filled in by whoever knows it."""

    def __init__(self, raw: bytes, why: str, *, quote: bool = True, number: int = 0) -> None:
        text = raw[:200].decode("utf-8", "replace").strip()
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


def _words(code: bytes) -> tuple[list[float], list[float | None], bool, bool] | None:
    """Words of an upper-case, comment-free line: G values, X Y Z I J R, E given, P given.

    Returns None for a line without words; raises ValueError saying what is wrong.
    """
    found = _WORD.findall(code)
    if not found:
        return None
    gs: list[float] = []
    axes: list[float | None] = [None] * len(_AXES)
    sets_e = sets_p = False
    for letter, value, bad in found:
        if bad:
            if bad.isalpha():
                raise ValueError(f"'{bad.decode()}' is not followed by a number")
            if bad[0] >= 0x80:
                raise ValueError("unexpected non-ASCII character")
            if not bad.decode("ascii").isprintable():
                raise ValueError(f"unexpected control character 0x{bad[0]:02x}")
            raise ValueError(f"unexpected character '{bad.decode('ascii')}'")
        slot = _AXES.get(letter)
        if slot is not None:
            if axes[slot] is not None:
                raise ValueError(f"{letter.decode()} is given twice")
            axes[slot] = float(value)
        elif letter == b"G":
            gs.append(float(value))
        elif letter == b"E":
            sets_e = True
        elif letter == b"P":
            sets_p = True
    return gs, axes, sets_e, sets_p


def _parse(
    blocks: Iterable[bytes], chord_tol: float
) -> tuple[np.ndarray | None, np.ndarray, np.ndarray]:
    """Feed points (N, 3), run starts (R,) and travel end points (M, 3) of G-code blocks.

    Points are None when no line holds any word. A common line costs one step of the
    regular expression :data:`_LINE`; any other line is split into words by :func:`_words`.
    Raises :class:`_LineError` with the line number.
    """
    feed = array("d")
    travel = array("d")
    starts = array("q")
    x = y = z = 0.0
    scale = 1.0
    absolute = True
    motion: int | None = None
    plane = 17.0
    in_run = run_moved = saw_code = False
    tol2 = _DUPLICATE_TOL**2
    lines_before = 0
    for block in blocks:
        line = None
        try:
            for line in _LINE.finditer(block):
                g, xs, ys, zs, raw = line.groups()
                if raw is None:
                    if g is not None:
                        motion = 0 if g == b"0" else 1
                    xw = None if xs is None else float(xs)
                    yw = None if ys is None else float(ys)
                    zw = None if zs is None else float(zs)
                    iw = jw = rw = None
                    sets_p = False
                    saw_code = True
                else:
                    if b"\0" in raw:
                        raise _LineError(raw, "not a text file: it holds NUL bytes", quote=False)
                    try:
                        raw.decode("utf-8")
                    except UnicodeDecodeError:
                        raise _LineError(
                            raw, "not a text file: bytes that are not UTF-8", quote=False
                        ) from None
                    code = raw.upper()
                    if b"(" in code or b";" in code:
                        code = _strip_comments(code)
                        if code is None:
                            raise _LineError(raw, "a '(' comment is not closed")
                    if code.strip() == b"%":
                        continue
                    try:
                        words = _words(code)
                    except ValueError as exc:
                        raise _LineError(raw, str(exc)) from None
                    if words is None:
                        continue
                    saw_code = True
                    gs, (xw, yw, zw, iw, jw, rw), sets_e, sets_p = words
                    line_motion = None
                    set_position = home = False
                    for value in gs:
                        if value in _MOTION:
                            if line_motion is not None:
                                raise _LineError(
                                    raw, "two motion commands (G0/G1/G2/G3) on one line"
                                )
                            line_motion = _MOTION[value]
                        elif value == 90.0:
                            absolute = True
                        elif value == 91.0:
                            absolute = False
                        elif value == 21.0:
                            scale = 1.0
                        elif value == 20.0:
                            scale = _INCH
                        elif value in (17.0, 18.0, 19.0):
                            plane = value
                        elif value == 92.0:
                            set_position = True
                        elif value == 28.0:
                            home = True
                        elif value not in _PASSIVE:
                            raise _LineError(
                                raw, f"unsupported G-code G{value:g} (supported: {_SUPPORTED})"
                            )
                    if line_motion is not None:
                        motion = line_motion
                    if set_position:
                        if xw is not None or yw is not None or zw is not None or not sets_e:
                            raise _LineError(raw, "G92 is supported only to reset E (G92 E0)")
                        continue
                    if home:
                        # G28: a travel move to the machine origin of the named axes (all if
                        # none is named; the numbers after the letters are ignored).
                        if line_motion is not None:
                            raise _LineError(raw, "G28 and a motion command on one line")
                        every = xw is None and yw is None and zw is None
                        x = 0.0 if every or xw is not None else x
                        y = 0.0 if every or yw is not None else y
                        z = 0.0 if every or zw is not None else z
                        if in_run:
                            if not run_moved:
                                del feed[3 * starts.pop() :]
                            in_run = False
                        travel.extend((x, y, z))
                        continue
                arc = motion == 2 or motion == 3
                if xw is None and yw is None and zw is None:
                    if not (arc and (iw is not None or jw is not None or rw is not None)):
                        continue
                if motion is None:
                    raise _LineError(line[0], "coordinates before any motion command (G0/G1/G2/G3)")
                if absolute:
                    tx = x if xw is None else xw * scale
                    ty = y if yw is None else yw * scale
                    tz = z if zw is None else zw * scale
                else:
                    tx = x if xw is None else x + xw * scale
                    ty = y if yw is None else y + yw * scale
                    tz = z if zw is None else z + zw * scale
                if not (
                    -MAX_COORDINATE_MM <= tx <= MAX_COORDINATE_MM
                    and -MAX_COORDINATE_MM <= ty <= MAX_COORDINATE_MM
                    and -MAX_COORDINATE_MM <= tz <= MAX_COORDINATE_MM
                ):
                    raise _LineError(line[0], _BEYOND)
                if motion == 0:
                    if in_run:
                        if not run_moved:
                            del feed[3 * starts.pop() :]
                        in_run = False
                    travel.append(tx)
                    travel.append(ty)
                    travel.append(tz)
                else:
                    if not in_run:
                        starts.append(len(feed) // 3)
                        feed.append(x)
                        feed.append(y)
                        feed.append(z)
                        in_run = True
                        run_moved = False
                    if arc:
                        if plane != 17.0:
                            raise _LineError(
                                line[0], "arcs are supported in the XY plane (G17) only"
                            )
                        if sets_p:
                            raise _LineError(line[0], "arcs of several turns (P) are not supported")
                        try:
                            chords = _arc_points(
                                (x, y, z), (tx, ty, tz), iw, jw, rw, scale, motion == 2, chord_tol
                            )
                        except ValueError as exc:
                            raise _LineError(line[0], str(exc)) from None
                        if len(feed) // 3 + len(chords) > _MAX_POINTS:
                            raise _LineError(
                                line[0],
                                f"the arcs make more than {_MAX_POINTS} points at chord_tol "
                                f"{chord_tol:g} mm: expected a larger chord_tol",
                            )
                        feed.frombytes(chords.tobytes())
                        run_moved = True
                    else:
                        feed.append(tx)
                        feed.append(ty)
                        feed.append(tz)
                        if not run_moved:
                            run_moved = (tx - x) ** 2 + (ty - y) ** 2 + (tz - z) ** 2 > tol2
                x, y, z = tx, ty, tz
        except _LineError as exc:
            start = 0 if line is None else line.start()
            exc.number = lines_before + block.count(b"\n", 0, start) + 1
            raise
        lines_before += block.count(b"\n")
    if in_run and not run_moved:
        del feed[3 * starts.pop() :]
    return (
        np.frombuffer(feed, dtype=np.float64).reshape(-1, 3) if saw_code else None,
        np.frombuffer(starts, dtype=np.int64),
        np.frombuffer(travel, dtype=np.float64).reshape(-1, 3),
    )


_BEYOND = "expected coordinates within ±1e9 mm"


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
    start: tuple[float, float, float],
    end: tuple[float, float, float],
    i: float | None,
    j: float | None,
    r: float | None,
    scale: float,
    clockwise: bool,
    chord_tol: float,
) -> np.ndarray:
    """Chord end points (M, 3) of an XY-plane arc from ``start`` to ``end`` (mm), end included.

    ``i``, ``j`` are the centre's offsets from the start and ``r`` the signed radius, in file
    units (times ``scale`` gives mm). Raises ValueError saying what is wrong with the arc.
    """
    xs, ys, zs = start
    xe, ye, ze = end
    for word in (i, j, r):
        if word is not None and not abs(word * scale) <= MAX_COORDINATE_MM:
            raise ValueError(f"{_BEYOND} (I, J and R too)")
    chord = math.hypot(xe - xs, ye - ys)
    if r is not None:
        if i is not None or j is not None:
            raise ValueError("give the arc's radius R or its centre I J, not both")
        radius = abs(r) * scale
        if chord <= _DUPLICATE_TOL:
            raise ValueError("an R arc cannot end where it starts (use I J for a full circle)")
        half = chord / 2.0
        if half - radius > max(_ARC_RADIUS_TOL, 1e-3 * radius):
            raise ValueError(f"radius {radius:g} mm is less than half the chord ({half:g} mm)")
        h = math.sqrt(max(radius * radius - half * half, 0.0))
        if clockwise == (r > 0):  # centre right of the chord
            h = -h
        cx = (xs + xe) / 2.0 - h * (ye - ys) / chord
        cy = (ys + ye) / 2.0 + h * (xe - xs) / chord
    else:
        if i is None and j is None:
            raise ValueError("an arc needs its centre (I J) or radius (R)")
        cx = xs + (i or 0.0) * scale
        cy = ys + (j or 0.0) * scale
    r0 = math.hypot(xs - cx, ys - cy)
    r1 = math.hypot(xe - cx, ye - cy)
    if r0 <= _DUPLICATE_TOL:
        raise ValueError("the arc's centre is at its start point")
    if abs(r1 - r0) > max(_ARC_RADIUS_TOL, 1e-3 * r0):
        raise ValueError(
            f"the end point is not on the arc (radius {r0:g} mm at the start, {r1:g} mm at the end)"
        )
    a0 = math.atan2(ys - cy, xs - cx)
    a1 = math.atan2(ye - cy, xe - cx)
    if chord <= _DUPLICATE_TOL:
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
    t = np.arange(1, n + 1) / n
    angle = a0 + sweep * t
    rad = r0 + (r1 - r0) * t
    out = np.empty((n, 3))
    out[:, 0] = cx + rad * np.cos(angle)
    out[:, 1] = cy + rad * np.sin(angle)
    out[:, 2] = zs + (ze - zs) * t
    out[-1] = end
    return out
