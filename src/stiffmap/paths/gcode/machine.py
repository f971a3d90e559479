"""The modal machine of the G-code reader: its state (position, modes, G92 offsets, the
extruder, the moves so far) and what changes it: straight moves, modal G-codes, E words, M82
and M83, G92 and the loss of position after bed levelling.

Every move's end point goes to a flat ``array('d')`` buffer, with one byte saying what kind of
move it was (the kind bits below) and one integer, its file line. Arcs and canned cycles
(:mod:`.arcs`, :mod:`.canned`) and the line-by-line reader (:mod:`.reader`) build on
:class:`Machine`. Internal to :mod:`stiffmap.paths.gcode` but for :class:`LineStep`.
"""

from __future__ import annotations

from array import array
from dataclasses import dataclass

import numpy as np

from stiffmap.paths.gcode.dialect import HEATERS_M, INCH, PLANES, ROTARY
from stiffmap.paths.gcode.lexer import LineError
from stiffmap.paths.gcode_flavors import FlavorRules
from stiffmap.paths.toolpath import MAX_COORDINATE_MM

MAX_POINTS = 10_000_000
"""Most points a file with arcs or canned cycles may make: they must not turn a small file
into a huge path."""

FEED = 1
"""Kind bit: a feed-rate move (G1, G2, G3, a canned cycle's feed)."""
EXTRUDES = 2
"""Kind bit: the move's E grows (it deposits material)."""
INNER = 4
"""Kind bit: an arc's chord point other than its end."""
BEYOND = "expected coordinates within ±1e9 mm"
"""The message of a coordinate beyond ±1e9 mm (``MAX_COORDINATE_MM``)."""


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


class Machine:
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
                    raise LineError(raw, BEYOND)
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

    def m_code(self, number: float) -> None:
        """An M code other than M98: M82/M83 set E's mode, a heater code marks a printer."""
        if number in (82.0, 83.0):
            self.e_flag = number == 83.0
            self.e_mode()
        elif number in HEATERS_M:
            self.printer = True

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
            self.scale = INCH
        elif value in PLANES:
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
            for axis in ROTARY:
                if axis in words:
                    raise LineError(raw, f"rotary or extra axis {chr(axis)} is not supported")
            given = [words.get(ord(a)) for a in "XYZ"]
            if all(g is None for g in given) and ord("E") not in words:
                raise LineError(
                    raw,
                    "G92 without axes is not supported: firmwares differ (all axes to zero, "
                    "or nothing)",
                )
            for axis, word in enumerate(given):
                if word is not None:
                    self.offset[axis] = self.pos[axis] - word * self.scale
