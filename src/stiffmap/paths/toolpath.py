"""Toolpaths: the feed polyline, its continuous runs and its turning points.

A :class:`Toolpath` holds the feed moves of a path as one polyline of points (mm) split into
continuous runs, and the turning points where the stiffness index is evaluated: the first and
last point of every run and every vertex where the feed direction turns by more than a
threshold angle. :func:`zigzag` builds the paper's deposition path (Wang et al., §6–7) and
:func:`turning_points` finds the turning points of any polyline.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from stiffmap.errors import InputError

__all__ = ["DEFAULT_THRESHOLD_DEG", "MAX_COORDINATE_MM", "Toolpath", "turning_points", "zigzag"]

DEFAULT_THRESHOLD_DEG = 30.0
"""Default turning threshold (degrees): a larger change of feed direction makes a turning point."""

MAX_COORDINATE_MM = 1e9
"""Largest magnitude of a path coordinate (1000 km): beyond it differences and squares of
coordinates lose their meaning or overflow, and no robot reaches there."""

_MAX_ZIGZAG_POINTS = 10_000_000
"""Most points :func:`zigzag` makes (the paper's large path has 5,800)."""

DUPLICATE_TOL = 1e-9
"""Two consecutive points closer than this (mm) count as one vertex when taking directions."""

_CHUNK = 1 << 13
"""Points handled at a time when looking for turning points, to bound temporary memory."""

_PASS_TOL = 1e-9
"""Slack (in passes) so that floating point does not lose the last pass of a zigzag layer."""


def _frozen(value: Any, dtype: type, shape: tuple[int | None, ...], name: str) -> np.ndarray:
    """Read-only view of ``value`` as ``dtype`` after checking its shape (``None`` = any)."""
    array = np.asarray(value, dtype=dtype).view()
    if array.ndim != len(shape) or any(
        want is not None and got != want for got, want in zip(array.shape, shape, strict=True)
    ):
        expected = ", ".join("N" if want is None else str(want) for want in shape)
        raise InputError("argument", name, f"expected shape ({expected}), got {array.shape}")
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Toolpath:
    """A toolpath: the feed polyline in continuous runs and its turning points.

    Arrays are stored as read-only views. Build one with :meth:`from_polyline`, :func:`zigzag`
    or a reader in :mod:`stiffmap.paths`; the constructor itself only checks shapes.

    Attributes
    ----------
    points : ndarray, shape (N, 3)
        Feed-move polyline in the path's local frame (mm), all runs one after another.
    run_starts : ndarray, shape (R,)
        Index into ``points`` where each continuous feed run begins; ``run_starts[0] == 0``.
        Run ``r`` is ``points[run_starts[r]:run_starts[r + 1]]`` (the last one ends at N).
    turning_index : ndarray, shape (K,)
        Index into ``points`` of each turning point, increasing.
    direction_before, direction_after : ndarray, shape (K, 3)
        Unit feed direction arriving at and leaving each turning point. At the first point of
        a run the direction before is the direction after; at the last point of a run the
        direction after is the direction before.
    travel : ndarray, shape (M, 3)
        End points of travel (G0) moves (mm), in file order; M may be 0.
    tool_axis : ndarray, shape (N, 3) or None
        Unit tool axis at each point when the source gives one (points CSV), else None.
    lines : ndarray, shape (N,) or None
        For a path read from G-code, the file line (from 1) of the move that ends at each
        point (an arc's chord points carry the arc's line; 0: the start position before any
        move), else None.
    source : str
        Where the path came from (a file path or a description).
    turning_points : ndarray, shape (K, 3)
        ``points[turning_index]`` (derived, not a constructor argument).
    """

    points: np.ndarray
    run_starts: np.ndarray
    turning_index: np.ndarray
    direction_before: np.ndarray
    direction_after: np.ndarray
    travel: np.ndarray = field(default_factory=lambda: np.empty((0, 3)))
    tool_axis: np.ndarray | None = None
    source: str = "<array>"
    lines: np.ndarray | None = None
    turning_points: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        def put(name: str, value: np.ndarray) -> None:
            object.__setattr__(self, name, value)

        points = _frozen(self.points, np.float64, (None, 3), "points")
        n_turn = len(np.asarray(self.turning_index))
        put("points", points)
        put("run_starts", _frozen(self.run_starts, np.int64, (None,), "run_starts"))
        put("turning_index", _frozen(self.turning_index, np.int64, (None,), "turning_index"))
        for name in ("direction_before", "direction_after"):
            put(name, _frozen(getattr(self, name), np.float64, (n_turn, 3), name))
        put("travel", _frozen(self.travel, np.float64, (None, 3), "travel"))
        if self.tool_axis is not None:
            put("tool_axis", _frozen(self.tool_axis, np.float64, (len(points), 3), "tool_axis"))
        if self.lines is not None:
            put("lines", _frozen(self.lines, np.int64, (len(points),), "lines"))
        turning = points[self.turning_index]
        turning.setflags(write=False)
        put("turning_points", turning)

    @property
    def n_turning(self) -> int:
        """Number of turning points K."""
        return len(self.turning_index)

    @property
    def n_runs(self) -> int:
        """Number of continuous feed runs R."""
        return len(self.run_starts)

    @classmethod
    def from_polyline(
        cls,
        points: np.ndarray,
        *,
        run_starts: np.ndarray | None = None,
        threshold_deg: float = DEFAULT_THRESHOLD_DEG,
        travel: np.ndarray | None = None,
        tool_axis: np.ndarray | None = None,
        source: str = "<array>",
    ) -> Toolpath:
        """Toolpath of a polyline split into runs, with turning points found by angle.

        Parameters
        ----------
        points : array_like, shape (N, 3)
            Feed polyline (mm), copied.
        run_starts : array_like, shape (R,), optional
            Increasing indices where runs begin, the first 0; default one run.
        threshold_deg : float
            Turning threshold (degrees), see :func:`turning_points`.
        travel : array_like, shape (M, 3), optional
            Travel-move end points (mm).
        tool_axis : array_like, shape (N, 3), optional
            Unit tool axis per point.
        source : str
            Where the points came from; named in errors.
        """
        pts = np.array(points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise InputError(source, "points", f"expected shape (N, 3), got {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise InputError(source, "points", "expected finite coordinates, got NaN or inf")
        if np.any(np.abs(pts) > MAX_COORDINATE_MM):
            raise InputError(source, "points", "expected coordinates within ±1e9 mm")
        starts = np.zeros(1, np.int64) if run_starts is None else np.array(run_starts, np.int64)
        if (
            starts.ndim != 1
            or len(starts) == 0
            or starts[0] != 0
            or np.any(np.diff(starts) <= 0)
            or starts[-1] >= len(pts)
        ):
            raise InputError(
                source, "run_starts", "expected increasing point indices starting at 0"
            )
        index, before, after = find_turning(pts, starts, threshold_rad(threshold_deg), source)
        return cls(
            points=pts,
            run_starts=starts,
            turning_index=index,
            direction_before=before,
            direction_after=after,
            travel=np.empty((0, 3)) if travel is None else np.array(travel, np.float64),
            tool_axis=None if tool_axis is None else np.array(tool_axis, np.float64),
            source=source,
        )


def threshold_rad(threshold_deg: float) -> float:
    """Turning threshold in radians, after checking it lies in [0, 180) degrees."""
    value = check_number("threshold_deg", threshold_deg, "argument", unit="degrees", positive=False)
    if not 0.0 <= value < 180.0:
        raise InputError(
            "argument", "threshold_deg", f"expected degrees in [0, 180), got {threshold_deg!r}"
        )
    return math.radians(value)


def turning_points(
    points: np.ndarray, threshold_deg: float = DEFAULT_THRESHOLD_DEG
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Turning points of one polyline.

    The turning points are the first and the last point and every vertex where the feed
    direction changes by more than ``threshold_deg``. Consecutive duplicate points (closer than
    1e-9 mm) are one vertex, reported at its first index; collinear interior points are not
    turning points. The first point has no direction before it and the last none after it:
    both take the single direction they have, so every direction is a unit vector.

    Parameters
    ----------
    points : array_like, shape (N, 3)
        Polyline vertices (mm); at least two must differ.
    threshold_deg : float
        Turning threshold in degrees, in [0, 180).

    Returns
    -------
    index : ndarray, shape (K,)
        Indices into ``points`` of the turning points, increasing.
    direction_before, direction_after : ndarray, shape (K, 3)
        Unit feed directions arriving at and leaving each turning point.
    """
    path = Toolpath.from_polyline(points, threshold_deg=threshold_deg, source="argument")
    return (
        np.array(path.turning_index),
        np.array(path.direction_before),
        np.array(path.direction_after),
    )


def find_turning(
    points: np.ndarray, run_starts: np.ndarray, threshold: float, source: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Turning points of every run (threshold in radians), in bounded temporary memory.

    Vertices (first index of each group of duplicates) are found a chunk at a time; each is
    judged once the next vertex is known, so only a chunk and two carried vertices are held.
    """
    n = len(points)
    found: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    carry = np.empty(0, np.int64)  # [context vertex (already judged),] pending vertex
    carry_start = np.empty(0, bool)
    n_context = 0
    for a in range(0, n, _CHUNK):
        b = min(a + _CHUNK, n)
        is_start = np.zeros(b - a, bool)
        lo, hi = np.searchsorted(run_starts, [a, b])
        is_start[run_starts[lo:hi] - a] = True
        step = np.diff(points[max(a - 1, 0) : b], axis=0)
        moved = np.einsum("ij,ij->i", step, step) > DUPLICATE_TOL**2
        new = is_start.copy()
        new[b - a - len(moved) :] |= moved
        local = np.flatnonzero(new)
        window = np.concatenate([carry, a + local])
        window_start = np.concatenate([carry_start, is_start[local]])
        if len(window) - n_context >= 2:
            found.append(
                _judge(points, window, window_start, n_context, len(window) - 1, threshold, source)
            )
            window, window_start, n_context = window[-2:], window_start[-2:], 1
        carry, carry_start = window, window_start
    found.append(_judge(points, carry, carry_start, n_context, len(carry), threshold, source))
    # Joined piece by piece, each freed once copied: the result's pages are touched only as
    # they are filled, so the pieces and the result are not held twice over.
    total = sum(len(part[0]) for part in found)
    index, before, after = np.empty(total, np.int64), np.empty((total, 3)), np.empty((total, 3))
    found.reverse()
    at = 0
    while found:
        i, b, a = found.pop()
        index[at : at + len(i)], before[at : at + len(i)], after[at : at + len(i)] = i, b, a
        at += len(i)
    return index, before, after


def _judge(
    points: np.ndarray,
    vertex: np.ndarray,
    starts_run: np.ndarray,
    first: int,
    stop: int,
    threshold: float,
    source: str,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Turning points among ``vertex[first:stop]``, whose neighbours are in ``vertex``.

    ``vertex`` (V,) are consecutive distinct-vertex indices and ``starts_run`` (V,) whether each
    begins a run; the segment from vertex j to j + 1 exists when j + 1 does not begin a run.
    """
    inside = ~starts_run[1:]
    has_before = np.concatenate([[False], inside])[first:stop]
    has_after = np.concatenate([inside, [False]])[first:stop]
    if np.any(~has_before & ~has_after):
        raise InputError(source, None, "a feed run does not move: it needs two distinct points")
    seg = np.diff(points[vertex], axis=0)
    length = np.where(inside, np.linalg.norm(seg, axis=1), 1.0)  # 1: segment between runs
    unit = seg / length[:, None]
    before = np.concatenate([unit[:1], unit])[first:stop]
    after = np.concatenate([unit, unit[-1:]])[first:stop]
    before = np.where(has_before[:, None], before, after)
    after = np.where(has_after[:, None], after, before)
    cos = np.einsum("ij,ij->i", before, after)
    sin = np.linalg.norm(np.cross(before, after), axis=1)
    turn = ~has_before | ~has_after | (np.arctan2(sin, cos) > threshold)
    return vertex[first:stop][turn], before[turn], after[turn]


def check_number(
    name: str, value: Any, source: str, *, unit: str = "mm", positive: bool = True
) -> float:
    """``value`` as a float after checking it is a finite number (and positive if asked)."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InputError(source, name, f"expected a number ({unit}), got {value!r}")
    number = float(value)
    if not math.isfinite(number) or (positive and number <= 0.0):
        kind = "a positive finite number" if positive else "a finite number"
        raise InputError(source, name, f"expected {kind} ({unit}), got {value!r}")
    return number


def zigzag(
    length: float,
    width: float,
    height: float,
    layer: float,
    track_width: float,
    overlap: float,
    *,
    source: str = "argument",
) -> Toolpath:
    """The paper's zigzag (serpentine) deposition path.

    Passes run along local x over ``length``, spaced ``s = track_width * (1 - overlap)`` at
    y = 0, s, 2s, ... while y <= width (with a 1e-9 pass slack for rounding). There are
    ``n = round(height / layer)`` layers (halves rounded up) at z = 0, layer, ...,
    (n - 1) * layer. Each pass runs opposite to the one before; each layer starts where the
    previous one ended and takes its passes in reverse order, so there are no travel moves.
    The local origin is the centre of the nominal ``length x width`` footprint at the first
    layer's height. Every pass end point is a turning point (2 * passes * layers of them).

    Parameters
    ----------
    length, width, height : float
        Nominal part size (mm).
    layer : float
        Layer thickness (mm).
    track_width : float
        Deposited track width (mm).
    overlap : float
        Overlap of neighbouring tracks, a fraction in [0, 1).
    source : str
        Name given in errors (e.g. the study file the parameters came from).

    Returns
    -------
    Toolpath
        One run of ``2 * passes * layers`` points, all of them turning points.

    Examples
    --------
    A 100 x 20 mm part of two 1 mm layers, 10 mm tracks without overlap: passes at y = 0, 10
    and 20 mm, so 2 * 3 * 2 turning points, centred on the footprint:

    >>> path = zigzag(100.0, 20.0, 2.0, 1.0, 10.0, 0.0)
    >>> len(path.turning_index)
    12
    >>> path.points[0].tolist(), path.points[-1].tolist()
    ([-50.0, -10.0, 0.0], [-50.0, -10.0, 1.0])
    """
    length = check_number("length", length, source)
    width = check_number("width", width, source)
    height = check_number("height", height, source)
    layer = check_number("layer", layer, source)
    track_width = check_number("track_width", track_width, source)
    overlap = check_number("overlap", overlap, source, unit="fraction", positive=False)
    if not 0.0 <= overlap < 1.0:
        raise InputError(source, "overlap", f"expected a fraction in [0, 1), got {overlap!r}")
    for name, value in (("length", length), ("width", width), ("height", height)):
        if value > MAX_COORDINATE_MM:
            raise InputError(source, name, f"expected at most 1e9 mm, got {value:g} mm")
    spacing = track_width * (1.0 - overlap)
    passes = width / spacing + _PASS_TOL if spacing > 0.0 else math.inf
    layers = height / layer + 0.5
    n_pass_f = math.floor(passes) + 1.0 if math.isfinite(passes) else math.inf
    size = 2.0 * n_pass_f * max(math.floor(layers), 1)  # the number of points
    if not size <= _MAX_ZIGZAG_POINTS:
        raise InputError(
            source,
            "track_width",
            f"expected a zigzag of at most {_MAX_ZIGZAG_POINTS} points, got about {size:.3g} "
            "(2 x passes x layers, from width, track_width, overlap, height and layer)",
        )
    n_pass = math.floor(passes) + 1
    n_layer = math.floor(layers)
    if n_layer < 1:
        raise InputError(
            source, "height", f"expected at least half a layer ({layer / 2} mm), got {height} mm"
        )

    g = np.arange(n_pass * n_layer)  # global pass counter
    lay, i = np.divmod(g, n_pass)
    row = np.where(lay % 2 == 0, i, n_pass - 1 - i)
    x_start = np.where(g % 2 == 0, 0.0, length)
    points = np.empty((2 * len(g), 3))
    points[0::2, 0] = x_start
    points[1::2, 0] = length - x_start
    points[:, 1] = np.repeat(row * spacing, 2)
    points[:, 2] = np.repeat(lay * layer, 2)
    points -= [length / 2.0, width / 2.0, 0.0]

    unit = np.diff(points, axis=0)
    unit /= np.linalg.norm(unit, axis=1, keepdims=True)
    return Toolpath(
        points=points,
        run_starts=np.zeros(1, np.int64),
        turning_index=np.arange(len(points)),
        direction_before=np.concatenate([unit[:1], unit]),
        direction_after=np.concatenate([unit, unit[-1:]]),
        source=(
            f"zigzag {length:g} x {width:g} x {height:g} mm, layer {layer:g} mm, "
            f"track {track_width:g} mm, overlap {overlap:g}"
        ),
    )
