"""Rotations and rigid transforms, named ``<to>_from_<from>``; every function is batched.

Conventions: rotation matrices ``(..., 3, 3)``, transforms ``(..., 4, 4)``, angles in radians.
ZYX Euler angles ``(a, b, c)`` give ``Rz(a) · Ry(b) · Rx(c)`` (a KUKA frame's A, B, C); URDF's
``rpy = (roll, pitch, yaw)`` gives ``Rz(yaw) · Ry(pitch) · Rx(roll)``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "is_rigid",
    "matrix_from_axis_angle",
    "matrix_from_rotvec",
    "matrix_from_rpy",
    "matrix_from_z_angle",
    "matrix_from_zyx",
    "rotvec_from_matrix",
    "rpy_from_matrix",
    "scipy_rotation",
    "transform_from_dh",
    "zyx_from_matrix",
]

GIMBAL_LOCK = 1e-12
"""Below this ``cos b`` (``hypot(r00, r10)``) :func:`zyx_from_matrix` treats a rotation as gimbal
locked."""


def matrix_from_zyx(angles: ArrayLike) -> NDArray[np.float64]:
    """Rotation ``Rz(a) · Ry(b) · Rx(c)`` from ZYX Euler angles ``(..., 3)`` in radians.

    These are the A, B, C angles of a KUKA frame. Returns ``(..., 3, 3)``.
    """
    a, b, c = np.moveaxis(np.asarray(angles, dtype=float), -1, 0)
    ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    rows = [
        [ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc],
        [sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc],
        [-sb, cb * sc, cb * cc],
    ]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def zyx_from_matrix(rotation: ArrayLike) -> NDArray[np.float64]:
    """ZYX Euler angles ``(..., 3)`` (radians) of rotations ``(..., 3, 3)``; inverse of
    :func:`matrix_from_zyx` with ``b`` in [−π/2, π/2]. At ``b = ±π/2`` (gimbal lock: only
    ``a ∓ c`` is defined) ``c`` is 0 and ``a`` carries the whole turn."""
    r = np.asarray(rotation, dtype=float)
    b = np.arcsin(np.clip(-r[..., 2, 0], -1.0, 1.0))
    locked = np.hypot(r[..., 0, 0], r[..., 1, 0]) < GIMBAL_LOCK
    a = np.where(
        locked,
        np.arctan2(-r[..., 0, 1], r[..., 1, 1]),
        np.arctan2(r[..., 1, 0], r[..., 0, 0]),
    )
    c = np.where(locked, 0.0, np.arctan2(r[..., 2, 1], r[..., 2, 2]))
    return np.stack([a, b, c], axis=-1)


def matrix_from_rpy(rpy: ArrayLike) -> NDArray[np.float64]:
    """URDF's rotation ``Rz(yaw) · Ry(pitch) · Rx(roll)`` of ``rpy = (roll, pitch, yaw)``
    ``(..., 3)``, radians. Returns ``(..., 3, 3)``."""
    return matrix_from_zyx(np.asarray(rpy, dtype=float)[..., ::-1])


def rpy_from_matrix(rotation: ArrayLike) -> NDArray[np.float64]:
    """``(roll, pitch, yaw)`` ``(..., 3)`` (radians) of rotations ``(..., 3, 3)``; inverse of
    :func:`matrix_from_rpy` with the pitch in [−π/2, π/2]."""
    return zyx_from_matrix(rotation)[..., ::-1]


def matrix_from_axis_angle(axis: ArrayLike, angle: ArrayLike) -> NDArray[np.float64]:
    """Rotation by ``angle (...)`` (radians) about the unit vector ``axis (3,)`` (Rodrigues'
    formula). Returns ``(..., 3, 3)``."""
    u = np.asarray(axis, dtype=float)
    t = np.asarray(angle, dtype=float)[..., None, None]
    skew = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    return np.eye(3) + np.sin(t) * skew + (1.0 - np.cos(t)) * (skew @ skew)


def matrix_from_z_angle(angle: ArrayLike) -> NDArray[np.float64]:
    """Rotations about z ``(..., 3, 3)`` by angles ``(...)`` in radians."""
    c, s = np.cos(angle), np.sin(angle)
    rot = np.zeros((*np.shape(angle), 3, 3))
    rot[..., 0, 0], rot[..., 0, 1] = c, -s
    rot[..., 1, 0], rot[..., 1, 1] = s, c
    rot[..., 2, 2] = 1.0
    return rot


def transform_from_dh(theta: ArrayLike, d: ArrayLike, a: ArrayLike, alpha: ArrayLike) -> NDArray:
    """Standard DH link transform ``Rz(θ) Tz(d) Tx(a) Rx(α)`` (the paper's eq. 11–16).

    Arguments broadcast together to a shape ``S``; returns ``S + (4, 4)``.
    """
    theta, d, a, alpha = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (theta, d, a, alpha))
    )
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    out = np.zeros((*theta.shape, 4, 4))
    out[..., 0, 0] = ct
    out[..., 0, 1] = -st * ca
    out[..., 0, 2] = st * sa
    out[..., 0, 3] = a * ct
    out[..., 1, 0] = st
    out[..., 1, 1] = ct * ca
    out[..., 1, 2] = -ct * sa
    out[..., 1, 3] = a * st
    out[..., 2, 1] = sa
    out[..., 2, 2] = ca
    out[..., 2, 3] = d
    out[..., 3, 3] = 1.0
    return out


def is_rigid(T: NDArray[np.float64], tol: float = 1e-9) -> bool:
    """True when ``T (4, 4)`` is a finite rigid transform: orthonormal rotation, det +1."""
    R = T[:3, :3]
    return bool(
        np.all(np.isfinite(T))
        and np.array_equal(T[3], [0.0, 0.0, 0.0, 1.0])
        and np.max(np.abs(R.T @ R - np.eye(3))) < tol
        and np.linalg.det(R) > 0
    )


def scipy_rotation() -> type:
    """SciPy's :class:`~scipy.spatial.transform.Rotation`, imported on first use: importing
    ``scipy.spatial`` takes about 0.2 s, and most commands never need it."""
    from scipy.spatial.transform import Rotation

    return Rotation


def rotvec_from_matrix(rotation: ArrayLike) -> NDArray[np.float64]:
    """Rotation vectors ``(..., 3)`` (rad) of rotations ``(..., 3, 3)``; rows with a non-finite
    entry give NaN."""
    R = np.asarray(rotation, dtype=float)
    flat = R.reshape(-1, 3, 3)
    out = np.full((len(flat), 3), np.nan)
    ok = np.all(np.isfinite(flat), axis=(1, 2))
    if ok.any():
        out[ok] = scipy_rotation().from_matrix(flat[ok]).as_rotvec()
    return out.reshape(*R.shape[:-2], 3)


def matrix_from_rotvec(rotvec: ArrayLike) -> NDArray[np.float64]:
    """Rotations ``(..., 3, 3)`` of rotation vectors ``(..., 3)`` (rad)."""
    v = np.asarray(rotvec, dtype=float)
    return scipy_rotation().from_rotvec(v.reshape(-1, 3)).as_matrix().reshape(*v.shape[:-1], 3, 3)
