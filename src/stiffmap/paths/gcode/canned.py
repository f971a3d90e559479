"""Canned cycles of the G-code reader: G73 G74 G81-G86 G89 in G17, each hole as its rapids
and feeds, recorded as the machine's moves.

Internal to :mod:`stiffmap.paths.gcode`.
"""

from __future__ import annotations

from stiffmap.paths.gcode.dialect import INCH
from stiffmap.paths.gcode.lexer import LineError
from stiffmap.paths.gcode.machine import BEYOND, FEED, MAX_POINTS, Machine
from stiffmap.paths.toolpath import MAX_COORDINATE_MM

_PECK_CLEARANCE_IN = 0.010
"""G83 rapids back to this far (inch, 0.254 mm) above the last peck; G73 retracts by it
(LinuxCNC's value)."""


class CannedCycles(Machine):
    """The machine with its canned cycles (:class:`~.reader.Reader` adds the arcs)."""

    def canned(self, raw: bytes, cycle: float, words: dict[int, float]) -> None:
        """One hole (or L holes) of a canned cycle, as its rapids and feeds."""
        self.step = ("canned", cycle)
        if self.plane != 17.0:
            raise LineError(raw, "canned cycles are supported in the XY plane (G17) only")
        for key in b"RZQ":
            if key in words:
                self.sticky[key] = words[key]
        r_word, z_word = self.sticky.get(ord("R")), self.sticky.get(ord("Z"))
        if r_word is None or z_word is None:
            raise LineError(raw, f"G{cycle:g} needs its retract plane R and its depth Z")
        peck = self.sticky.get(ord("Q"))
        if cycle in (73.0, 83.0) and not (peck is not None and peck > 0.0):
            raise LineError(raw, f"G{cycle:g} needs a positive peck depth Q")
        repeats = words.get(ord("L"), 1.0)
        if repeats != int(repeats) or not 1 <= repeats <= 10_000:
            raise LineError(raw, "expected a repeat count L from 1 to 10000")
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
                raise LineError(raw, BEYOND)
        clear = r if self.retract_to_r else max(old_z, r)
        clearance = _PECK_CLEARANCE_IN * INCH
        xw, yw = words.get(88), words.get(89)
        if len(self.kinds) + 4 * int(repeats) > MAX_POINTS:
            raise LineError(raw, f"the canned cycles make more than {MAX_POINTS} points")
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
                    self.move([x, y, depth], FEED)
                    if depth > bottom:
                        if cycle == 83.0:
                            self.move([x, y, r], 0)
                            self.move([x, y, depth + clearance], 0)
                        else:
                            self.move([x, y, depth + clearance], 0)
                    if len(self.kinds) > MAX_POINTS:
                        raise LineError(
                            raw, f"the canned cycles make more than {MAX_POINTS} points"
                        )
            else:
                self.move([x, y, bottom], FEED)
            if cycle in (74.0, 84.0, 85.0, 89.0):
                self.move([x, y, r], FEED)
            self.move([x, y, clear], 0)
