"""The dialect rules of the G-code reader: which G-codes move, set a mode, are read past or
are refused (and why), the arc planes, the M-codes whose text is a message or that mark a
printer, RepRapFirmware's meta commands and the letters a line may hold once.

Both dialects, printer G-code and RS-274 CAM output, are read by the same tables; the E-mode
rules that differ between printer firmwares are in :mod:`stiffmap.paths.gcode_flavors`.
Internal to :mod:`stiffmap.paths.gcode`.
"""

from __future__ import annotations

META = frozenset(b"IF ELIF ELSE WHILE BREAK CONTINUE VAR SET GLOBAL ECHO ABORT RETURN SKIP".split())
"""RepRapFirmware meta commands: control flow and variables, which change what runs."""
MESSAGE_M = frozenset({16.0, 23.0, 28.0, 29.0, 30.0, 32.0, 33.0, 117.0, 118.0, 291.0, 292.0})
"""M-codes whose text after the number is a message or a file name, not words."""
HEATERS_M = frozenset({104.0, 109.0, 140.0, 190.0})
"""Heater M-codes: a file that sets them is printer G-code (G80 there is bed levelling)."""
INCH = 25.4
"""Millimetres per inch (G20)."""
MOTION = frozenset({0.0, 1.0, 2.0, 3.0})
ARCS = (2.0, 3.0)
CANNED = frozenset({73.0, 74.0, 81.0, 82.0, 83.0, 84.0, 85.0, 86.0, 89.0})
PLANES = {17.0: (0, 1, 2), 18.0: (2, 0, 1), 19.0: (1, 2, 0)}
"""Arc plane: indices (u, v, w) of its first and second axis and its normal, u x v = w."""
PASSIVE = frozenset(
    {4.0, 11.0, 40.0, 43.0, 44.0, 49.0, 54.0, 61.0, 61.1, 64.0, 93.0, 94.0, 95.0, 96.0, 97.0}
)
"""G-codes that do not change the path's geometry; they and their words are read past."""
MODAL = frozenset({17.0, 18.0, 19.0, 20.0, 21.0, 90.0, 91.0, 90.1, 91.1, 98.0, 99.0, 80.0})
SUPPORTED = " ".join(
    f"G{code:g}"
    for code in sorted(
        {*MOTION, *CANNED, *PASSIVE, *MODAL, 10.0, 28.0, 29.0, 29.1, 92.0, 92.1, 92.2, 92.3}
    )
)
REFUSED = {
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
ROTARY = b"ABCUVW"
WORD_ONCE = frozenset(b"XYZIJKRPQLEABCUVW")
"""Letters that may appear once per line."""
