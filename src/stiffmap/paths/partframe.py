"""The part frame of a file's path: where its origin is, how it is turned and scaled.

A G-code or CSV path comes in the file's own coordinates, whose zero is wherever the slicer
or the CAM system put it (for a printer, the bed's corner). A placement puts the path's
origin at a position and turns the path about z there, so the origin must be a point of the
part. :func:`part_frame` maps a path into its part frame::

    p_part = Rz(rotate) · scale · (p_file - origin)

``origin`` is ``"centre"`` (the default in study files: the centre of the feed path's xy
footprint, at its lowest feed point's z — the convention of
:func:`stiffmap.paths.toolpath.zigzag`, so a position means the same for every kind of path),
``"file"`` (the file's zero, for CAM files whose zero is chosen on the part) or an
``[x, y, z]`` point in file coordinates (mm).
:func:`describe` gives the lines printed at the start of a run: the path's extent in the part
frame, and a warning when the placements and the path obviously miss each other.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from stiffmap.errors import InputError
from stiffmap.paths.toolpath import MAX_COORDINATE_MM, Toolpath

__all__ = ["ORIGINS", "PartExtent", "describe", "file_from_part", "part_frame"]

ORIGINS = ("centre", "file")
"""Named origins; an ``[x, y, z]`` point is the third form."""


@dataclass(frozen=True)
class PartExtent:
    """Where a path lies in its part frame.

    Attributes
    ----------
    low, high : ndarray, shape (3,)
        Corners of the feed points' bounding box in the part frame (mm).
    origin_file : ndarray, shape (3,)
        The part frame's origin in the file's coordinates (mm).
    rotate_deg, scale : float
        The turn about z (degrees) and the scale applied after moving the origin.
    """

    low: np.ndarray
    high: np.ndarray
    origin_file: np.ndarray
    rotate_deg: float
    scale: float


def part_frame(
    path: Toolpath,
    origin: str | Sequence[float] = "centre",
    rotate_deg: float = 0.0,
    scale: float = 1.0,
    *,
    source: str = "argument",
) -> tuple[Toolpath, PartExtent]:
    """``path`` in its part frame, ``Rz(rotate_deg) · scale · (p - origin)``, and its extent.

    Parameters
    ----------
    path : Toolpath
        A path in file coordinates (mm).
    origin : {"centre", "file"} or sequence of 3 floats
        The part frame's origin: the centre of the feed points' xy bounding box at their
        lowest z, the file's zero, or a point in file coordinates (mm).
    rotate_deg : float
        Turn about the part frame's z axis, degrees, counter-clockwise.
    scale : float
        Positive factor (25.4 turns a path written in inches into mm).
    source : str
        Named in errors (e.g. the study file and its table).

    Returns
    -------
    Toolpath
        Points, travel, turning directions and tool axes in the part frame; the same runs and
        turning points (a turn and a uniform scale keep every angle).
    PartExtent
        The feed points' bounding box in the part frame and the transform's parameters.

    Raises
    ------
    InputError
        An unknown origin name, an origin that is not three finite numbers, a rotation that is
        not finite, a scale that is not a positive finite number, or a scaled path beyond
        ±1e9 mm.
    """
    points = path.points
    if isinstance(origin, str):
        if origin not in ORIGINS:
            raise InputError(
                source, "origin", f"expected one of {list(ORIGINS)} or [x, y, z], got {origin!r}"
            )
        if origin == "file":
            at = np.zeros(3)
        else:
            low, high = points.min(axis=0), points.max(axis=0)
            at = np.array([(low[0] + high[0]) / 2, (low[1] + high[1]) / 2, low[2]])
    else:
        at = _finite(origin, "origin", source, "[x, y, z] in mm")
        if at.shape != (3,):
            raise InputError(source, "origin", f"expected [x, y, z] in mm, got {origin!r}")
    turn = float(_finite(rotate_deg, "rotate", source, "degrees"))
    factor = float(_finite(scale, "scale", source, "a positive number"))
    if not factor > 0.0:
        raise InputError(source, "scale", f"expected a positive number, got {scale!r}")
    c, s = math.cos(math.radians(turn)), math.sin(math.radians(turn))
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def place(p: np.ndarray) -> np.ndarray:
        return ((p - at) * factor) @ R.T

    moved = place(points)
    travel = place(path.travel)
    if np.any(np.abs(moved) > MAX_COORDINATE_MM) or np.any(np.abs(travel) > MAX_COORDINATE_MM):
        raise InputError(source, "scale", "expected the part within ±1e9 mm after scaling")
    framed = Toolpath(
        points=moved,
        run_starts=path.run_starts,
        turning_index=path.turning_index,
        direction_before=path.direction_before @ R.T,
        direction_after=path.direction_after @ R.T,
        travel=travel,
        tool_axis=None if path.tool_axis is None else path.tool_axis @ R.T,
        source=path.source,
        lines=path.lines,
    )
    extent = PartExtent(moved.min(axis=0), moved.max(axis=0), at, turn, factor)
    return framed, extent


def file_from_part(points: np.ndarray, extent: PartExtent) -> np.ndarray:
    """Points ``(..., 3)`` of the part frame (mm) in the file's coordinates (mm): the inverse
    of :func:`part_frame`, ``p_file = Rz(rotate)ᵀ · p_part / scale + origin``."""
    c, s = math.cos(math.radians(extent.rotate_deg)), math.sin(math.radians(extent.rotate_deg))
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return (np.asarray(points, dtype=np.float64) @ R) / extent.scale + extent.origin_file


def _finite(value: object, name: str, source: str, expected: str) -> np.ndarray:
    """``value`` as a float array after checking it holds finite numbers only."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(source, name, f"expected {expected}, got {value!r}") from None
    if isinstance(value, bool) or not np.all(np.isfinite(array)):
        raise InputError(source, name, f"expected {expected}, got {value!r}")
    return array


def describe(
    name: str,
    extent: PartExtent,
    positions: np.ndarray,
    angles_deg: np.ndarray,
    cube: float | None = None,
) -> list[str]:
    """Lines to print before a run: the path's extent, and warnings when it misses.

    The placement region is the box of ``positions (P, 3)`` (mm, base frame), grown by half
    the ``cube`` edge for a grid. A warning says when, at every position and angle
    (``angles_deg (A,)``), the box of the placed path lies wholly outside that region — the
    placements then test a part somewhere else — and when the origin lies outside the path's
    box by more than the path's own size (a printer file's zero is the bed's corner).
    """
    low, high = extent.low, extent.high
    size = high - low
    lines = [
        f"{name}: path extent in the part frame x [{low[0]:.6g}, {high[0]:.6g}] "
        f"y [{low[1]:.6g}, {high[1]:.6g}] z [{low[2]:.6g}, {high[2]:.6g}] mm "
        f"(origin at file ({', '.join(f'{v:.6g}' for v in extent.origin_file)}) mm, "
        f"rotate {extent.rotate_deg:g} deg, scale {extent.scale:g})"
    ]
    gap = np.maximum(np.maximum(low, -high), 0.0)  # how far the origin is outside the box
    if np.linalg.norm(gap) > max(float(np.max(size)), 1.0):
        lines.append(
            f"{name}: warning: the origin lies {np.linalg.norm(gap):.6g} mm outside the path "
            '(placements put the origin, not the part, at each position; origin = "centre" '
            "puts it on the part)"
        )
    half = 0.0 if cube is None else cube / 2.0
    region_low = positions.min(axis=0) - half
    region_high = positions.max(axis=0) + half
    corners = np.array([[x, y] for x in (low[0], high[0]) for y in (low[1], high[1])])
    theta = np.radians(np.asarray(angles_deg, dtype=np.float64))
    c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
    xs = c * corners[:, 0] - s * corners[:, 1]  # (A, 4) turned corners
    ys = s * corners[:, 0] + c * corners[:, 1]
    box_low = np.stack([xs.min(1), ys.min(1), np.full(len(theta), low[2])], axis=1)  # (A, 3)
    box_high = np.stack([xs.max(1), ys.max(1), np.full(len(theta), high[2])], axis=1)
    placed_low = positions[:, None, :] + box_low[None]  # (P, A, 3)
    placed_high = positions[:, None, :] + box_high[None]
    overlaps = np.all((placed_low <= region_high) & (placed_high >= region_low), axis=2)
    if not np.any(overlaps):
        lines.append(
            f"{name}: warning: at every position and angle the placed path lies outside the "
            f"placement region x [{region_low[0]:.6g}, {region_high[0]:.6g}] "
            f"y [{region_low[1]:.6g}, {region_high[1]:.6g}] "
            f"z [{region_low[2]:.6g}, {region_high[2]:.6g}] mm"
        )
    return lines
