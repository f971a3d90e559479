"""Closed-form IK of offset-wrist arms: axes 2, 3, 4 parallel and a non-spherical wrist.

This is the geometry of the Universal Robots arms (UR3/5/10/16 and their e-Series) and of the
many cobots built the same way. In standard DH rows it reads ``α1 = ±90°``, ``α2 = α3 = 0``,
``α4 = ±90°``, ``α5 = ±90°`` and ``a5 = 0`` (``a2``, ``a3`` non-zero); every other ``d``,
``a1``, ``a4``, ``a6`` and ``α6`` may take any value. The solution works on the DH rows
directly (the test is :func:`stiffmap.model.offset_wrist.offset_wrist_geometry`, exact to
``1e-12``), in DH frame 0:

1. ``T' = T06 · Rx(α6)⁻¹ · Tx(a6)⁻¹ = T05 · Rz(θ6) · Tz(d6)``; the point ``o5 = p' − d6 z'``,
   where axes 5 and 6 cross, lies at the lateral offset ``b = d2 + d3 + d4`` along axis 2
   (``o5 · z1 = b``): two shoulder solutions ``θ1``, as for an ortho-parallel arm.
2. ``z1`` seen in the frame of ``T'`` gives ``cos θ5 = −sin α4 sin α5 (z1 · z')`` (two wrist
   solutions ``±θ5``) and ``θ6`` (the rotation taking ``z1`` into frame 5's x–z plane).
3. With ``θ1, θ5, θ6`` known, the rest is planar: the angle ``θ2 + θ3 + θ4`` of ``x4`` in
   frame 1 and a two-link problem from axis 2 to axis 4 (two elbow solutions).

Branches use the names of :data:`stiffmap.reference.ik.BRANCHES` with this family's geometry:

* shoulder ``front`` / ``back``: seen from above, the arm's plane (normal to axis 2) lies on
  the near / far side of axis 1 towards ``o5`` (the radial part of ``o5`` along ``x1`` is
  ``+ρ`` / ``−ρ``), the same rule as the ortho-parallel family with ``o5`` for the wrist centre;
* elbow ``up`` / ``down``: joint 3's axis lies above / below the line from joint 2's axis to
  joint 4's axis, in the arm's plane;
* wrist ``noflip`` / ``flip``: ``sin θ5 ≥ 0`` / ``< 0`` (DH angle of joint 5).

Singularities (status SINGULAR, each an exact solution): shoulder when ``o5`` is within
``shoulder_tol`` mm of the plane through axis 1 parallel to axis 2 (``ρ ≈ 0``: the two
shoulders meet); elbow when ``|sin θ3| < elbow_tol`` (stretched or folded arm); wrist when
``|sin θ5| < wrist_tol`` (axis 6 parallel to axes 2–4; ``θ6`` is then set to 0).

Lengths in mm, angles in radians.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from stiffmap.status import Status

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from stiffmap.model.offset_wrist import OffsetWristGeometry

__all__ = ["offset_wrist_angles"]


def offset_wrist_angles(
    g: OffsetWristGeometry,
    T06: NDArray,
    *,
    shoulder_tol: float,
    elbow_tol: float,
    wrist_tol: float,
) -> tuple[NDArray, NDArray]:
    """All eight solutions of flange poses ``T06 (..., 4, 4)`` in DH frame 0 (valid rigid
    transforms, mm).

    Returns the DH angles ``θ (..., 8, 6)`` (radians, not wrapped, ``theta_offset`` not taken
    off) in the order of :data:`stiffmap.reference.ik.BRANCHES`, and the geometric status
    ``(..., 8)`` (OK, SINGULAR or UNREACHABLE); tolerances as in the module docstring.
    """
    Tp = T06 @ np.asarray(g.c6)
    R, p = Tp[..., :3, :3], Tp[..., :3, 3]
    o5 = p - g.d6 * R[..., :, 2]
    px, py = o5[..., 0], o5[..., 1]

    # Joint 1: o5 · z1 = b with z1 = s1 (sin θ1, −cos θ1, 0).
    rho2 = px * px + py * py - g.b * g.b
    unreach = rho2 < -1e-12
    rho = np.sqrt(np.maximum(rho2, 0.0))
    shoulder_sing = rho < shoulder_tol
    phi = np.arctan2(py, px)
    beta = np.arctan2(g.s1 * g.b, rho)
    th1 = np.stack([phi + beta, phi + np.pi - beta], axis=-1)  # (..., 2): front, back
    c1, s1 = np.cos(th1), np.sin(th1)
    z1 = g.s1 * np.stack([s1, -c1, np.zeros_like(c1)], axis=-1)  # (..., 2, 3)
    x1 = np.stack([c1, s1, np.zeros_like(c1)], axis=-1)

    # Joints 5, 6: u = z1 in the frame of T'.
    u = np.einsum("...ji,...sj->...si", R, z1)  # (..., 2, 3)
    h = np.hypot(u[..., 0], u[..., 1])  # |sin θ5|
    c5 = -g.s4 * g.s5 * u[..., 2]
    wrist_sing = h < wrist_tol
    sgn5 = np.array([1.0, -1.0])  # noflip, flip: sign of sin θ5
    th5 = np.arctan2(sgn5 * h[..., None], c5[..., None])  # (..., 2 shoulders, 2 wrists)
    k = g.s4 * sgn5  # sign of sin α4 sin θ5
    th6 = np.where(
        wrist_sing[..., None], 0.0, np.arctan2(-u[..., 1, None] * k, u[..., 0, None] * k)
    )

    # Joints 2-4: x4 and o4 in frame 1, then the two-link problem from axis 2 to axis 4.
    c5s, s5s, c6s, s6s = np.cos(th5), np.sin(th5), np.cos(th6), np.sin(th6)
    xp, yp, zp = (R[..., None, None, :, c] for c in range(3))  # (..., 1, 1, 3)
    x5 = c6s[..., None] * xp - s6s[..., None] * yp
    y5 = s6s[..., None] * xp + c6s[..., None] * yp
    x4 = c5s[..., None] * x5 + g.s5 * s5s[..., None] * zp
    z4 = g.s5 * y5
    o4 = o5[..., None, None, :] - g.d5 * z4
    xa = x1[..., :, None, :]
    ya = np.broadcast_to(np.array([0.0, 0.0, g.s1]), xa.shape)
    th234 = np.arctan2(np.sum(x4 * ya, axis=-1), np.sum(x4 * xa, axis=-1))
    X4 = np.sum(o4 * xa, axis=-1) - g.a1
    Y4 = g.s1 * (o4[..., 2] - g.d1)
    X = X4 - g.a4 * np.cos(th234)
    Y = Y4 - g.a4 * np.sin(th234)
    D = (X * X + Y * Y - g.a2**2 - g.a3**2) / (2.0 * g.a2 * g.a3)
    unreach_el = np.abs(D) > 1.0 + 1e-12
    Dc = np.clip(D, -1.0, 1.0)
    elbow_sing = np.sqrt(1.0 - Dc * Dc) < elbow_tol
    gam = np.arccos(Dc)
    ayx = np.arctan2(Y, X)
    th2p = ayx - np.arctan2(g.a3 * np.sin(gam), g.a2 + g.a3 * np.cos(gam))
    th2m = ayx - np.arctan2(-g.a3 * np.sin(gam), g.a2 + g.a3 * np.cos(gam))
    # Elbow point E = a2 (cos θ2, sin θ2); "up" when E is above the axis-2-to-axis-4 line.
    side = np.where(g.s1 * X >= 0, 1.0, -1.0)
    up_plus = side * (-Y * np.cos(th2p) + X * np.sin(th2p)) * g.a2 >= 0
    th2 = np.stack([np.where(up_plus, th2p, th2m), np.where(up_plus, th2m, th2p)], axis=-1)
    gam_up = np.where(up_plus, gam, -gam)
    th3 = np.stack([gam_up, -gam_up], axis=-1)  # (..., 2 shoulders, 2 wrists, 2 elbows)
    th4 = th234[..., None] - th2 - th3

    shape = th2.shape
    cols = [
        np.broadcast_to(th1[..., :, None, None], shape),
        th2,
        th3,
        th4,
        np.broadcast_to(th5[..., None], shape),
        np.broadcast_to(th6[..., None], shape),
    ]
    # Axes (shoulder, wrist, elbow) → the branch order (shoulder, elbow, wrist).
    theta = np.swapaxes(np.stack(cols, axis=-1), -3, -2).reshape(*shape[:-3], 8, 6)

    status = np.full(shape, Status.OK, dtype=np.int8)
    sing = (
        shoulder_sing[..., None, None, None] | wrist_sing[..., None, None] | elbow_sing[..., None]
    )
    status[np.broadcast_to(sing, shape)] = Status.SINGULAR
    bad = unreach[..., None, None, None] | unreach_el[..., None]
    status[np.broadcast_to(bad, shape)] = Status.UNREACHABLE
    return theta, np.swapaxes(status, -2, -1).reshape(*shape[:-3], 8)
