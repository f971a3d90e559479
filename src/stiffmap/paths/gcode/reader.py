"""The line-by-line reader of G-code: the fast path, which reads the common lines in one
function on local copies of the machine's state, and the general way, which splits any other
line into words and dispatches its codes to the machine, its arcs and its canned cycles.

Internal to :mod:`stiffmap.paths.gcode`.
"""

from __future__ import annotations

from collections.abc import Iterable

from stiffmap.paths.gcode.arcs import ArcMoves
from stiffmap.paths.gcode.canned import CannedCycles
from stiffmap.paths.gcode.dialect import (
    ARCS,
    CANNED,
    MESSAGE_M,
    META,
    MODAL,
    MOTION,
    PASSIVE,
    REFUSED,
    ROTARY,
    SUPPORTED,
    WORD_ONCE,
)
from stiffmap.paths.gcode.lexer import (
    ANY_LINE,
    CONTROL,
    HEAD,
    IDENTIFIER,
    LINE,
    PLAIN_ARC,
    PLAIN_M,
    PROGRAM_NUMBER,
    WORD,
    LineError,
    strip_comments,
)
from stiffmap.paths.gcode.machine import BEYOND, EXTRUDES, FEED, LineStep
from stiffmap.paths.toolpath import MAX_COORDINATE_MM

_G_IS = ord("G")


class Reader(ArcMoves, CannedCycles):
    """Reads a file's lines into the machine: :meth:`read`, line by line."""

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
        """Read every line of ``blocks``; raises :class:`LineError` with the line number.

        Common lines work on local copies of the state; any other line goes to
        :meth:`general`, with the state written back before and read again after it.
        """
        lines_before = 0
        scan = (ANY_LINE if self.trace is not None else LINE).finditer
        quick = self.trace is None  # plain M-code and arc lines without the general way
        plain_arc, plain_m = PLAIN_ARC.fullmatch, PLAIN_M.fullmatch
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
                            if found is not None and (found[1] is not None or motion in ARCS):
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
                                raise LineError(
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
                                raise LineError(line[0], BEYOND)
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
            except LineError as exc:
                start = 0 if line is None else line.start()
                exc.number = lines_before + block.count(b"\n", 0, start) + 1
                raise
            lines_before += block.count(b"\n")
        self.pos, self.motion, self.e = [x, y, z], motion, e

    def general(self, raw: bytes) -> None:
        """Interpret a line that is not of the common form."""
        if b"\0" in raw:
            raise LineError(raw, "not a text file: it holds NUL bytes", quote=False)
        cr = raw.find(b"\r")
        if cr != -1 and cr < len(raw) - 1:
            raise LineError(raw, "a carriage return inside a line: expected LF or CRLF line ends")
        try:
            raw.decode("utf-8")
        except UnicodeDecodeError:
            raise LineError(raw, "not a text file: bytes that are not UTF-8", quote=False) from None
        code = raw.upper()
        head = HEAD.match(code)
        if head is not None and head[1] == b"M" and head[2] and float(head[2]) in MESSAGE_M:
            self.saw_code = True
            return
        if b"(" in code or b";" in code:
            code = strip_comments(code)
            if code is None:
                raise LineError(raw, "a '(' comment is not closed")
        stripped = code.strip()
        if not stripped or stripped == b"%":
            return
        self.saw_code = True
        name = IDENTIFIER.match(code)
        if name is not None:
            if name[1] in META:
                raise LineError(
                    raw,
                    "RepRapFirmware meta commands (if, while, var, ...) are not supported",
                )
            return  # a Klipper or firmware command: no motion of the part's path
        control = CONTROL.search(code)
        if control is not None:
            raise LineError(raw, f"unexpected control character 0x{control[0][0]:02x}")
        if b"#" in code or b"[" in code or b"{" in code:
            raise LineError(
                raw, "# parameters and [ ] or { } expressions are not supported: give numbers"
            )
        if stripped[:1] == b"O":
            if PROGRAM_NUMBER.fullmatch(stripped):
                return
            raise LineError(raw, "O-word subroutines and control flow are not supported")
        found = WORD.findall(code)
        if head is not None and not any(letter == b"G" and value for letter, value, _ in found):
            self.m_or_t(raw, found)
            return
        gs: list[float] = []
        words: dict[int, float] = {}
        named: dict[int, None] = {}  # letters in line order
        for letter, value, bad in found:
            if bad:
                if bad[0] >= 0x80:
                    raise LineError(raw, "unexpected non-ASCII character")
                if not bad.decode("ascii").isprintable():
                    raise LineError(raw, f"unexpected control character 0x{bad[0]:02x}")
                raise LineError(raw, f"unexpected character '{bad.decode('ascii')}'")
            key = letter[0]
            if key == _G_IS:
                if value:
                    gs.append(float(value))
                continue
            named[key] = None
            if not value:
                continue
            if key in WORD_ONCE:
                if key in words:
                    raise LineError(raw, f"{letter.decode()} is given twice")
                words[key] = float(value)
        self.g_line(raw, gs, words, named, found)

    def m_or_t(self, raw: bytes, found: list) -> None:
        """A line whose command is an M or T code: its words are its own, read past."""
        for letter, value, _ in found:
            if letter == b"M" and value:
                if float(value) == 98.0:
                    raise LineError(raw, "subprogram calls (M98) are not supported")
                self.m_code(float(value))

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
            if value in MOTION or value in CANNED:
                if motion is not None:
                    raise LineError(raw, "two motion commands on one line")
                motion = value
            elif value in MODAL:
                self.modal(value)
            elif value in PASSIVE:
                if value in (4.0, 11.0):
                    command = value
            elif value in (10.0, 28.0, 29.0, 29.1, 92.0, 92.1, 92.2, 92.3):
                if command is not None and command not in (4.0, 11.0):
                    raise LineError(raw, f"G{command:g} and G{value:g} on one line")
                command = value
            elif value in REFUSED:
                raise LineError(raw, REFUSED[value])
            else:
                raise LineError(raw, f"unsupported G-code G{value:g} (supported: {SUPPORTED})")
        self.m_or_t(raw, found)  # after the G-codes: G90 M83 leaves E relative
        if command in (4.0, 11.0, 29.0, 29.1):  # G29.1 (Bambu): a Z offset, no move
            if command == 29.0:
                self.lose_position()
            return
        if command is None and 80.0 in gs and self.printer:
            self.lose_position()  # Prusa's G80: mesh bed levelling, its words are a region
            return
        if command is not None and motion is not None:
            raise LineError(raw, f"G{command:g} and a motion command on one line")
        if command != 28.0:
            for key in named:
                if key not in words and key in WORD_ONCE:
                    raise LineError(raw, f"'{chr(key)}' is not followed by a number")
        extrudes = self.extrude(words.get(ord("E")), command == 92.0)
        if command == 10.0:
            if ord("L") in words or any(ord(a) in words for a in "XYZ"):
                raise LineError(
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
        for axis in ROTARY:
            if axis in words or axis in named:
                if on_line is None and gs and not has_xyz:
                    codes = " ".join(f"G{g:g}" for g in gs)
                    raise LineError(
                        raw, f"word {chr(axis)} is not supported here: {codes} takes no "
                        f"{chr(axis)} word and the line does not move"
                    )  # fmt: skip
                raise LineError(
                    raw,
                    f"rotary or extra axis {chr(axis)} is not supported: it changes the tool's "
                    "pose or adds an axis the path cannot hold",
                )
        motion = self.motion
        if ord("H") in named and motion in (0.0, 1.0) and 43.0 not in gs and 44.0 not in gs:
            special = next((float(v) for letter, v, _ in found if letter == b"H" and v), 0.0)
            if special != 0.0:
                raise LineError(
                    raw, f"G{motion:g} H{special:g} is a RepRapFirmware special move (H1, H3, "
                    "H4: until an endstop triggers; H2: single motors) and is not supported: "
                    "where it ends is not in the file (home with G28)"
                )  # fmt: skip
        if motion is None:
            if has_xyz:
                raise LineError(raw, "coordinates before any motion command (G0/G1/G2/G3)")
            return
        if motion in CANNED:
            if has_xyz or ord("R") in words:
                self.canned(raw, motion, words)
            return
        centre = [words.get(ord(a)) for a in "IJK"]
        radius = words.get(ord("R"))
        arc = motion >= 2.0
        if not has_xyz and not (arc and (radius is not None or any(c is not None for c in centre))):
            return
        end = self.target(xw, yw, zw, raw)
        kind = (FEED if motion != 0.0 else 0) | (EXTRUDES if extrudes else 0)
        if not arc:
            self.move(end, kind)
            return
        if ord("P") in words and words[ord("P")] != 1.0:
            raise LineError(raw, "arcs of several turns (P) are not supported")
        self.arc(raw, motion, end, centre, radius, kind)
