"""Arcs of the G-code reader: G2/G3 in any plane, by centre or radius, helical, cut into
chords within a tolerance, recorded as the machine's moves.

Internal to :mod:`stiffmap.paths.gcode`.
"""

from __future__ import annotations

import math
import re
from array import array

import numpy as np

from stiffmap.paths.gcode.dialect import PLANES
from stiffmap.paths.gcode.lexer import LineError
from stiffmap.paths.gcode.machine import BEYOND, EXTRUDES, FEED, INNER, MAX_POINTS, Machine
from stiffmap.paths.toolpath import DUPLICATE_TOL, MAX_COORDINATE_MM

_ARC_RADIUS_TOL = 0.01
"""Largest difference (mm) between an arc's start and end radius, or 1e-3 of the radius."""
_MAX_CHORD_ANGLE = math.pi / 2
"""Largest angle (rad) one chord of a linearised arc spans, however loose the tolerance."""
_FEW_CHORDS = 64
"""Arcs of at most this many chords are cut without NumPy."""
_MAX_ARC_CHORDS = 1_000_000
"""Most chords one arc may be cut into (a full circle of 1e9 mm radius at 0.01 mm needs 0.7e6)."""


class ArcMoves(Machine):
    """The machine with its arc moves (:class:`~.reader.Reader` adds the canned cycles)."""

    def plain_arc(self, raw: bytes, found: re.Match[bytes]) -> None:
        """A line that :data:`PLAIN_ARC` matched, read as :meth:`.reader.Reader.g_line` reads it."""
        digit, *numbers = found.groups()
        xw, yw, zw, ew, iw, jw, kw, rw = (None if n is None else float(n) for n in numbers)
        if digit is not None:
            self.motion = 2.0 if digit == b"2" else 3.0
        extrudes = self.extrude(ew, False)
        centre = [iw, jw, kw]
        if xw is None and yw is None and zw is None and rw is None and centre == [None] * 3:
            return
        end = self.target(xw, yw, zw, raw)
        self.arc(raw, self.motion, end, centre, rw, FEED | (EXTRUDES if extrudes else 0))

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
        u, v, w = PLANES[self.plane]
        offsets = (centre[u], centre[v])
        other = centre[w]
        if other is not None and other != 0.0:
            letter = "IJK"[w]
            raise LineError(raw, f"{letter} does not belong to the arc's plane G{self.plane:g}")
        try:
            chords = _arc_points(
                self.pos, end, (u, v, w), offsets, radius, self.arc_centre(u, v), self.scale,
                motion == 2.0, self.chord_tol,
            )  # fmt: skip
        except ValueError as exc:
            raise LineError(raw, str(exc)) from None
        count = len(chords) // 3
        if len(self.kinds) + count > MAX_POINTS:
            raise LineError(
                raw,
                f"the arcs make more than {MAX_POINTS} points at chord_tol "
                f"{self.chord_tol:g} mm: expected a larger chord_tol",
            )
        if True in self.lost:
            kind = 0
        self.points.extend(chords)
        self.kinds.extend(bytes([kind | INNER]) * (count - 1))
        self.kinds.append(kind)
        self.line_of.extend(array("q", (self.line,)) * count)
        self.pos = end
        self.step = ("arc", motion)

    def arc_centre(self, u: int, v: int) -> tuple[float, float] | None:
        """In G90.1, the (u, v) offset that turns absolute I J K into mm; None in G91.1."""
        return (self.offset[u], self.offset[v]) if self.centre_absolute else None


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
            raise ValueError(f"{BEYOND} (I, J, K and R too)")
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
