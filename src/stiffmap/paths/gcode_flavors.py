"""Firmware flavours of printer G-code: the rules that differ between Marlin, Klipper and
RepRapFirmware, and the flavour a slicer states in the file it wrote.

One table, :data:`FLAVOR_RULES`; the reader (:mod:`stiffmap.paths.gcode`) follows the row of
the file's flavour. The rules, from each firmware's source (``docs/gcode.md`` cites them):

- Marlin (``gcode/gcode.h``, ``GcodeSuite::set_relative_mode``, ``set_e_relative``,
  ``set_e_absolute``; ``gcode/gcode.cpp``, ``GcodeSuite::process_parsed_command`` and
  ``get_destination_from_command``): G90 and G91 set every axis, E included, absolute or
  relative; M82/M83 set E alone; the last of them wins. A relative E adds to the extruder's
  position.
- Klipper (``klippy/extras/gcode_move.py``, ``cmd_G90``, ``cmd_G91``, ``cmd_M82``,
  ``cmd_M83``, ``cmd_G1``): G90/G91 set ``absolute_coord`` only and M82/M83
  ``absolute_extrude`` only; E is relative while either says relative (G91 or M83). A
  relative E adds to the extruder's position.
- RepRapFirmware (``src/GCodes/GCodes2.cpp``, ``HandleGcode`` cases 90/91 set
  ``axesRelative`` only, ``HandleMcode`` cases 82/83 ``drivesRelative``;
  ``src/GCodes/GCodes.cpp``, ``LoadExtrusionAndFeedrateFromGCode``): only M82/M83 set E's
  mode. A relative E does not move the position that absolute E words are measured from
  (``latestVirtualExtruderPosition`` changes only on absolute E words and ``G92 E``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import BinaryIO

__all__ = ["FLAVORS", "FLAVOR_RULES", "FlavorRules", "flavor_in_header"]

FLAVORS = ("auto", "marlin", "klipper", "reprap")
"""Values of ``read_gcode(flavor=...)`` and of a study file's ``[study.path] flavor``."""


@dataclass(frozen=True)
class FlavorRules:
    """How one firmware reads the E-mode commands M82, M83, G90, G91.

    Attributes
    ----------
    firmware : str
        The firmware's name, for messages and documents.
    g90_sets_e : bool
        G90/G91 set E absolute/relative too (Marlin).
    g91_makes_e_relative : bool
        E is relative while G91 is in force, whatever M82 said (Klipper).
    relative_e_accumulates : bool
        A relative E word moves the extruder position that later absolute E words are
        compared with (Marlin, Klipper; not RepRapFirmware).
    """

    firmware: str
    g90_sets_e: bool
    g91_makes_e_relative: bool
    relative_e_accumulates: bool


FLAVOR_RULES = {
    "marlin": FlavorRules("Marlin", True, False, True),
    "klipper": FlavorRules("Klipper", False, True, True),
    "reprap": FlavorRules("RepRapFirmware", False, False, False),
}
"""The rules of each flavour other than ``"auto"``."""

_SLICER_FLAVORS = {
    b"reprapfirmware": "reprap",
    b"klipper": "klipper",
    b"marlin": "marlin",
    b"marlin2": "marlin",
    b"reprap": "marlin",  # PrusaSlicer's and Slic3r's "RepRap/Sprinter": Marlin's family
}
"""PrusaSlicer, SuperSlicer, OrcaSlicer, Bambu Studio and Slic3r ``; gcode_flavor = NAME``."""
_CURA_FLAVORS = {b"reprap": "reprap", b"marlin": "marlin", b"marlin(volumetric)": "marlin"}
"""Cura ``;FLAVOR:NAME`` (CuraEngine ``flavorToString``: ``RepRap`` is "RepRap (RepRap)")."""

_STATED = re.compile(
    rb"^;[ \t]*+(?:gcode_flavor[ \t]*+=[ \t]*+([^\r\n]*?)|FLAVOR:[ \t]*+([^\r\n]*?))[ \t]*+\r?$",
    re.MULTILINE | re.IGNORECASE,
)
"""A slicer's statement of the flavour: group 1 PrusaSlicer's family, group 2 Cura's."""
_HEAD_BYTES = 1 << 16
"""Bytes searched at the start of a file (Cura, Bambu Studio: the header)."""
_TAIL_BYTES = 1 << 19
"""Bytes searched at the end (PrusaSlicer, Slic3r, OrcaSlicer: the configuration block)."""


def flavor_in_header(handle: BinaryIO) -> tuple[str, str | None]:
    """The flavour the slicer states in the seekable binary file ``handle``, and the words
    it stated it in (None when the file states none: then ``"marlin"``).

    The first 64 KiB and the last 512 KiB are searched for ``; gcode_flavor = NAME``
    (PrusaSlicer, SuperSlicer, OrcaSlicer, Bambu Studio, Slic3r) and ``;FLAVOR:NAME`` (Cura),
    the first statement winning. A flavour other than RepRapFirmware and Klipper (Marlin,
    RepRap/Sprinter, Repetier, Smoothie, ...) is read by Marlin's rules. ``handle`` is left
    at the start.
    """
    start = handle.tell()
    head = handle.read(_HEAD_BYTES)
    size = handle.seek(0, 2)
    tail = b""
    if size - start > _HEAD_BYTES:
        at = max(start + _HEAD_BYTES, size - _TAIL_BYTES)
        handle.seek(at)
        tail = handle.read()
        if at > start + _HEAD_BYTES:
            tail = tail[tail.find(b"\n") + 1 :]  # from the first whole line
    handle.seek(start)
    for text in (head, tail):
        found = _STATED.search(text)
        if found is not None:
            stated = found[0].strip().decode("ascii", "replace")
            if found[1] is not None:
                return _SLICER_FLAVORS.get(found[1].lower(), "marlin"), stated
            return _CURA_FLAVORS.get(found[2].lower(), "marlin"), stated
    return "marlin", None
