"""Placing a path in the robot's base frame, the fixed tool orientation, the workspace grid.

A placement puts the path's local origin at ``position`` (mm, base frame) and turns the path
about the vertical axis through that point by ``angle`` (radians, counter-clockwise from +x
seen from above). The tool orientation is fixed in the base frame (:data:`TOOL_DOWN`), so
turning the part moves only the points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from stiffmap.errors import InputError
from stiffmap.model.rotations import matrix_from_z_angle

__all__ = ["TOOL_DOWN", "Placement", "place_points", "tcp_poses", "workspace_grid"]

TOOL_DOWN = np.diag([1.0, -1.0, -1.0])
"""Tool orientation in the base frame, shape (3, 3): tool z along base -z, tool x along base +x."""
TOOL_DOWN.setflags(write=False)

_WHOLE_TOL = 1e-9
_MAX_CUBES = 10_000_000
"""Most cubes a workspace grid may have (the paper's has 45)."""
"""Relative slack when checking that a range is a whole number of cubes."""


def _finite(value: np.ndarray | float, name: str) -> np.ndarray:
    """``value`` as a float64 array, after checking every entry is finite."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("argument", name, f"expected numbers, got {value!r}") from None
    if not np.all(np.isfinite(array)):
        raise InputError("argument", name, "expected finite numbers, got NaN or inf")
    return array


def place_points(points: np.ndarray, position: np.ndarray, angle: np.ndarray | float) -> np.ndarray:
    """Base-frame points of a path placed at ``position`` and turned by ``angle``.

    ``p_base = Rz(angle) @ p_local + position``, batched over placements.

    Parameters
    ----------
    points : array_like, shape (N, 3)
        Points in the path's local frame (mm).
    position : array_like, shape (..., 3)
        Where the local origin goes in the base frame (mm).
    angle : array_like, shape (...)
        Turn about the vertical axis (radians, counter-clockwise from +x); broadcast with the
        leading shape of ``position``.

    Returns
    -------
    ndarray, shape (..., N, 3)
        Points in the base frame (mm), one set per placement.
    """
    pts = _finite(points, "points")
    pos = _finite(position, "position")
    ang = _finite(angle, "angle")
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise InputError("argument", "points", f"expected shape (N, 3), got {pts.shape}")
    if pos.ndim < 1 or pos.shape[-1] != 3:
        raise InputError("argument", "position", f"expected shape (..., 3), got {pos.shape}")
    try:
        batch = np.broadcast_shapes(pos.shape[:-1], ang.shape)
    except ValueError:
        raise InputError(
            "argument",
            "angle",
            f"shape {ang.shape} does not broadcast with position's {pos.shape[:-1]}",
        ) from None
    rot = matrix_from_z_angle(np.broadcast_to(ang, batch))
    return np.einsum("...ij,nj->...ni", rot, pts) + np.broadcast_to(pos, (*batch, 3))[..., None, :]


def tcp_poses(points_base: np.ndarray, rotation: np.ndarray = TOOL_DOWN) -> np.ndarray:
    """Homogeneous TCP poses at base-frame points with a fixed tool orientation.

    Parameters
    ----------
    points_base : array_like, shape (..., 3)
        TCP positions in the base frame (mm), e.g. (..., N, 3) from :func:`place_points`.
    rotation : array_like, shape (3, 3) or (..., 3, 3)
        Tool orientation in the base frame (a proper rotation), broadcast over the points;
        default :data:`TOOL_DOWN`.

    Returns
    -------
    ndarray, shape (..., 4, 4)
        ``T_world_tcp`` for every point.
    """
    pts = _finite(points_base, "points_base")
    rot = _finite(rotation, "rotation")
    if pts.ndim < 1 or pts.shape[-1] != 3:
        raise InputError("argument", "points_base", f"expected shape (..., 3), got {pts.shape}")
    if rot.ndim < 2 or rot.shape[-2:] != (3, 3):
        raise InputError("argument", "rotation", f"expected shape (..., 3, 3), got {rot.shape}")
    gram = np.einsum("...ki,...kj->...ij", rot, rot)
    if not (np.allclose(gram, np.eye(3), atol=1e-9) and np.all(np.linalg.det(rot) > 0.0)):
        raise InputError("argument", "rotation", "expected a rotation matrix (orthonormal, det +1)")
    try:
        batch = np.broadcast_shapes(pts.shape[:-1], rot.shape[:-2])
    except ValueError:
        raise InputError(
            "argument",
            "rotation",
            f"shape {rot.shape} does not broadcast with points_base {pts.shape}",
        ) from None
    poses = np.zeros((*batch, 4, 4))
    poses[..., :3, :3] = rot
    poses[..., :3, 3] = pts
    poses[..., 3, 3] = 1.0
    return poses


@dataclass(frozen=True, eq=False)
class Placement:
    """One placement of a path: local origin at ``position``, turned by ``angle``.

    Attributes
    ----------
    position : ndarray, shape (3,)
        Base-frame position of the path's local origin (mm), read-only.
    angle : float
        Turn about the vertical axis (radians, counter-clockwise from +x).
    """

    position: np.ndarray
    angle: float

    def __post_init__(self) -> None:
        position = _finite(self.position, "position").copy()
        if position.shape != (3,):
            raise InputError("argument", "position", f"expected shape (3,), got {position.shape}")
        position.setflags(write=False)
        object.__setattr__(self, "position", position)
        angle = _finite(self.angle, "angle")
        if angle.ndim != 0:
            raise InputError(
                "argument", "angle", f"expected one angle (rad), got shape {angle.shape}"
            )
        object.__setattr__(self, "angle", float(angle))

    @classmethod
    def from_degrees(cls, position: np.ndarray, angle_deg: float) -> Placement:
        """Placement with the angle given in degrees (as in study files)."""
        return cls(position, math.radians(float(_finite(angle_deg, "angle_deg"))))

    @property
    def T_base_path(self) -> np.ndarray:
        """Homogeneous transform from the path's local frame to the base frame, shape (4, 4)."""
        T = np.eye(4)
        T[:3, :3] = matrix_from_z_angle(np.asarray(self.angle))
        T[:3, 3] = self.position
        return T

    def place(self, points: np.ndarray) -> np.ndarray:
        """Base-frame points (N, 3) of local points (N, 3), mm; see :func:`place_points`."""
        return place_points(points, self.position, self.angle)


def _cube_centres(span: tuple[float, float], cube: float, name: str, source: str) -> np.ndarray:
    """Centres along one axis of the cubes that tile ``span`` exactly."""
    try:
        lo, hi = (float(v) for v in span)
    except (TypeError, ValueError):
        raise InputError(source, name, f"expected (low, high) in mm, got {span!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise InputError(source, name, f"expected finite low < high (mm), got {span!r}")
    count = (hi - lo) / cube
    if not count <= _MAX_CUBES:  # also an overflow to infinity
        raise InputError(
            source, name, f"expected at most {_MAX_CUBES} cubes of {cube:g} mm, got {count:.3g}"
        )
    whole = round(count)
    if whole < 1 or abs(count - whole) > _WHOLE_TOL * max(1.0, count):
        raise InputError(
            source,
            name,
            f"expected a length that is a whole number of {cube:g} mm cubes, "
            f"got {hi - lo:g} mm ({count:.4g} cubes)",
        )
    return lo + cube * (np.arange(whole) + 0.5)


def workspace_grid(
    x_range: tuple[float, float],
    y_range: tuple[float, float],
    z_range: tuple[float, float],
    cube: float,
    *,
    source: str = "argument",
) -> np.ndarray:
    """Centres of the test cubes that tile a box of the workspace.

    Row ``m`` is position index ``m + 1`` (indices count from 1); x varies fastest, then y,
    then z. The paper's grid (§7) is x -500 ... 500, y 1200 ... 1800, z 800 ... 1400 with
    200 mm cubes: 45 centres from (-400, 1300, 900) to (400, 1700, 1300). The paper prints the
    y range as "1200 to -1800"; only 1200 ... 1800 gives its 45 cubes.

    Parameters
    ----------
    x_range, y_range, z_range : (float, float)
        ``(low, high)`` of the box along each base axis (mm); each must be a whole number of
        cubes long.
    cube : float
        Cube edge (mm).
    source : str
        Name given in errors (e.g. the study file the grid came from).

    Returns
    -------
    ndarray, shape (M, 3)
        Cube centres in the base frame (mm).
    """
    if isinstance(cube, bool) or not isinstance(cube, int | float | np.integer | np.floating):
        raise InputError(source, "cube", f"expected a positive edge length (mm), got {cube!r}")
    if not (math.isfinite(cube) and cube > 0.0):
        raise InputError(source, "cube", f"expected a positive edge length (mm), got {cube!r}")
    xs, ys, zs = (
        _cube_centres(span, float(cube), name, source)
        for span, name in ((x_range, "x_range"), (y_range, "y_range"), (z_range, "z_range"))
    )
    if len(xs) * len(ys) * len(zs) > _MAX_CUBES:
        raise InputError(
            source,
            "cube",
            f"expected at most {_MAX_CUBES} cubes, got {len(xs)} x {len(ys)} x {len(zs)}",
        )
    z, y, x = np.meshgrid(zs, ys, xs, indexing="ij")
    return np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
