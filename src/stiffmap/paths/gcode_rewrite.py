"""Rewrite a G-code file with new coordinates for the points :func:`read_gcode` read from it.

Only coordinate words change: X, Y, Z of every motion line (and I, J of arcs); comments, E,
F, M-codes, line order and everything else are kept byte for byte. A coordinate that changes
is written with the decimals of the original word, at least :data:`MIN_DECIMALS`; an axis
that a line leaves out but whose new value differs from the current one is added after the
line's last coordinate word. Relative (G91) lines get the new increments; inches (G20) are
kept.

Which line supplies which path point is decided once, by :func:`match_lines`, from the
reader's rules: a feed run starts where the tool stands (the end of the travel move before
it, or the origin / a G28 position), and every feed line (G1/G2/G3) appends its end point; an
arc appends its chord points first. The lines are matched to the points in order and by
position (within :data:`MATCH_TOL_MM`), so a reader that keeps other points fails loudly
(:class:`~stiffmap.errors.InputError`) rather than move the wrong line.

Arcs (G2/G3) are kept as arcs, not re-emitted as chords: the end point takes its new
coordinates and the centre (I, J) is put where the arc of the original radius passes through
the new start and end (R arcs keep R), so the controller accepts it; the chord points between
are corrected only as far as the two ends are. :func:`rewrite_gcode` returns the largest
difference of the corrections at an arc's two ends, a measure of what that leaves out.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from os import PathLike

import numpy as np
from numpy.typing import NDArray

from stiffmap.errors import InputError
from stiffmap.paths.toolpath import Toolpath
from stiffmap.validate import display_name

__all__ = ["MATCH_TOL_MM", "MIN_DECIMALS", "Rewritten", "match_lines", "rewrite_gcode"]

MIN_DECIMALS = 4
"""Fewest decimals of a rewritten coordinate (0.1 µm steps in mm)."""
MATCH_TOL_MM = 1e-6
"""Largest difference (mm, per axis) between a line's end and the path point it supplies."""
_WORD = re.compile(r"([A-Za-z])[ \t]*([+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+))")
_COMMENT = re.compile(r"\([^)]*\)|;.*")


@dataclass(frozen=True)
class Rewritten:
    """The rewritten text and what was matched.

    Attributes
    ----------
    text
        The new file.
    lines
        ``(N,)`` 0-based index of the file line that supplies each path point
        (:func:`match_lines`), -1 where none does.
    arc_mismatch_mm
        Largest difference of the corrections at the two ends of an arc, mm (0 without arcs).
    """

    text: str
    lines: NDArray[np.int64]
    arc_mismatch_mm: float

    @property
    def matched(self) -> NDArray[np.bool_]:
        """``(N,)`` True for each path point a line supplied."""
        return self.lines >= 0


@dataclass(frozen=True)
class _Move:
    """A line that moves the tool: its words, the modal state and its start and end (mm)."""

    index: int
    words: list[re.Match[str]]
    letters: dict[str, re.Match[str]]
    motion: int  # 0-3; -1 for a G28 home move
    absolute: bool
    scale: float
    start: NDArray[np.float64]
    end: NDArray[np.float64]


def _code_spans(line: str) -> list[tuple[int, int]]:
    """Spans of ``line`` outside comments."""
    spans, start = [], 0
    for m in _COMMENT.finditer(line):
        spans.append((start, m.start()))
        start = m.end()
    spans.append((start, len(line)))
    return spans


def _words(line: str) -> list[re.Match[str]]:
    found = []
    for a, b in _code_spans(line):
        found += list(_WORD.finditer(line, a, b))
    return found


def _home_axes(letters: dict[str, re.Match[str]]) -> NDArray[np.bool_]:
    """``(3,)`` the axes a G28 line sends home: those it names, all if it names none."""
    named = np.array([a in letters for a in "XYZ"])
    return named if named.any() else np.ones(3, bool)


def _moves(lines: Sequence[str]) -> Iterator[_Move]:
    """The lines of a file that move the tool, in order, with the file's positions (mm)."""
    position = np.zeros(3)
    scale, absolute, motion = 1.0, True, None
    for index, line in enumerate(lines):
        words = _words(line)
        letters = {}
        gs = []
        for w in words:
            letter = w.group(1).upper()
            if letter == "G":
                gs.append(float(w.group(2)))
            else:
                letters[letter] = w
        for g in gs:
            if g in (0.0, 1.0, 2.0, 3.0):
                motion = int(g)
            elif g == 90.0:
                absolute = True
            elif g == 91.0:
                absolute = False
            elif g == 20.0:
                scale = 25.4
            elif g == 21.0:
                scale = 1.0
        if 28.0 in gs:
            end = np.where(_home_axes(letters), 0.0, position)
            yield _Move(index, words, letters, -1, absolute, scale, position, end)
            position = end
            continue
        if 92.0 in gs or motion is None:
            continue
        if not any(a in letters for a in "XYZ") and not (
            motion in (2, 3) and any(a in letters for a in "IJR")
        ):
            continue
        end = position.copy()
        for i, a in enumerate("XYZ"):
            if a in letters:
                v = float(letters[a].group(2)) * scale
                end[i] = v if absolute else position[i] + v
        yield _Move(index, words, letters, motion, absolute, scale, position, end)
        position = end


def _at(a: NDArray, b: NDArray) -> bool:
    return bool(np.all(np.abs(a - b) <= MATCH_TOL_MM))


def match_lines(lines: Sequence[str], toolpath: Toolpath) -> NDArray[np.int64]:
    """``(N,)`` 0-based index of the line of ``lines`` (a G-code file's lines) whose move ends
    at each point of ``toolpath``, the path :func:`~stiffmap.paths.read_gcode` read from it;
    -1 where no line does (an arc's chord points; a run that starts at the origin or at a G28
    position).

    A run's first point is supplied by the travel (G0) line that ends there, just before the
    run; every other point by the next feed (G1/G2/G3) line that ends at it, after the chord
    points of an arc. A feed line that does not end at the next point (a run that does not
    move, which the reader drops) supplies nothing.

    Raises
    ------
    InputError
        When some path point is left after the last line: the file's moves are not the path.
    """
    pts = toolpath.points
    n = len(pts)
    run_start = np.zeros(n, bool)
    run_start[toolpath.run_starts] = True
    line_of = np.full(n, -1, dtype=np.int64)
    k = 0  # next path point
    for move in _moves(lines):
        if k >= n or move.motion < 0:
            continue
        if move.motion == 0:
            if run_start[k] and _at(pts[k], move.end):
                line_of[k] = move.index
                k += 1
            continue
        if run_start[k] and _at(pts[k], move.start):
            k += 1  # the run began where no travel line put the tool (the origin, a G28)
        step = 0
        if move.motion in (2, 3):  # the arc's chords, then its end point
            while k + step < n - 1 and not _at(pts[k + step], move.end):
                step += 1
        if k + step < n and _at(pts[k + step], move.end):
            k += step
            line_of[k] = move.index
            k += 1
    if k < n:
        raise InputError(
            toolpath.source, None, f"the file's moves do not match the path read from it "
            f"(point {k + 1} of {n} has no line)"
        )  # fmt: skip
    return line_of


def _format(value: float, original: str | None) -> str:
    decimals = MIN_DECIMALS
    if original is not None and "." in original:
        decimals = max(decimals, len(original.split(".")[1]))
    text = f"{value:.{decimals}f}"
    return "0." + "0" * decimals if text.lstrip("-") == "0." + "0" * decimals else text


def rewrite_gcode(
    path: str | PathLike[str], toolpath: Toolpath, new_points: NDArray[np.float64]
) -> Rewritten:
    """The G-code file ``path``, which :func:`~stiffmap.paths.read_gcode` read as
    ``toolpath``, with its points moved to ``new_points (N, 3)`` (mm, the file's frame).

    A point whose new coordinates are NaN keeps its old ones.
    """
    source = display_name(path)
    pts = toolpath.points
    new = np.where(np.isfinite(new_points), new_points, pts)
    try:
        with open(path, encoding="utf-8-sig", newline="") as handle:
            lines = handle.read().splitlines(keepends=True)
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(source, None, f"cannot read the file again: {exc}") from None
    line_of = match_lines(lines, toolpath)
    supplies = {int(line): k for k, line in enumerate(line_of) if line >= 0}
    current = np.zeros(3)  # the rewritten file's position, mm
    mismatch = 0.0
    out = list(lines)
    for move in _moves(lines):
        if move.motion < 0:  # G28: the named axes go home in both files
            current = np.where(_home_axes(move.letters), 0.0, current)
            continue
        goal = move.end.copy()
        k = supplies.get(move.index)
        if k is not None:
            goal = new[k]
            if move.motion in (2, 3):
                if _at(move.start, move.end):
                    goal = current.copy()  # a full circle stays one: it ends where it starts
                shift_end = new[k] - pts[k]
                shift_start = current - move.start
                mismatch = max(mismatch, float(np.linalg.norm((shift_end - shift_start)[:2])))
        out[move.index] = _rewrite_line(lines[move.index], move, goal, current)
        current = goal
    return Rewritten("".join(out), line_of, mismatch)


def _centre(
    letters: dict[str, re.Match[str]],
    start_nominal: NDArray,
    start: NDArray,
    target: NDArray,
    end: NDArray,
    scale: float,
) -> NDArray:
    """Centre (x, y) of the arc of the original radius through the new ``start`` and ``end``,
    on the side of the original centre (moved by the mean correction)."""
    offset = np.array([float(letters[a].group(2)) if a in letters else 0.0 for a in "IJ"])
    old_centre = start_nominal[:2] + offset * scale
    radius = float(np.linalg.norm(offset * scale))
    guess = old_centre + (start[:2] - start_nominal[:2] + end[:2] - target[:2]) / 2.0
    mid = (start[:2] + end[:2]) / 2.0
    chord = end[:2] - start[:2]
    half = float(np.linalg.norm(chord)) / 2.0
    if half <= 1e-9 or half >= radius:
        return guess
    normal = np.array([-chord[1], chord[0]]) / (2.0 * half)
    h = math.sqrt(radius * radius - half * half)
    a, b = mid + h * normal, mid - h * normal
    return a if np.linalg.norm(a - guess) <= np.linalg.norm(b - guess) else b


def _rewrite_line(line: str, move: _Move, goal: NDArray, current: NDArray) -> str:
    """``line`` with X Y Z (and I J of an arc) set to reach ``goal`` from ``current``."""
    words, letters, scale = move.words, move.letters, move.scale
    edits: list[tuple[int, int, str]] = []
    for i, a in enumerate("XYZ"):
        value = goal[i] if move.absolute else goal[i] - current[i]
        if a in letters:
            w = letters[a]
            old = float(w.group(2))
            if not math.isclose(value / scale, old, rel_tol=0.0, abs_tol=1e-12):
                edits.append((w.start(2), w.end(2), _format(value / scale, w.group(2))))
        elif abs(goal[i] - current[i]) > 1e-12:
            after = max((w.end() for w in words if w.group(1).upper() in "GXYZ"), default=len(line))
            edits.append((after, after, f" {a}{_format(value / scale, None)}"))
    if move.motion in (2, 3) and ("I" in letters or "J" in letters):
        centre = _centre(letters, move.start, current, move.end, goal, scale)
        for i, a in enumerate("IJ"):
            if a in letters:
                w = letters[a]
                value = (centre[i] - current[i]) / scale
                if not math.isclose(value, float(w.group(2)), rel_tol=0.0, abs_tol=1e-12):
                    edits.append((w.start(2), w.end(2), _format(value, w.group(2))))
    for a, b, text in sorted(edits, reverse=True):
        line = line[:a] + text + line[b:]
    return line
