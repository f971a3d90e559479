"""The line lexer of the G-code reader: the file in blocks of whole lines, the regular
expressions that read a common line in one step (and a plain M-code or arc line in one more),
the words of any other line, comments, and the error of one line.

Internal to :mod:`stiffmap.paths.gcode`.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from typing import BinaryIO

_NUMBER = rb"[+-]?+(?:[0-9]++(?:\.[0-9]*+)?+|\.[0-9]++)"
WORD = re.compile(rb"([A-Z])[ \t]*+(" + _NUMBER + rb")?+|(\S)")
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
LINE = re.compile(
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
PLAIN_M = re.compile(
    rb"[ \t]*+(?:N[0-9]++[ \t]*+)?+M([0-9]++)(?:[ \t]++[A-FH-LN-Z](?:"
    + _NUMBER
    + rb")?+)*+"
    + rb"[ \t]*+(?:;[\x01-\x09\x0b\x0c\x0e-\x7f]*+)?+\r?+"
)
"""(The whole text of) a plain M-code line: one M code and words of other letters but G and M
(``M104 S215``, ``M106 S255``, ``M204 P800 T500``, ``M73 P1 R70``); group 1 its number."""
PLAIN_ARC = re.compile(
    rb"[ \t]*+(?:N[0-9]++[ \t]*+)?+(?:G0?([23])[ \t]*+)?+(?:(?:"
    + b"|".join(_once(letter) for letter in (b"X", b"Y", b"Z", b"E", b"I", b"J", b"K", b"R"))
    + b"|[FS]"
    + _NUMBER
    + _PLAIN_END
)
"""(The whole text of) a plain arc line: ``G2``/``G3`` (or no G word) and X Y Z E I J K R (each
once) F S in any order; groups: the motion digit, X, Y, Z, E, I, J, K, R."""
ANY_LINE = re.compile(rb"(){0}" * 11 + rb"([^\n]*)\n")
"""Every line and its newline as group 12 (groups 1-11 never match): all go the general way."""

HEAD = re.compile(rb"[ \t]*+(?:N[ \t]*+[0-9]++[ \t]*+)?+([MT])[ \t]*+([0-9]++(?:\.[0-9]*+)?+)?")
"""A line whose command is an M or T code: its letter and number."""
IDENTIFIER = re.compile(rb"[ \t]*+([A-Z_][A-Z_][A-Z0-9_]*+)(?![A-Z0-9_])")
"""A line starting with a name of two letters or more: a Klipper or RepRapFirmware command."""
PROGRAM_NUMBER = re.compile(rb"[ \t]*+(?:N[0-9]++[ \t]*+)?+O[ \t]*+[0-9]++[ \t]*+")
"""A Fanuc-style program number line ``O1234``."""

CONTROL = re.compile(rb"[\x00-\x08\x0a-\x0c\x0e-\x1f\x7f]")
"""A control character other than a tab or a carriage return."""
_BLOCK = 1 << 20
"""Bytes read at a time; a line longer than this means the file is not G-code."""


class LineError(Exception):
    """A problem with one line; ``number`` (from 1) is filled in by whoever knows it."""

    def __init__(self, raw: bytes, why: str, *, quote: bool = True, number: int = 0) -> None:
        text = raw[:200].decode("utf-8", "replace").replace("\t", " ").strip()
        text = "".join(c if c.isprintable() else "?" for c in text)
        if len(text) > 80:
            text = text[:77] + "..."
        self.problem = f"cannot parse '{text}': {why}" if quote else why
        self.number = number
        super().__init__(self.problem)


def blocks(handle: BinaryIO) -> Iterator[bytes]:
    """The file in blocks of whole lines, each ending with a newline."""
    carry = b""
    lines = 0
    while True:
        if len(carry) > _BLOCK:
            raise LineError(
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


def strip_comments(code: bytes) -> bytes | None:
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
