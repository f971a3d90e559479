"""Rewrite a G-code file with new coordinates for the points :func:`read_gcode` read from it.

Which line supplies which path point comes from the reader itself: ``Toolpath.lines`` names
the line of every point, and :func:`~stiffmap.paths.gcode.trace_gcode` reads the file again
with the same rules (``feed``, ``clip``, G92, G91, G20, arc planes, M-codes read past) and
gives every moving line's modes. A path point is *supplied* by the G0/G1/G2/G3 line whose
move ends at it: each feed move's line, and the line of the move that leads into a run (the
run starts where that move ends). Those lines get the new coordinates; every other moving
line keeps the position it reached (in G91 its increments change when the line before it
moved; after a G92 X/Y/Z that followed a moved point, its words change so that it still ends
where it did). So travel keeps its course except its last move before each run, which ends
at the run's new first point: the material is laid from where the compensation wants it.

Only X, Y, Z words (and an arc's centre words) change; comments, E, F, M-codes, line order
and everything else are kept byte for byte. A coordinate that changes is written with the
decimals of the original word, at least :data:`MIN_DECIMALS` (one more in inches); an axis
that a line leaves out but whose new value differs is added after the line's last G or
coordinate word.

Arcs (G2/G3, in G17, G18 or G19) are kept as arcs: the end point takes its new coordinates
and the centre is put where the arc of the original radius passes through the new start and
end (a half circle whose chord grew: the chord's middle; R arcs keep R); a full circle stays
a full circle through its new start. A travel arc whose start moved gets its centre moved
likewise. The chord points between are corrected only as far as the two ends are:
:func:`rewrite_gcode` returns the largest difference of the corrections at an arc's two ends.
Canned cycles are refused: one line makes several moves that no coordinate words could move
one by one.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from os import PathLike

import numpy as np
from numpy.typing import NDArray

from stiffmap.errors import InputError
from stiffmap.paths.gcode import GcodeTrace, trace_gcode
from stiffmap.paths.partframe import PartExtent, file_from_part
from stiffmap.paths.toolpath import Toolpath
from stiffmap.validate import display_name

__all__ = ["MATCH_TOL_MM", "MIN_DECIMALS", "Rewritten", "match_lines", "rewrite_gcode"]

MIN_DECIMALS = 4
"""Fewest decimals of a rewritten coordinate in mm (0.1 µm steps; 5 in inches)."""
MATCH_TOL_MM = 1e-6
"""Largest difference (mm, per axis) between a line's end and the path point it supplies."""
_WORD = re.compile(r"([A-Za-z])[ \t]*([+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+))")
_COMMENT = re.compile(r"\([^)]*\)|;.*")
_CENTRE = "IJK"
_PLANES = {17.0: (0, 1, 2), 18.0: (2, 0, 1), 19.0: (1, 2, 0)}
"""Arc plane: indices (u, v, w) of its axes and its normal, as the reader's."""


@dataclass(frozen=True)
class Rewritten:
    """The rewritten text and what was matched.

    Attributes
    ----------
    text
        The new file.
    lines
        ``(N,)`` the file line (from 1) that supplies each path point, 0 where none does (an
        arc's chord points; a run that starts at the origin or where G28 put the tool).
    arc_mismatch_mm
        Largest difference of the corrections at the two ends of an arc, mm (0 without arcs).
    """

    text: str
    lines: NDArray[np.int64]
    arc_mismatch_mm: float

    @property
    def matched(self) -> NDArray[np.bool_]:
        """``(N,)`` True for each path point a line supplied."""
        return self.lines > 0


def _close(a: NDArray, b: NDArray) -> bool:
    return bool(np.all(np.abs(a - b) <= MATCH_TOL_MM * np.maximum(1.0, np.abs(b) * 1e-3)))


def _supply(
    trace: GcodeTrace, toolpath: Toolpath, nominal: NDArray, source: str
) -> tuple[dict[int, int], NDArray[np.int64]]:
    """Which path point each line supplies (line -> point index), and ``(N,)`` the line that
    supplies each point (0: none). Raises InputError when the path is not this file's."""
    if toolpath.lines is None:
        raise InputError(
            source, None, "the path does not say which file line each point came from: "
            "compensate a path read from this file by read_gcode"
        )  # fmt: skip
    steps = {step.line: step for step in trace.steps}
    for step in trace.steps:
        if step.what == "canned":
            raise InputError(
                source, f"line {step.line}", f"canned cycle G{step.code:g} cannot be "
                "compensated: one line makes several moves; expand it into G0/G1 moves"
            )  # fmt: skip
    supplies: dict[int, int] = {}
    line_of = np.zeros(len(nominal), np.int64)
    for k, line in enumerate(toolpath.lines.tolist()):
        step = steps.get(line)
        end = trace.points[step.stop - 1] if step is not None and step.stop > step.first else None
        at_end = end is not None and _close(nominal[k], end)
        if step is not None and step.what == "arc" and not at_end:
            continue  # a chord point inside the arc
        if (line == 0 and _close(nominal[k], trace.points[0])) or (
            at_end and step is not None and step.what in ("home", "lost")
        ):
            continue  # where the file put the tool with no coordinates to change
        if not at_end or step is None or step.what not in ("line", "arc"):
            raise InputError(
                source, None, f"the file's moves do not match the path read from it (point "
                f"{k + 1} of {len(nominal)}, line {line})"
            )  # fmt: skip
        supplies[line] = k
        line_of[k] = line
    return supplies, line_of


def match_lines(
    path: str | PathLike[str], toolpath: Toolpath, extent: PartExtent | None = None
) -> NDArray[np.int64]:
    """``(N,)`` the line (from 1) of the G-code file ``path`` that supplies each point of
    ``toolpath``, the path :func:`~stiffmap.paths.read_gcode` read from it (in the part
    frame ``extent`` when given, else in the file's coordinates); 0 where no line does.

    Raises
    ------
    InputError
        The path does not come from this file (a point is not where its line's move ends),
        or the file has a canned cycle.
    """
    source = display_name(path)
    nominal = toolpath.points if extent is None else file_from_part(toolpath.points, extent)
    return _supply(trace_gcode(path), toolpath, nominal, source)[1]


def _words(line: str) -> dict[str, re.Match[str]]:
    """The words of ``line`` outside comments, by upper-case letter (G: the last one)."""
    found: dict[str, re.Match[str]] = {}
    start = 0
    spans = []
    for m in _COMMENT.finditer(line):
        spans.append((start, m.start()))
        start = m.end()
    spans.append((start, len(line)))
    for a, b in spans:
        for w in _WORD.finditer(line, a, b):
            found[w.group(1).upper()] = w
    return found


def _format(value: float, original: str | None, decimals: int) -> str:
    """``value`` with the decimals of ``original``, at least ``decimals``; no "-0"."""
    if original is not None and "." in original:
        decimals = max(decimals, len(original.split(".")[1]))
    text = f"{value:.{decimals}f}"
    return text.lstrip("-") if float(text) == 0.0 else text


class _Line:
    """Edits of one line's words, and the values the reader will take from them."""

    def __init__(self, text: str, scale: float) -> None:
        self.text = text
        self.words = _words(text)
        self.scale = scale
        self.decimals = MIN_DECIMALS + (scale != 1.0)
        self.edits: list[tuple[int, int, str]] = []
        after = [w.end() for a, w in self.words.items() if a in "GXYZIJK"]
        self.after = max(after, default=len(text.rstrip("\r\n")))

    def put(self, letter: str, value: float, default: float) -> float | None:
        """Write ``value`` (file units) as ``letter``, which left out means ``default``; the
        value the reader will take, None if the word stays left out."""
        w = self.words.get(letter)
        if w is not None:
            old = float(w.group(2))
            if math.isclose(value, old, rel_tol=0.0, abs_tol=1e-12):
                return old
            text = _format(value, w.group(2), self.decimals)
            self.edits.append((w.start(2), w.end(2), text))
            return float(text)
        if math.isclose(value, default, rel_tol=0.0, abs_tol=1e-12):
            return None
        text = _format(value, None, self.decimals)
        self.edits.append((self.after, self.after, f" {letter}{text}"))
        return float(text)

    def value(self, letter: str) -> float | None:
        w = self.words.get(letter)
        return None if w is None else float(w.group(2))

    def result(self) -> str:
        line = self.text
        order = sorted(range(len(self.edits)), key=lambda n: (*self.edits[n][:2], n))
        for n in reversed(order):
            a, b, text = self.edits[n]
            line = line[:a] + text + line[b:]
        return line


def _centre(start: NDArray, end: NDArray, radius: float, guess: NDArray) -> NDArray:
    """Centre ``(2,)`` of the circle of ``radius`` through ``start`` and ``end`` (2-vectors)
    nearest ``guess``; the chord's middle when the chord is longer than the diameter (a half
    circle stretched), ``guess`` when the ends coincide (a full circle)."""
    mid = (start + end) / 2.0
    chord = end - start
    half = float(np.linalg.norm(chord)) / 2.0
    if half <= 1e-9:
        return guess
    if half >= radius:
        return mid
    normal = np.array([-chord[1], chord[0]]) / (2.0 * half)
    h = math.sqrt(radius * radius - half * half)
    a, b = mid + h * normal, mid - h * normal
    return a if np.linalg.norm(a - guess) <= np.linalg.norm(b - guess) else b


def rewrite_gcode(
    path: str | PathLike[str],
    toolpath: Toolpath,
    new_points: NDArray[np.float64],
    extent: PartExtent | None = None,
) -> Rewritten:
    """The G-code file ``path``, which :func:`~stiffmap.paths.read_gcode` read as
    ``toolpath``, with its points moved to ``new_points (N, 3)`` (mm).

    ``toolpath`` and ``new_points`` are in the part frame ``extent``
    (:func:`~stiffmap.paths.partframe.part_frame`) when it is given, else in the file's
    coordinates; the file is written in its own coordinates, units and modes. A point whose
    new coordinates are NaN keeps its old ones.

    Raises
    ------
    InputError
        As :func:`match_lines`; the file cannot be read again.
    """
    source = display_name(path)
    if extent is None:
        nominal, new = toolpath.points, np.asarray(new_points, dtype=np.float64)
    else:
        nominal = file_from_part(toolpath.points, extent)
        new = file_from_part(new_points, extent)
    new = np.where(np.isfinite(new), new, nominal)
    trace = trace_gcode(path)
    supplies, line_of = _supply(trace, toolpath, nominal, source)
    try:
        with open(path, encoding="utf-8", newline="") as handle:
            text = handle.read()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(source, None, f"cannot read the file again: {exc}") from None
    lines = [line + "\n" for line in text.split("\n")]
    lines[-1] = lines[-1][:-1]
    old = np.zeros(3)  # position in the original file, mm (the reader's frame)
    now = np.zeros(3)  # position in the rewritten file
    delta = np.zeros(3)  # G92 offset of the rewritten file minus the original's
    saved = np.zeros(3)
    mismatch = 0.0
    for step in trace.steps:
        end = trace.points[step.stop - 1] if step.stop > step.first else old
        if step.what == "set":
            if step.code == 92.0:
                for a in step.named:
                    i = "XYZ".index(a)
                    delta[i] = now[i] - old[i]
            elif step.code in (92.1, 92.2):
                saved = delta.copy() if step.code == 92.2 else np.zeros(3)
                delta = np.zeros(3)
            else:
                delta = saved.copy()
            continue
        if step.what == "home":
            homed = np.array([a in step.named for a in "XYZ"]) if step.named else np.ones(3, bool)
            now = np.where(homed, end, now)
        if step.what not in ("line", "arc"):
            old = end.copy()
            continue
        k = supplies.get(step.line)
        edit = _Line(lines[step.line - 1], step.scale)
        base = np.asarray(step.offset) + delta  # the rewritten file's G92 offset
        if k is None:  # the line keeps its words: where they take the tool now
            goal = now.copy()
            for i, a in enumerate("XYZ"):
                word = edit.value(a) if a in step.named else None
                if word is not None:
                    goal[i] = word * step.scale + (base[i] if step.absolute else now[i])
        else:
            goal = new[k]
        full_circle = step.what == "arc" and _close(old, end)
        if full_circle:
            goal = now.copy()
        reached = now.copy()
        for i, a in enumerate("XYZ"):
            if step.absolute:
                here = (now[i] - base[i]) / step.scale
                word = edit.put(a, (goal[i] - base[i]) / step.scale, here)
                if word is not None:
                    reached[i] = word * step.scale + base[i]
            else:
                word = edit.put(a, (goal[i] - now[i]) / step.scale, 0.0)
                if word is not None:
                    reached[i] = now[i] + word * step.scale
        if step.what == "arc" and edit.value("R") is None:
            u, v, _w = _PLANES[step.plane]
            letters = _CENTRE[u], _CENTRE[v]
            given = [edit.value(c) for c in letters]
            offset = np.asarray(step.offset)
            if step.centre_absolute:
                c_old = np.array([old[j] if g is None else g * step.scale + offset[j]
                                  for g, j in zip(given, (u, v), strict=True)])  # fmt: skip
            else:
                c_old = old[[u, v]] + np.array([g or 0.0 for g in given]) * step.scale
            radius = float(np.linalg.norm(old[[u, v]] - c_old))
            shift_start, shift_end = now - old, reached - end
            guess = c_old + (shift_start[[u, v]] + shift_end[[u, v]]) / 2.0
            if full_circle:
                guess = c_old + shift_start[[u, v]]
            c_new = _centre(now[[u, v]], reached[[u, v]], radius, guess)
            for c, j, value in zip(letters, (u, v), c_new, strict=True):
                if step.centre_absolute:  # a centre word left out is the start's coordinate
                    edit.put(c, (value - base[j]) / step.scale, (now[j] - base[j]) / step.scale)
                else:
                    edit.put(c, (value - now[j]) / step.scale, 0.0)
            if k is not None:
                gap = (shift_end - shift_start)[[u, v]]
                mismatch = max(mismatch, float(np.linalg.norm(gap)))
        lines[step.line - 1] = edit.result()
        old, now = end.copy(), reached
    return Rewritten("".join(lines), line_of, mismatch)
