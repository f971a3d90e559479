"""Process loads that follow the path: a force in the moving path frame, or one per point.

Sign convention (as :mod:`stiffmap.reference.loads`): every load here is the wrench applied
*to the robot* at the TCP. A cutting or deposition resistance that pushes the tool back
against its motion is therefore a *negative* feed component.

The path frame at point ``i`` (:func:`path_frames`), columns in the robot's base frame:

``feed``
    Unit direction of the move arriving at the point (the first point of a run takes the
    move leaving it; repeated points take their neighbours').
``across``
    ``z_part × feed`` normalised: in the layer plane, to the left of the feed seen from above.
    Where the feed is vertical it is the part's +y axis.
``axis``
    The tool axis (the TCP frame's z) at the nominal pose.

A per-point load file (:func:`read_point_loads`) is a CSV with the header
``point, fx_N, fy_N, fz_N`` and optionally ``mx_Nmm, my_Nmm, mz_Nmm``, one row per path point
(numbered from 1, every point once, in any order), and the frame of its components either in
a ``frame`` column or in a first line ``# frame = NAME``: ``base`` (robot base), ``part`` (the
path's local frame, turning with the placement), ``path`` (feed, across, axis as above) or
``tool`` (the TCP frame).
"""

from __future__ import annotations

import csv
import itertools
import math
from dataclasses import dataclass
from os import PathLike

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stiffmap.errors import InputError
from stiffmap.limits import MAX_STREAM_BYTES, open_input
from stiffmap.paths.placement import Placement
from stiffmap.paths.pointcsv import text_lines
from stiffmap.paths.toolpath import Toolpath
from stiffmap.validate import DECIMAL_SYNTAX, decimal, display_name

__all__ = ["FRAMES", "PathLoad", "PointLoads", "feed_directions", "path_frames", "read_point_loads"]

FRAMES = ("base", "part", "path", "tool")
"""Frames a per-point load may be given in."""

_FORCE = ("fx_N", "fy_N", "fz_N")
_MOMENT = ("mx_Nmm", "my_Nmm", "mz_Nmm")
_HORIZONTAL_TOL = 1e-9


def _triple(value: ArrayLike, name: str, unit: str) -> tuple[float, float, float]:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("argument", name, f"expected three numbers ({unit})") from None
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise InputError("argument", name, f"expected three finite numbers ({unit})")
    return (float(arr[0]), float(arr[1]), float(arr[2]))


@dataclass(frozen=True)
class PathLoad:
    """A process wrench fixed in the moving path frame (module docstring).

    Attributes
    ----------
    force
        ``(feed, across, axis)`` components, N.
    moment
        ``(feed, across, axis)`` components, N·mm.
    """

    force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    moment: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "force", _triple(self.force, "force", "N"))
        object.__setattr__(self, "moment", _triple(self.moment, "moment", "N·mm"))

    def wrench(self, frames: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(N, 6)`` base-frame wrench at points whose path frames are ``frames (N, 3, 3)``."""
        force = frames @ np.asarray(self.force)
        moment = frames @ np.asarray(self.moment)
        return np.concatenate([force, moment], axis=-1)


@dataclass(frozen=True, eq=False)
class PointLoads:
    """One wrench per path point, in a named frame.

    Attributes
    ----------
    wrench
        ``(N, 6)`` force N and moment N·mm, row ``i`` for path point ``i`` (0-based).
    frame
        One of :data:`FRAMES`.
    source
        The file they came from.
    """

    wrench: NDArray[np.float64]
    frame: str
    source: str = "<array>"

    def __post_init__(self) -> None:
        w = np.array(self.wrench, dtype=np.float64)
        if w.ndim != 2 or w.shape[1] != 6 or not np.all(np.isfinite(w)):
            raise InputError(self.source, "wrench", "expected finite numbers of shape (N, 6)")
        if self.frame not in FRAMES:
            raise InputError(self.source, "frame", f"expected one of {', '.join(FRAMES)}")
        w.setflags(write=False)
        object.__setattr__(self, "wrench", w)

    def in_base(
        self,
        placement: Placement,
        frames: NDArray[np.float64],
        T_tcp: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """``(N, 6)`` the wrenches in the base frame, given the path frames ``(N, 3, 3)`` and the
        nominal TCP poses ``T_base_tcp (N, 4, 4)``."""
        if self.frame == "base":
            R = np.eye(3)
        elif self.frame == "part":
            R = placement.T_base_path[:3, :3]
        elif self.frame == "path":
            R = frames
        else:
            R = T_tcp[:, :3, :3]
        f = np.einsum("...ij,nj->ni", R, self.wrench[:, :3])
        m = np.einsum("...ij,nj->ni", R, self.wrench[:, 3:])
        return np.concatenate([f, m], axis=-1)


def feed_directions(toolpath: Toolpath) -> NDArray[np.float64]:
    """``(N, 3)`` unit feed direction at every point, in the path's local frame.

    The direction of the move arriving at each point; the first point of a run, and points
    repeated at the start of a run, take the first move of the run.
    """
    pts = toolpath.points
    n = len(pts)
    step = np.zeros((n, 3))
    step[1:] = np.diff(pts, axis=0)
    step[toolpath.run_starts] = 0.0
    moved = np.linalg.norm(step, axis=1) > 1e-9
    index = np.arange(n)
    run = np.searchsorted(toolpath.run_starts, index, side="right") - 1
    # The last move up to each point (forward fill within a run), else the first one after.
    last = np.maximum.accumulate(np.where(moved, index, -1))
    last = np.where(last >= toolpath.run_starts[run], last, -1)
    following = np.minimum.accumulate(np.where(moved, index, n)[::-1])[::-1]
    pick = np.where(last >= 0, last, following)
    if np.any(pick >= n):  # a run without a move cannot occur in a Toolpath built by its readers
        raise InputError(toolpath.source, None, "a feed run does not move")
    d = step[pick]
    return d / np.linalg.norm(d, axis=1)[:, None]


def path_frames(
    toolpath: Toolpath, placement: Placement, T_tcp: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``(N, 3, 3)`` path frames (columns feed, across, tool axis) in the base frame.

    Parameters
    ----------
    toolpath
        The path (local frame, mm).
    placement
        Where it is placed.
    T_tcp
        ``(N, 4, 4)`` nominal TCP poses ``T_base_tcp``; their z axes are the tool axes.
    """
    R = placement.T_base_path[:3, :3]
    feed = feed_directions(toolpath) @ R.T
    up = R[:, 2]
    across = np.cross(up, feed)
    norm = np.linalg.norm(across, axis=1)
    across = np.where(
        (norm > _HORIZONTAL_TOL)[:, None], across / np.maximum(norm, 1e-300)[:, None], R[:, 1]
    )
    return np.stack([feed, across, T_tcp[:, :3, 2]], axis=-1)


def _number(text: str, source: str, where: str, column: str) -> float:
    try:
        value = decimal(text)
    except ValueError:
        try:
            float(text)
        except ValueError:
            raise InputError(source, where, f"{column}: expected a number, got {text!r}") from None
        raise InputError(
            source, where, f"{column}: expected {DECIMAL_SYNTAX}, got {text!r}"
        ) from None
    if not math.isfinite(value):
        raise InputError(source, where, f"{column}: expected a finite number, got {text!r}")
    return value


def read_point_loads(path: str | PathLike[str], n_points: int) -> PointLoads:
    """Read a per-point load file (module docstring) for a path of ``n_points`` points.

    The file is read line by line within the G-code reader's caps (a regular file of at most
    :data:`~stiffmap.limits.MAX_STREAM_BYTES`, lines of at most 1 MiB, UTF-8 text): a bad line
    is refused when it is reached, the rest unread.

    Raises
    ------
    InputError
        Naming the file and the line: a missing column, a number that is not finite, a point
        outside 1..N or given twice, points left out, no frame or an unknown one.
    """
    source = display_name(path)
    with open_input(path, source, "point load CSV", MAX_STREAM_BYTES) as handle:
        lines = text_lines(handle, source, "point load CSV")
        head = next(lines, "")
        frame = None
        first = 0
        if head.lstrip().startswith("#"):
            key, _, value = head.lstrip("# ").partition("=")
            if key.strip() != "frame" or not value.strip():
                raise InputError(source, "line 1", "expected '# frame = base|part|path|tool'")
            frame = value.strip()
            first = 1
        else:
            lines = itertools.chain([head], lines)
        reader = csv.reader(lines, strict=True)
        try:
            wrench, frames = _read_rows(reader, first, frame, n_points, source)
        except csv.Error as exc:
            raise InputError(
                source, f"line {first + reader.line_num}", f"not a CSV line: {exc}"
            ) from None
    (name,) = frames
    if name not in FRAMES:
        raise InputError(source, "frame", f"expected one of {', '.join(FRAMES)}, got {name!r}")
    absent = np.flatnonzero(np.isnan(wrench[:, 0]))
    if len(absent):
        raise InputError(
            source, None, f"{len(absent)} of {n_points} path points have no row "
            f"(first: point {absent[0] + 1}); expected one row per point"
        )  # fmt: skip
    return PointLoads(wrench=wrench, frame=name, source=source)


def _read_rows(
    reader: csv.Reader, first: int, frame: str | None, n_points: int, source: str
) -> tuple[NDArray[np.float64], set[str]]:
    """The ``(n_points, 6)`` wrenches (NaN rows for points not given) and the set of frames
    named, from the header and rows of ``reader`` (file lines ``first + reader.line_num``)."""
    header = next(reader, None)
    while header is not None and not any(cell.strip() for cell in header):
        header = next(reader, None)
    if header is None:
        raise InputError(source, None, "no header: expected point, fx_N, fy_N, fz_N")
    header = [h.strip() for h in header]
    at = f"line {first + reader.line_num}"
    missing = [c for c in ("point", *_FORCE) if c not in header]
    if missing:
        raise InputError(source, at, f"missing column(s) {', '.join(missing)}")
    has_moment = [c in header for c in _MOMENT]
    if any(has_moment) and not all(has_moment):
        raise InputError(source, at, "give all of mx_Nmm, my_Nmm, mz_Nmm or none")
    if "frame" in header and frame is not None:
        raise InputError(source, at, "frame given in the header and a column")
    if frame is None and "frame" not in header:
        raise InputError(source, None, "no frame: add a 'frame' column or '# frame = NAME' first")
    col = {name: header.index(name) for name in header}
    names = _FORCE + (_MOMENT if all(has_moment) else ())
    wrench = np.full((n_points, 6), np.nan)
    frames: set[str] = set() if frame is None else {frame}
    for row in reader:
        where = f"line {first + reader.line_num}"
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != len(header):
            raise InputError(source, where, f"expected {len(header)} fields, got {len(row)}")
        point = _number(row[col["point"]], source, where, "point")
        if point != round(point) or not 1 <= point <= n_points:
            raise InputError(source, where, f"point: expected a whole number in 1..{n_points}")
        i = int(point) - 1
        if not np.isnan(wrench[i, 0]):
            raise InputError(source, where, f"point {i + 1} is given twice")
        values = [_number(row[col[c]], source, where, c) for c in names]
        wrench[i, : len(values)] = values
        wrench[i, len(values) :] = 0.0
        if "frame" in col:
            frames.add(row[col["frame"]].strip())
            if len(frames) > 1:
                raise InputError(
                    source, where, f"frame: expected one frame for every row, got "
                    f"{', '.join(sorted(frames))}"
                )  # fmt: skip
    return wrench, frames or {frame}
