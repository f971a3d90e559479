"""Numba-compiled kernels: per-pose scalar functions and the parallel batch loops built on them.

Everything here is private; :mod:`stiffmap.evaluate` is the public face and validates inputs.
The scalar functions follow the NumPy reference (:mod:`stiffmap.kinematics`, :mod:`stiffmap.ik`,
:mod:`stiffmap.stiffness`) step by step, with the same tolerances and tie-breaking, so the two
pipelines agree to rounding and take the same decisions. Some things are computed differently,
for speed, without changing any result beyond rounding:

* sines and cosines of angles the IK obtains from ``atan2(y, x)`` are taken as
  ``(x, y) / |(x, y)|`` instead of calling ``sin``/``cos``; they also give the frames for the
  Jacobian at the selected solution;
* ``J⁻¹`` of a spherical-wrist arm comes from 3×3 blocks (:func:`inverse_spherical`);
* the Jacobian's condition number is first bracketed by its Frobenius condition number
  (``κ₂ ≤ κ_F ≤ 6 κ₂`` for 6×6 matrices); only when the bracket straddles the threshold are the
  singular values computed (one-sided Jacobi), so every pose gets the reference's decision;
* when a branch mask allows one shoulder and one elbow, the stiffness pipeline skips the choice
  between the two wrists (same status, same ``K``) and the angles of joints whose range spans
  a full turn (:func:`choose_any`).

A robot enters as one packed ``float64`` vector (:func:`pack_robot`, offsets ``P_*``); a load as
:func:`pack_load`. Work arrays are allocated once per stripe of poses, never per pose. The
per-pose helpers run without reference counting (``_HELPER``) and only ever see arrays the
stripe allocated (the robot, the mask and each pose are copied in, the results copied out):
the compiler then knows no two of them overlap, which it cannot assume of a function's
arguments, and keeps values in registers across the stores.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numba import njit, prange

from stiffmap.ik import ELBOW_TOL, LIMIT_SLACK, SHOULDER_TOL_MM, TWO_PI, WRIST_TOL
from stiffmap.status import Status

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from stiffmap.loads import ToolLoad
    from stiffmap.robot import Robot

# ---------------------------------------------------------------------- packed robot layout
P_D = 0  # (6,) DH d, mm
P_A = 6  # (6,) DH a, mm
P_CA = 12  # (6,) cos α
P_SA = 18  # (6,) sin α
P_OFF = 24  # (6,) θ offset, rad
P_LO = 30  # (6,) lower joint limit, rad
P_HI = 36  # (6,) upper joint limit, rad
P_LOS = 42  # (6,) lower limit less LIMIT_SLACK
P_HIS = 48  # (6,) upper limit plus LIMIT_SLACK
P_HOME = 54  # (6,) home configuration, rad
P_KQ = 60  # (6,) joint stiffness, N·mm/rad
P_ISQKQ = 66  # (6,) 1 / √kq
P_TOOL = 72  # (16,) T_flange_tcp, row-major
P_TINV = 88  # (16,) its inverse, row-major
P_OPW = 104  # (13,) s1, s3, σ5, b, d1, a1, a2, l3, ψ, d6, w (3,)
P_RX = 117  # (9,) Rx(−α6), row-major
P_PSI = 126  # (2,) cos ψ, sin ψ
P_BASE = 128  # (16,) T_world_dh0, row-major (identity by default)
P_BINV = 144  # (16,) its inverse, row-major
P_HAS_BASE = 160  # 1.0 when the base is not the identity (the IK then applies its inverse)
P_SIZE = 161

OK = int(Status.OK)
SINGULAR = int(Status.SINGULAR)
JOINT_LIMIT = int(Status.JOINT_LIMIT)
UNREACHABLE = int(Status.UNREACHABLE)
INVALID = int(Status.INVALID)
#: Below this distance from the reference a joint candidate is nearer than both neighbours.
_CLEARLY_NEAREST = np.pi * (1.0 - 1e-12)
#: A joint whose limits (widened by LIMIT_SLACK) span more than this always fits.
FULL_TURN = TWO_PI + 1e-12
_INV_TWO_PI = 1.0 / TWO_PI
#: Status of a branch the mask excludes (never selected).
EXCLUDED = 127

#: Index codes of :func:`pose_value`.
PAPER, DISPLACEMENT, MIN_STIFFNESS, DEFLECTION = 0, 1, 2, 3
#: Aggregate codes of :func:`placements_batch`.
AGG_SUM, AGG_MEAN, AGG_MIN, AGG_MAX = 0, 1, 2, 3

#: Compilation options. Per-pose helpers allocate nothing and are compiled without Numba's
#: reference counting (``_nrt=False``, an option of Numba's CPU target): with it every array a
#: function receives is counted up and down atomically on each call, which cost a third of the
#: pipeline's time. Stripes allocate their work arrays, so they keep it. NumPy's error model:
#: a division by zero gives ``inf``/NaN, as in the reference, instead of raising.
_HELPER = dict(cache=True, nogil=True, error_model="numpy", _nrt=False)
_STRIPE = dict(cache=True, nogil=True, error_model="numpy")
_PARALLEL = dict(cache=True, parallel=True, error_model="numpy")

#: Poses per block; a stripe (one parallel task) takes every ``STRIPES``-th block, which
#: balances the threads when the cost varies along the batch (e.g. unreachable regions).
BLOCK = 256
STRIPES = 64


def pack_robot(robot: Robot) -> NDArray[np.float64]:
    """The robot's numbers as one ``(P_SIZE,)`` vector for the kernels.

    Derived values (``cos α``, the tool's inverse, the widened limits) are computed with NumPy
    exactly as the reference computes them.
    """
    p = np.zeros(P_SIZE)
    p[P_D : P_D + 6] = robot.d
    p[P_A : P_A + 6] = robot.a
    p[P_CA : P_CA + 6] = np.cos(robot.alpha)
    p[P_SA : P_SA + 6] = np.sin(robot.alpha)
    p[P_OFF : P_OFF + 6] = robot.theta_offset
    p[P_LO : P_LO + 6] = robot.joint_limits[:, 0]
    p[P_HI : P_HI + 6] = robot.joint_limits[:, 1]
    p[P_LOS : P_LOS + 6] = robot.joint_limits[:, 0] - LIMIT_SLACK
    p[P_HIS : P_HIS + 6] = robot.joint_limits[:, 1] + LIMIT_SLACK
    p[P_HOME : P_HOME + 6] = robot.home
    p[P_KQ : P_KQ + 6] = robot.joint_stiffness
    p[P_ISQKQ : P_ISQKQ + 6] = 1.0 / np.sqrt(robot.joint_stiffness)
    p[P_TOOL : P_TOOL + 16] = robot.tool.ravel()
    p[P_TINV : P_TINV + 16] = np.linalg.inv(robot.tool).ravel()
    p[P_BASE : P_BASE + 16] = robot.base.ravel()
    p[P_BINV : P_BINV + 16] = robot.base_inv.ravel()
    p[P_HAS_BASE] = 0.0 if robot.base_is_identity else 1.0
    g = robot._opw
    if g is not None:
        opw = (g.s1, g.s3, g.sigma5, g.b, g.d1, g.a1, g.a2, g.l3, g.psi, g.d6, *g.w)
        p[P_OPW : P_OPW + 13] = opw
        p[P_RX : P_RX + 9] = np.asarray(g.rx_alpha6_t).ravel()
        p[P_PSI : P_PSI + 2] = (np.cos(g.psi), np.sin(g.psi))
    return p


def pack_load(load: ToolLoad | None) -> NDArray[np.float64]:
    """A tool load as ``(10,)``: weight ``w_z`` (N), centre of gravity in the TCP frame (mm),
    process force (N) and moment (N·mm) in the base frame; zeros for ``None``."""
    if load is None:
        return np.zeros(10)
    return np.array([load.gravity_force[2], *load.cog, *load.process_force, *load.process_moment])


# ---------------------------------------------------------------------- small helpers
@njit(**_HELPER)
def _wrap(x):
    """Angle wrapped to (−π, π], bit for bit as ``ik._wrap`` (``fmod`` only when needed)."""
    y = np.pi - x
    if 0.0 <= y < TWO_PI:
        return np.pi - y
    return np.pi - np.mod(y, TWO_PI)


@njit(**_HELPER)
def _cos_sin(y, x):
    """``(cos, sin)`` of ``atan2(y, x)`` from its arguments (trig only if degenerate)."""
    h = np.sqrt(x * x + y * y)
    if h > 0.0 and h < np.inf:
        f = 1.0 / h
        return x * f, y * f
    angle = np.arctan2(y, x)
    return np.cos(angle), np.sin(angle)


@njit(**_HELPER)
def _dh_rot(c, s, ca, sa):
    """Rotation part of a DH link ``Rz(θ) Rx(α)`` as a row-major 9-tuple."""
    return (c, -s * ca, s * sa, s, c * ca, -c * sa, 0.0, sa, ca)


@njit(**_HELPER)
def _mat3(P, o):
    """The row-major 3×3 matrix stored at ``P[o : o + 9]`` as a 9-tuple."""
    return (P[o], P[o + 1], P[o + 2], P[o + 3], P[o + 4], P[o + 5], P[o + 6], P[o + 7], P[o + 8])


@njit(**_HELPER)
def _mul3(A, B):
    """Product of two 3×3 matrices given as row-major 9-tuples."""
    return (
        A[0] * B[0] + A[1] * B[3] + A[2] * B[6],
        A[0] * B[1] + A[1] * B[4] + A[2] * B[7],
        A[0] * B[2] + A[1] * B[5] + A[2] * B[8],
        A[3] * B[0] + A[4] * B[3] + A[5] * B[6],
        A[3] * B[1] + A[4] * B[4] + A[5] * B[7],
        A[3] * B[2] + A[4] * B[5] + A[5] * B[8],
        A[6] * B[0] + A[7] * B[3] + A[8] * B[6],
        A[6] * B[1] + A[7] * B[4] + A[8] * B[7],
        A[6] * B[2] + A[7] * B[5] + A[8] * B[8],
    )


# ---------------------------------------------------------------------- forward kinematics
@njit(**_HELPER)
def chain_frames(P, cs, n, F):
    """Frames of the DH chain into ``F (8, 4, 4)``: base, frames 1–6, TCP.

    ``cs[n] (12,)`` holds ``cos θ1..θ6`` then ``sin θ1..θ6`` of the DH angles
    ``θ = q + offset``. ``F_0`` is the robot's base (world → DH frame 0) and each step is
    ``F_i = F_{i−1} · A_i`` with ``A = Rz(θ) Tz(d) Tx(a) Rx(α)``.
    """
    for r in range(4):
        for c in range(4):
            F[0, r, c] = P[P_BASE + 4 * r + c]
    for i in range(6):
        ct = cs[n, i]
        st = cs[n, 6 + i]
        ca = P[P_CA + i]
        sa = P[P_SA + i]
        a = P[P_A + i]
        d = P[P_D + i]
        for r in range(3):
            x = F[i, r, 0]
            y = F[i, r, 1]
            z = F[i, r, 2]
            u = x * ct + y * st
            v = -x * st + y * ct
            F[i + 1, r, 0] = u
            F[i + 1, r, 1] = v * ca + z * sa
            F[i + 1, r, 2] = -v * sa + z * ca
            F[i + 1, r, 3] = u * a + z * d + F[i, r, 3]
        F[i + 1, 3, 0] = 0.0
        F[i + 1, 3, 1] = 0.0
        F[i + 1, 3, 2] = 0.0
        F[i + 1, 3, 3] = 1.0
    t = P_TOOL
    for r in range(3):
        x = F[6, r, 0]
        y = F[6, r, 1]
        z = F[6, r, 2]
        for c in range(4):
            F[7, r, c] = x * P[t + c] + y * P[t + 4 + c] + z * P[t + 8 + c]
        F[7, r, 3] += F[6, r, 3]
    F[7, 3, 0] = 0.0
    F[7, 3, 1] = 0.0
    F[7, 3, 2] = 0.0
    F[7, 3, 3] = 1.0


@njit(**_HELPER)
def joint_trig(P, q, n, cs):
    """``cs[0] (12,)``: cosines then sines of the DH angles ``q[n] + offset``, ``q (m, 6)``."""
    for i in range(6):
        th = q[n, i] + P[P_OFF + i]
        cs[0, i] = np.cos(th)
        cs[0, 6 + i] = np.sin(th)


@njit(**_HELPER)
def jacobian_from_frames(F, J):
    """Base-frame geometric Jacobian ``J (6, 6)`` at the TCP from the frames ``F (8, 4, 4)``.

    Column ``i``: ``(z_i × (p − o_i), z_i)``, ``z_i`` and ``o_i`` the axis and origin of frame
    ``i`` (joint ``i + 1`` turns about it), ``p`` the TCP; mm/rad and rad/rad.
    """
    px = F[7, 0, 3]
    py = F[7, 1, 3]
    pz = F[7, 2, 3]
    for i in range(6):
        zx = F[i, 0, 2]
        zy = F[i, 1, 2]
        zz = F[i, 2, 2]
        rx = px - F[i, 0, 3]
        ry = py - F[i, 1, 3]
        rz = pz - F[i, 2, 3]
        J[0, i] = zy * rz - zz * ry
        J[1, i] = zz * rx - zx * rz
        J[2, i] = zx * ry - zy * rx
        J[3, i] = zx
        J[4, i] = zy
        J[5, i] = zz


@njit(**_STRIPE)
def fk_stripe(P, q, out, first, step):
    """Frames of ``q (n, 6)``: ``out (n, 8, 4, 4)`` gets all eight, ``out (n, 1, 4, 4)`` the TCP.

    Only blocks ``first, first + step, …`` of :data:`BLOCK` poses (one stripe); ``(0, 1)``
    runs the whole batch serially, :func:`fk_batch` the stripes in parallel.
    """
    n = q.shape[0]
    every = out.shape[1] == 8
    nblocks = (n + BLOCK - 1) // BLOCK
    P = P.copy()  # stripe-local copies: see the module docstring
    F = np.empty((8, 4, 4))
    cs = np.empty((1, 12))
    ql = np.empty((1, 6))
    for blk in range(first, nblocks, step):
        for i in range(blk * BLOCK, min(n, (blk + 1) * BLOCK)):
            for j in range(6):
                ql[0, j] = q[i, j]
            joint_trig(P, ql, 0, cs)
            chain_frames(P, cs, 0, F)
            if every:
                for f in range(8):
                    for r in range(4):
                        for c in range(4):
                            out[i, f, r, c] = F[f, r, c]
            else:
                for r in range(4):
                    for c in range(4):
                        out[i, 0, r, c] = F[7, r, c]


@njit(**_PARALLEL)
def fk_batch(P, q, out):
    """:func:`fk_stripe` over the whole batch, its stripes in parallel."""
    nblocks = (q.shape[0] + BLOCK - 1) // BLOCK
    nstripes = min(nblocks, STRIPES)
    for t in prange(nstripes):
        fk_stripe(P, q, out, t, nstripes)


@njit(**_STRIPE)
def jacobian_stripe(P, q, out, first, step):
    """Base-frame Jacobians ``out (n, 6, 6)`` of ``q (n, 6)``.

    Only blocks ``first, first + step, …`` of :data:`BLOCK` poses (one stripe); ``(0, 1)``
    runs the whole batch serially, :func:`jacobian_batch` the stripes in parallel.
    """
    n = q.shape[0]
    nblocks = (n + BLOCK - 1) // BLOCK
    P = P.copy()  # stripe-local copies: see the module docstring
    F = np.empty((8, 4, 4))
    cs = np.empty((1, 12))
    ql = np.empty((1, 6))
    J = np.empty((6, 6))
    for blk in range(first, nblocks, step):
        for i in range(blk * BLOCK, min(n, (blk + 1) * BLOCK)):
            for j in range(6):
                ql[0, j] = q[i, j]
            joint_trig(P, ql, 0, cs)
            chain_frames(P, cs, 0, F)
            jacobian_from_frames(F, J)
            for r in range(6):
                for c in range(6):
                    out[i, r, c] = J[r, c]


@njit(**_PARALLEL)
def jacobian_batch(P, q, out):
    """:func:`jacobian_stripe` over the whole batch, its stripes in parallel."""
    nblocks = (q.shape[0] + BLOCK - 1) // BLOCK
    nstripes = min(nblocks, STRIPES)
    for t in prange(nstripes):
        jacobian_stripe(P, q, out, t, nstripes)


# ---------------------------------------------------------------------- inverse kinematics
@njit(**_HELPER)
def valid_pose(T, n):
    """True when ``T[n] (4, 4)`` is a finite rigid transform, by ``ik._valid_poses``'s rule:
    ``|RᵀR − I| < 1e-6`` entrywise, bottom row ``[0, 0, 0, 1]`` within 1e-12, ``det R > 0``."""
    for r in range(4):
        for c in range(4):
            if not np.isfinite(T[n, r, c]):
                return False
    err = 0.0
    for i in range(3):
        for j in range(3):
            g = T[n, 0, i] * T[n, 0, j] + T[n, 1, i] * T[n, 1, j] + T[n, 2, i] * T[n, 2, j]
            e = abs(g - (1.0 if i == j else 0.0))
            if e > err:
                err = e
    if not err < 1e-6:
        return False
    bottom = max(abs(T[n, 3, 0]), abs(T[n, 3, 1]), abs(T[n, 3, 2]), abs(T[n, 3, 3] - 1.0))
    if not bottom < 1e-12:
        return False
    det = (
        T[n, 0, 0] * (T[n, 1, 1] * T[n, 2, 2] - T[n, 1, 2] * T[n, 2, 1])
        - T[n, 0, 1] * (T[n, 1, 0] * T[n, 2, 2] - T[n, 1, 2] * T[n, 2, 0])
        + T[n, 0, 2] * (T[n, 1, 0] * T[n, 2, 1] - T[n, 1, 1] * T[n, 2, 0])
    )
    return det > 0.0


@njit(**_HELPER)
def _times_tool_inv(P, T, n, r, c):
    """Entry ``(r, c)`` of ``T[n] · tool⁻¹`` (the flange pose ``T06``)."""
    t = P_TINV + c
    return (
        T[n, r, 0] * P[t] + T[n, r, 1] * P[t + 4] + T[n, r, 2] * P[t + 8] + T[n, r, 3] * P[t + 12]
    )


@njit(**_HELPER)
def ik_solutions(P, T, n, valid, mask, need, qs, st, trig):
    """The closed-form solutions of pose ``T[n] (4, 4)`` on the branches ``mask (8,)`` allows.

    ``valid`` is :func:`valid_pose` of the pose (its caller's job).

    Writes joint vectors (radians, wrapped to (−π, π], before joint limits) into ``qs (8, 6)``,
    the cosines and sines of their DH angles into ``trig (8, 12)`` and their geometric status
    (OK, SINGULAR, UNREACHABLE, INVALID) into ``st (8,)``; excluded branches get
    :data:`EXCLUDED`. Unreachable and excluded solutions are not computed, nor the angles of
    joints where ``need (6,)`` is False (left 0; their sines and cosines are exact). Same
    steps and tolerances as ``ik._principal_solutions``, in the order of ``ik.BRANCHES``.
    """
    for k in range(8):
        st[k] = EXCLUDED
    if not valid:
        for k in range(8):
            if mask[k]:
                st[k] = INVALID
        return
    # T06 = base⁻¹ · T · tool⁻¹ (base⁻¹ only when the base is not the identity).
    R = (
        _times_tool_inv(P, T, n, 0, 0),
        _times_tool_inv(P, T, n, 0, 1),
        _times_tool_inv(P, T, n, 0, 2),
        _times_tool_inv(P, T, n, 1, 0),
        _times_tool_inv(P, T, n, 1, 1),
        _times_tool_inv(P, T, n, 1, 2),
        _times_tool_inv(P, T, n, 2, 0),
        _times_tool_inv(P, T, n, 2, 1),
        _times_tool_inv(P, T, n, 2, 2),
    )
    p0 = _times_tool_inv(P, T, n, 0, 3)
    p1 = _times_tool_inv(P, T, n, 1, 3)
    p2 = _times_tool_inv(P, T, n, 2, 3)
    if P[P_HAS_BASE] != 0.0:
        t = P_BINV
        Rb = (P[t], P[t + 1], P[t + 2], P[t + 4], P[t + 5], P[t + 6], P[t + 8], P[t + 9], P[t + 10])
        R = _mul3(Rb, R)
        p0, p1, p2 = (
            P[t] * p0 + P[t + 1] * p1 + P[t + 2] * p2 + P[t + 3],
            P[t + 4] * p0 + P[t + 5] * p1 + P[t + 6] * p2 + P[t + 7],
            P[t + 8] * p0 + P[t + 9] * p1 + P[t + 10] * p2 + P[t + 11],
        )

    s1g = P[P_OPW + 0]
    sigma5 = P[P_OPW + 2]
    b = P[P_OPW + 3]
    d1 = P[P_OPW + 4]
    a1 = P[P_OPW + 5]
    a2 = P[P_OPW + 6]
    l3 = P[P_OPW + 7]
    psi = P[P_OPW + 8]
    d6 = P[P_OPW + 9]
    w0 = P[P_OPW + 10]
    w1 = P[P_OPW + 11]
    w2 = P[P_OPW + 12]
    cpsi = P[P_PSI]
    spsi = P[P_PSI + 1]
    px = p0 - d6 * (R[0] * w0 + R[1] * w1 + R[2] * w2)
    py = p1 - d6 * (R[3] * w0 + R[4] * w1 + R[5] * w2)
    pz = p2 - d6 * (R[6] * w0 + R[7] * w1 + R[8] * w2)

    # Joint 1: the wrist centre's distance from the joint-1 axis, less the lateral offset.
    rho2 = px * px + py * py - b * b
    if rho2 < -1e-12:
        for k in range(8):
            if mask[k]:
                st[k] = UNREACHABLE
        return
    rho = np.sqrt(0.0 if rho2 < 0.0 else rho2)
    shoulder_sing = rho < SHOULDER_TOL_MM
    cphi, sphi = _cos_sin(py, px)
    # θ1 = φ + β (front) or φ + π − β (back); β = atan2(±0, ρ) = ±0 leaves θ1 as it is.
    phi = np.arctan2(py, px) if need[0] else 0.0
    if b == 0.0:
        beta = 0.0
        cbeta = 1.0
        sbeta = 0.0
    else:
        beta = np.arctan2(s1g * b, rho) if need[0] else 0.0
        cbeta, sbeta = _cos_sin(s1g * b, rho)
    RR = _mul3(R, _mat3(P, P_RX))
    Y = s1g * (pz - d1)
    for s in range(2):
        if not (mask[4 * s] or mask[4 * s + 1] or mask[4 * s + 2] or mask[4 * s + 3]):
            continue
        if s == 0:
            th1 = phi + beta
            c1 = cphi * cbeta - sphi * sbeta
            s1 = sphi * cbeta + cphi * sbeta
        else:
            th1 = phi + np.pi - beta
            c1 = -(cphi * cbeta + sphi * sbeta)
            s1 = -(sphi * cbeta - cphi * sbeta)
        # Joints 2, 3: a planar two-link problem in frame 1.
        X = px * c1 + py * s1 - a1
        D = (X * X + Y * Y - a2**2 - l3**2) / (2.0 * a2 * l3)
        if abs(D) > 1.0 + 1e-12:
            for k in range(4 * s, 4 * s + 4):
                if mask[k]:
                    st[k] = UNREACHABLE
            continue
        Dc = D
        if D > 1.0:
            Dc = 1.0
        elif D < -1.0:
            Dc = -1.0
        elbow_sing = np.sqrt(1.0 - Dc * Dc) < ELBOW_TOL
        gam = np.arccos(Dc) if need[2] else 0.0
        cg = Dc
        sg = np.sqrt((1.0 - Dc) * (1.0 + Dc))
        # θ2± = atan2(Y, X) ∓ atan2(u, v): cosines and sines by the angle-sum rule, the angle
        # by one atan2 of them per elbow needed (equal to the reference's modulo 2π).
        u = l3 * sg
        v = a2 + l3 * cg
        rxy = np.sqrt(X * X + Y * Y)
        ruv = np.sqrt(u * u + v * v)
        direct = rxy > 0.0 and rxy < np.inf and ruv > 0.0 and ruv < np.inf
        if direct:
            fxy = 1.0 / rxy
            fuv = 1.0 / ruv
            cA = X * fxy
            sA = Y * fxy
            cG = v * fuv
            sG = u * fuv
            c2p = cA * cG + sA * sG
            s2p = sA * cG - cA * sG
            c2m = cA * cG - sA * sG
            s2m = sA * cG + cA * sG
            th2p = 0.0
            th2m = 0.0
        else:
            ayx = np.arctan2(Y, X)
            ag = np.arctan2(u, v)
            th2p = ayx - ag
            th2m = ayx + ag  # ayx − atan2(−u, v): atan2 is odd in its first argument
            c2p = np.cos(th2p)
            s2p = np.sin(th2p)
            c2m = np.cos(th2m)
            s2m = np.sin(th2m)
        # Elbow point E = a2 (cos θ2, sin θ2); "up" when E is above the shoulder-wrist line.
        side = 1.0 if s1g * X >= 0 else -1.0
        up_plus = side * (-Y * c2p + X * s2p) * a2 >= 0
        gam_up = gam if up_plus else -gam
        sg_up = sg if up_plus else -sg
        R1 = _dh_rot(c1, s1, P[P_CA], P[P_SA])
        q1 = _wrap(th1 - P[P_OFF]) if need[0] else 0.0
        for e in range(2):
            k0 = 4 * s + 2 * e
            if not (mask[k0] or mask[k0 + 1]):
                continue
            if (e == 0) == up_plus:
                th2, c2, s2 = th2p, c2p, s2p
            else:
                th2, c2, s2 = th2m, c2m, s2m
            if direct and need[1]:
                th2 = np.arctan2(s2, c2)
            if e == 0:  # θ3 = γ_up − ψ
                th3 = gam_up - psi
                c3 = cg * cpsi + sg_up * spsi
                s3 = sg_up * cpsi - cg * spsi
            else:  # θ3 = −γ_up − ψ
                th3 = -gam_up - psi
                c3 = cg * cpsi - sg_up * spsi
                s3 = -sg_up * cpsi - cg * spsi
            # Joints 4-6: ZYZ angles of M = R03ᵀ · R06 · Rx(−α6).
            R03 = _mul3(
                _mul3(R1, _dh_rot(c2, s2, P[P_CA + 1], P[P_SA + 1])),
                _dh_rot(c3, s3, P[P_CA + 2], P[P_SA + 2]),
            )
            m00 = R03[0] * RR[0] + R03[3] * RR[3] + R03[6] * RR[6]
            m02 = R03[0] * RR[2] + R03[3] * RR[5] + R03[6] * RR[8]
            m10 = R03[1] * RR[0] + R03[4] * RR[3] + R03[7] * RR[6]
            m12 = R03[1] * RR[2] + R03[4] * RR[5] + R03[7] * RR[8]
            m20 = R03[2] * RR[0] + R03[5] * RR[3] + R03[8] * RR[6]
            m22 = R03[2] * RR[2] + R03[5] * RR[5] + R03[8] * RR[8]
            sb = np.sqrt(m02 * m02 + m12 * m12)
            bet = np.arctan2(sb, m22) if need[4] else 0.0
            cbet, sbet = _cos_sin(sb, m22)
            wrist_sing = sb < WRIST_TOL
            if wrist_sing:
                th4 = 0.0
                c4 = 1.0
                s4 = 0.0
            else:
                th4 = np.arctan2(m12, m02) if need[3] else 0.0
                c4, s4 = _cos_sin(m12, m02)
            # θ6 from N = Ry(−β) Rz(−θ4) M = Rz(θ6), as the reference: θ4, β, θ6 then
            # reproduce M to rounding even near the singularity.
            n00 = cbet * (c4 * m00 + s4 * m10) - sb * m20
            n10 = -s4 * m00 + c4 * m10
            th6 = np.arctan2(n10, n00) if need[5] else 0.0
            c6, s6 = _cos_sin(n10, n00)
            code = SINGULAR if (shoulder_sing or elbow_sing or wrist_sing) else OK
            q2 = _wrap(th2 - P[P_OFF + 1]) if need[1] else 0.0
            q3 = _wrap(th3 - P[P_OFF + 2]) if need[2] else 0.0
            for w in range(2):
                k = k0 + w
                if not mask[k]:
                    continue
                qs[k, 0] = q1
                qs[k, 1] = q2
                qs[k, 2] = q3
                trig[k, 0] = c1
                trig[k, 1] = c2
                trig[k, 2] = c3
                trig[k, 6] = s1
                trig[k, 7] = s2
                trig[k, 8] = s3
                trig[k, 4] = cbet
                # (θ4, σ5 β, θ6) is "noflip" when σ5 > 0; its partner is (θ4 + π, −σ5 β, θ6 + π).
                if (w == 0) == (sigma5 > 0):
                    qs[k, 3] = _wrap(th4 - P[P_OFF + 3]) if need[3] else 0.0
                    qs[k, 4] = _wrap(sigma5 * bet - P[P_OFF + 4]) if need[4] else 0.0
                    qs[k, 5] = _wrap(th6 - P[P_OFF + 5]) if need[5] else 0.0
                    trig[k, 3] = c4
                    trig[k, 5] = c6
                    trig[k, 9] = s4
                    trig[k, 10] = sigma5 * sbet
                    trig[k, 11] = s6
                else:
                    qs[k, 3] = _wrap(th4 + np.pi - P[P_OFF + 3]) if need[3] else 0.0
                    qs[k, 4] = _wrap(-sigma5 * bet - P[P_OFF + 4]) if need[4] else 0.0
                    qs[k, 5] = _wrap(th6 + np.pi - P[P_OFF + 5]) if need[5] else 0.0
                    trig[k, 3] = -c4
                    trig[k, 5] = -c6
                    trig[k, 9] = -s4
                    trig[k, 10] = -sigma5 * sbet
                    trig[k, 11] = -s6
                st[k] = code


@njit(**_HELPER)
def nearest_inside(qj, rj, lo, hi):
    """The representative ``q + 2π(k + m)`` of a joint angle ``qj`` inside ``[lo, hi]`` (its
    limits widened by ``LIMIT_SLACK``) nearest ``rj``, NaN if none (as ``ik._apply_limits``:
    ``k = round((rj − qj) / 2π)``, ``m ∈ {−1, 0, 1}``, the first on a tie); not clipped."""
    # The middle candidate is nearest rj; when clearly nearer than π the others (≥ 2π − its
    # distance away) cannot tie, so it wins whenever it is inside. Its k from a product
    # equals the quotient's unless (rj − qj)/2π is within rounding of a half-integer, and then
    # it is not clearly nearest.
    mid = qj + TWO_PI * (np.rint((rj - qj) * _INV_TWO_PI) + 0.0)
    if mid >= lo and mid <= hi and abs(mid - rj) < _CLEARLY_NEAREST:
        return mid
    kk = np.rint((rj - qj) / TWO_PI)
    near = np.inf
    chosen = np.nan
    for m in range(3):
        cand = qj + TWO_PI * (kk + (m - 1.0))
        if cand >= lo and cand <= hi:
            gap = abs(cand - rj)
            if gap < near:
                near = gap
                chosen = cand
    return chosen


@njit(**_HELPER)
def choose(P, qs, st, mask, ref, r, q_out, o):
    """Joint limits and selection of the solutions in ``qs (8, 6)``, ``st (8,)``.

    As ``ik._apply_limits`` then ``ik._select``: each joint of a usable allowed solution takes
    its representative nearest the reference ``ref[r] (6,)`` inside the limits
    (:func:`nearest_inside`), clipped to the limits; a solution with a joint without one
    becomes JOINT_LIMIT. Among the usable allowed solutions the key ``Σ (q − ref)²`` plus
    10⁶ rad² for a SINGULAR one (OK preferred) is smallest, the first on a tie; with none
    usable the mildest allowed status is returned and ``q_out[o] (6,)`` is NaN. Returns
    ``(status, branch)``, branch −1 when nothing is usable.
    """
    pick = -1
    best = np.inf
    mild = EXCLUDED
    for k in range(8):
        if not mask[k]:
            continue
        code = st[k]
        if code <= SINGULAR:
            dist = 0.0
            for j in range(6):
                rj = ref[r, j]
                chosen = nearest_inside(qs[k, j], rj, P[P_LOS + j], P[P_HIS + j])
                if np.isnan(chosen):
                    code = JOINT_LIMIT
                    break
                if chosen < P[P_LO + j]:
                    chosen = P[P_LO + j]
                elif chosen > P[P_HI + j]:
                    chosen = P[P_HI + j]
                qs[k, j] = chosen
                dj = chosen - rj
                dist += dj * dj
            if code <= SINGULAR:
                key = dist + (0.0 if code == OK else 1e6)
                if pick < 0 or key < best:
                    best = key
                    pick = k
        if code < mild:
            mild = code
    if pick >= 0:
        for j in range(6):
            q_out[o, j] = qs[pick, j]
        return st[pick], pick
    for j in range(6):
        q_out[o, j] = np.nan
    return mild, -1


@njit(**_HELPER)
def choose_any(P, qs, st, mask, need):
    """Status of a pose whose allowed solutions differ only in the wrist (one shoulder, one
    elbow), and one usable solution, for the stiffness alone.

    Such solutions share the geometric status, and ``K``, ``C`` are the same for each (the
    flip negates one Jacobian column). Whether one fits the joint limits does not depend on
    the reference while the reference is within the limits, and joints whose widened range
    spans 2π always fit, so only joints with ``need`` are checked, against home, by the
    reference's candidate rule. Returns ``(status, branch)`` as :func:`choose`.
    """
    mild = EXCLUDED
    for k in range(8):
        if not mask[k]:
            continue
        code = st[k]
        if code <= SINGULAR:
            for j in range(6):
                if need[j]:
                    rep = nearest_inside(qs[k, j], P[P_HOME + j], P[P_LOS + j], P[P_HIS + j])
                    if np.isnan(rep):
                        code = JOINT_LIMIT
                        break
            if code <= SINGULAR:
                return code, k
        if code < mild:
            mild = code
    return mild, -1


@njit(**_STRIPE)
def ik_stripe(P, T, mask, ref, q_out, st_out, br_out, first, step):
    """IK of ``T (n, 4, 4)``; ``ref`` is ``(n, 6)`` or ``(1, 6)`` (shared). Outputs ``q_out
    (n, 6)`` rad, ``st_out (n,)`` status, ``br_out (n,)`` branch index.

    Only blocks ``first, first + step, …`` of :data:`BLOCK` poses (one stripe); ``(0, 1)``
    runs the whole batch serially, :func:`ik_batch` the stripes in parallel.
    """
    n = T.shape[0]
    shared = ref.shape[0] == 1
    nblocks = (n + BLOCK - 1) // BLOCK
    P = P.copy()  # stripe-local copies: see the module docstring
    mask = mask.copy()
    refl = np.empty((1, 6))
    Tl = np.empty((1, 4, 4))
    ql = np.empty((1, 6))
    qs = np.empty((8, 6))
    st = np.empty(8, dtype=np.int64)
    trig = np.empty((8, 12))
    need = np.ones(6, dtype=np.bool_)
    for blk in range(first, nblocks, step):
        for i in range(blk * BLOCK, min(n, (blk + 1) * BLOCK)):
            r = 0 if shared else i
            for j in range(6):
                refl[0, j] = ref[r, j]
            for j in range(4):
                for k in range(4):
                    Tl[0, j, k] = T[i, j, k]
            ik_solutions(P, Tl, 0, valid_pose(Tl, 0), mask, need, qs, st, trig)
            status, branch = choose(P, qs, st, mask, refl, 0, ql, 0)
            for j in range(6):
                q_out[i, j] = ql[0, j]
            st_out[i] = status
            br_out[i] = branch


@njit(**_PARALLEL)
def ik_batch(P, T, mask, ref, q_out, st_out, br_out):
    """:func:`ik_stripe` over the whole batch, its stripes in parallel."""
    nblocks = (T.shape[0] + BLOCK - 1) // BLOCK
    nstripes = min(nblocks, STRIPES)
    for t in prange(nstripes):
        ik_stripe(P, T, mask, ref, q_out, st_out, br_out, t, nstripes)


# ---------------------------------------------------------------------- 6×6 linear algebra
@njit(**_HELPER)
def lu6(A, piv):
    """LU factorisation with partial pivoting of ``A (6, 6)`` in place; ``piv (6,)`` the row
    swaps. Returns False (and stops) at a zero or non-finite pivot."""
    for k in range(6):
        p = k
        amax = abs(A[k, k])
        for i in range(k + 1, 6):
            if abs(A[i, k]) > amax:
                amax = abs(A[i, k])
                p = i
        piv[k] = p
        if not (amax > 0.0 and amax < np.inf):
            return False
        if p != k:
            for j in range(6):
                tmp = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = tmp
        pivot = A[k, k]
        for i in range(k + 1, 6):
            f = A[i, k] / pivot
            A[i, k] = f
            for j in range(k + 1, 6):
                A[i, j] -= f * A[k, j]
    return True


@njit(**_HELPER)
def lu6_solve(A, piv, b):
    """Solve ``A x = b`` in place on ``b (6,)`` from :func:`lu6`'s factors."""
    for k in range(6):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(1, 6):
        acc = b[i]
        for j in range(i):
            acc -= A[i, j] * b[j]
        b[i] = acc
    for i in range(5, -1, -1):
        acc = b[i]
        for j in range(i + 1, 6):
            acc -= A[i, j] * b[j]
        b[i] = acc / A[i, i]


@njit(**_HELPER)
def inverse6(J, A, piv, b, out):
    """``out = J⁻¹`` for ``J (6, 6)``; ``A``, ``piv``, ``b`` are work arrays. Returns False
    when the factorisation meets a zero pivot (``out`` is then undefined)."""
    for r in range(6):
        for c in range(6):
            A[r, c] = J[r, c]
    if not lu6(A, piv):
        return False
    for c in range(6):
        for r in range(6):
            b[r] = 1.0 if r == c else 0.0
        lu6_solve(A, piv, b)
        for r in range(6):
            out[r, c] = b[r]
    return True


@njit(**_HELPER)
def _inv3(m):
    """Inverse of a 3×3 row-major 9-tuple by its adjugate, and the determinant."""
    c00 = m[4] * m[8] - m[5] * m[7]
    c01 = m[5] * m[6] - m[3] * m[8]
    c02 = m[3] * m[7] - m[4] * m[6]
    det = m[0] * c00 + m[1] * c01 + m[2] * c02
    f = 1.0 / det
    inv = (
        c00 * f,
        (m[2] * m[7] - m[1] * m[8]) * f,
        (m[1] * m[5] - m[2] * m[4]) * f,
        c01 * f,
        (m[0] * m[8] - m[2] * m[6]) * f,
        (m[2] * m[3] - m[0] * m[5]) * f,
        c02 * f,
        (m[1] * m[6] - m[0] * m[7]) * f,
        (m[0] * m[4] - m[1] * m[3]) * f,
    )
    return inv, det


@njit(**_HELPER)
def inverse_spherical(F, out):
    """``out = J⁻¹`` of the TCP Jacobian of an arm whose joints 4–6 meet at the wrist centre.

    With ``w`` the wrist centre (origin of frame 4), ``d = p − w`` and the Jacobian about the
    wrist ``J_w = [[A, 0], [B, C]]`` (``A`` the lever columns ``z_i × (w − o_i)`` of joints
    1–3, ``B``/``C`` the axes of joints 1–3 / 4–6), ``J = [[I, −[d]×], [0, I]] · J_w`` and
    ``J⁻¹ = [[A⁻¹, A⁻¹[d]×], [−G, C⁻¹ − G[d]×]]`` with ``G = C⁻¹ B A⁻¹``. Returns False where
    ``A`` or ``C`` is exactly singular or not finite.
    """
    wx = F[4, 0, 3]
    wy = F[4, 1, 3]
    wz = F[4, 2, 3]
    dx = F[7, 0, 3] - wx
    dy = F[7, 1, 3] - wy
    dz = F[7, 2, 3] - wz
    z0x, z0y, z0z = F[0, 0, 2], F[0, 1, 2], F[0, 2, 2]
    z1x, z1y, z1z = F[1, 0, 2], F[1, 1, 2], F[1, 2, 2]
    z2x, z2y, z2z = F[2, 0, 2], F[2, 1, 2], F[2, 2, 2]
    r0x, r0y, r0z = wx - F[0, 0, 3], wy - F[0, 1, 3], wz - F[0, 2, 3]
    r1x, r1y, r1z = wx - F[1, 0, 3], wy - F[1, 1, 3], wz - F[1, 2, 3]
    r2x, r2y, r2z = wx - F[2, 0, 3], wy - F[2, 1, 3], wz - F[2, 2, 3]
    A = (
        z0y * r0z - z0z * r0y, z1y * r1z - z1z * r1y, z2y * r2z - z2z * r2y,
        z0z * r0x - z0x * r0z, z1z * r1x - z1x * r1z, z2z * r2x - z2x * r2z,
        z0x * r0y - z0y * r0x, z1x * r1y - z1y * r1x, z2x * r2y - z2y * r2x,
    )  # fmt: skip
    B = (z0x, z1x, z2x, z0y, z1y, z2y, z0z, z1z, z2z)
    C = (
        F[3, 0, 2], F[4, 0, 2], F[5, 0, 2],
        F[3, 1, 2], F[4, 1, 2], F[5, 1, 2],
        F[3, 2, 2], F[4, 2, 2], F[5, 2, 2],
    )  # fmt: skip
    Ai, detA = _inv3(A)
    Ci, detC = _inv3(C)
    if not (detA != 0.0 and np.isfinite(detA) and detC != 0.0 and np.isfinite(detC)):
        return False
    G = _mul3(_mul3(Ci, B), Ai)
    for r in range(3):
        a0, a1, a2 = Ai[3 * r], Ai[3 * r + 1], Ai[3 * r + 2]
        g0, g1, g2 = G[3 * r], G[3 * r + 1], G[3 * r + 2]
        out[r, 0] = a0
        out[r, 1] = a1
        out[r, 2] = a2
        # Row × d is the row times [d]×.
        out[r, 3] = a1 * dz - a2 * dy
        out[r, 4] = a2 * dx - a0 * dz
        out[r, 5] = a0 * dy - a1 * dx
        out[3 + r, 0] = -g0
        out[3 + r, 1] = -g1
        out[3 + r, 2] = -g2
        out[3 + r, 3] = Ci[3 * r] - (g1 * dz - g2 * dy)
        out[3 + r, 4] = Ci[3 * r + 1] - (g2 * dx - g0 * dz)
        out[3 + r, 5] = Ci[3 * r + 2] - (g0 * dy - g1 * dx)
    return True


@njit(**_HELPER)
def cond_svd(J, inv_length, A):
    """2-norm condition number of ``diag(1/L, 1/L, 1/L, 1, 1, 1) · J`` by one-sided Jacobi.

    ``A (6, 6)`` is a work array. Returns ``inf`` for a rank-deficient or non-finite ``J``
    (as ``stiffness.condition_number``).
    """
    for r in range(6):
        s = inv_length if r < 3 else 1.0
        for c in range(6):
            A[r, c] = J[r, c] * s
            if not np.isfinite(A[r, c]):
                return np.inf
    for _ in range(60):
        rotated = False
        for i in range(5):
            for j in range(i + 1, 6):
                alpha = 0.0
                beta = 0.0
                gamma = 0.0
                for r in range(6):
                    alpha += A[r, i] * A[r, i]
                    beta += A[r, j] * A[r, j]
                    gamma += A[r, i] * A[r, j]
                if gamma == 0.0 or abs(gamma) <= 1e-15 * np.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                tan = 1.0 / (abs(zeta) + np.hypot(1.0, zeta))
                if zeta < 0.0:
                    tan = -tan
                cos = 1.0 / np.sqrt(1.0 + tan * tan)
                sin = cos * tan
                for r in range(6):
                    ai = A[r, i]
                    aj = A[r, j]
                    A[r, i] = cos * ai - sin * aj
                    A[r, j] = sin * ai + cos * aj
        if not rotated:
            break
    smax = 0.0
    smin = np.inf
    for c in range(6):
        s2 = 0.0
        for r in range(6):
            s2 += A[r, c] * A[r, c]
        s = np.sqrt(s2)
        smax = max(smax, s)
        smin = min(smin, s)
    if smin == 0.0:
        return np.inf
    return smax / smin


@njit(**_HELPER)
def cond_bracket(J, Jinv, inverted, inv_length, max_cond):
    """Whether ``cond(diag(1/L ×3, 1 ×3) · J) > max_cond``: 0 no, 1 yes, 2 undecided.

    The Frobenius condition number ``κ_F = ‖J_s‖_F ‖J_s⁻¹‖_F`` brackets the 2-norm one,
    ``κ₂ ≤ κ_F ≤ 6 κ₂``; undecided when the bracket (widened by 1e-8 for rounding) contains
    ``max_cond`` or ``J`` could not be inverted. :func:`is_singular` then asks
    :func:`cond_svd`.
    """
    if not inverted:
        return 2
    length = 1.0 / inv_length
    jt = 0.0
    jr = 0.0
    it = 0.0
    ir = 0.0
    for r in range(3):
        for c in range(6):
            jt += J[r, c] * J[r, c]
            jr += J[r + 3, c] * J[r + 3, c]
            it += Jinv[c, r] * Jinv[c, r]
            ir += Jinv[c, r + 3] * Jinv[c, r + 3]
    kf = np.sqrt(jt * inv_length * inv_length + jr) * np.sqrt(it * length * length + ir)
    if kf <= max_cond * (1.0 - 1e-8):
        return 0
    if kf > 6.0 * max_cond * (1.0 + 1e-8):
        return 1
    return 2


@njit(**_HELPER)
def is_singular(J, Jinv, inverted, inv_length, max_cond, A):
    """True when ``cond(diag(1/L ×3, 1 ×3) · J) > max_cond``, the rule of
    ``stiffness.cartesian_stiffness`` (``inf`` and NaN count as singular); ``A (6, 6)`` work."""
    verdict = cond_bracket(J, Jinv, inverted, inv_length, max_cond)
    if verdict == 2:
        return not cond_svd(J, inv_length, A) <= max_cond
    return verdict == 1


@njit(**_HELPER)
def eigmax_sym3(a00, a01, a02, a11, a12, a22):
    """Largest eigenvalue of a symmetric 3×3 matrix, to rounding of its norm.

    The trigonometric closed form ``q + 2p cos(acos(r)/3)``; when the two largest eigenvalues
    nearly coincide (``r`` near −1, where ``acos`` would amplify the rounding of ``r`` to
    ~1e-8) cyclic Jacobi rotations instead.
    """
    off = a01 * a01 + a02 * a02 + a12 * a12
    if off == 0.0:
        return max(a00, a11, a22)
    q = (a00 + a11 + a22) / 3.0
    b00 = a00 - q
    b11 = a11 - q
    b22 = a22 - q
    p = np.sqrt((b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * off) / 6.0)
    det = (
        b00 * (b11 * b22 - a12 * a12)
        - a01 * (a01 * b22 - a12 * a02)
        + a02 * (a01 * a12 - b11 * a02)
    )
    r = det / (2.0 * p * p * p)
    if r < -1.0 + 1e-8:
        return _eigmax_jacobi3(a00, a01, a02, a11, a12, a22)
    if r > 1.0:
        r = 1.0
    return q + 2.0 * p * np.cos(np.arccos(r) / 3.0)


@njit(**_HELPER)
def _jacobi_tan(app, aqq, apq):
    """Tangent of the Jacobi rotation that zeroes ``apq`` (the smaller angle)."""
    theta = (aqq - app) / (2.0 * apq)
    t = 1.0 / (abs(theta) + np.sqrt(theta * theta + 1.0))
    return -t if theta < 0.0 else t


@njit(**_HELPER)
def _eigmax_jacobi3(a, d, e, b, f, c):
    """Largest eigenvalue of ``[[a, d, e], [d, b, f], [e, f, c]]`` by cyclic Jacobi sweeps."""
    for _ in range(50):
        if d * d + e * e + f * f <= 1e-36 * (a * a + b * b + c * c):
            break
        if d != 0.0:  # plane (0, 1)
            t = _jacobi_tan(a, b, d)
            cs = 1.0 / np.sqrt(1.0 + t * t)
            sn = t * cs
            a, b = a - t * d, b + t * d
            e, f = cs * e - sn * f, sn * e + cs * f
            d = 0.0
        if e != 0.0:  # plane (0, 2)
            t = _jacobi_tan(a, c, e)
            cs = 1.0 / np.sqrt(1.0 + t * t)
            sn = t * cs
            a, c = a - t * e, c + t * e
            d, f = cs * d - sn * f, sn * d + cs * f
            e = 0.0
        if f != 0.0:  # plane (1, 2)
            t = _jacobi_tan(b, c, f)
            cs = 1.0 / np.sqrt(1.0 + t * t)
            sn = t * cs
            b, c = b - t * f, c + t * f
            d, e = cs * d - sn * e, sn * d + cs * e
            f = 0.0
    return max(a, b, c)


# ---------------------------------------------------------------------- stiffness and indices
@njit(**_HELPER)
def geometric_stiffness(J, F, load, out):
    """Chen & Kao's ``K_g = ∂(J(q)ᵀ F)/∂q`` of a tool load, ``out (6, 6)``, N·mm/rad.

    As ``stiffness.geometric_stiffness`` for a :class:`~stiffmap.loads.ToolLoad`: the wrench
    at the TCP (frame ``F[7]``, rotation ``R``) is its weight at the centre of gravity plus the
    process force and moment; ``K_g[i, k] = (∂J[:, i]/∂q_k) · wrench + z_i · ((z_k × r) × w)``
    with ``r = R · cog`` and ``w = (0, 0, w_z)``.
    """
    wz = load[0]
    rx = F[7, 0, 0] * load[1] + F[7, 0, 1] * load[2] + F[7, 0, 2] * load[3]
    ry = F[7, 1, 0] * load[1] + F[7, 1, 1] * load[2] + F[7, 1, 2] * load[3]
    rz = F[7, 2, 0] * load[1] + F[7, 2, 1] * load[2] + F[7, 2, 2] * load[3]
    fx = load[4]
    fy = load[5]
    fz = wz + load[6]
    # r × w with w = (0, 0, wz).
    mx = ry * wz + load[7]
    my = -rx * wz + load[8]
    mz = load[9]
    for i in range(6):
        for k in range(6):
            if k <= i:  # z_k × Jv_i
                ax, ay, az = J[3, k], J[4, k], J[5, k]
                bx, by, bz = J[0, i], J[1, i], J[2, i]
            else:  # z_i × Jv_k
                ax, ay, az = J[3, i], J[4, i], J[5, i]
                bx, by, bz = J[0, k], J[1, k], J[2, k]
            v = fx * (ay * bz - az * by) + fy * (az * bx - ax * bz) + fz * (ax * by - ay * bx)
            zkx, zky, zkz = J[3, k], J[4, k], J[5, k]
            zix, ziy, ziz = J[3, i], J[4, i], J[5, i]
            if k < i:  # z_k × z_i
                v += (
                    mx * (zky * ziz - zkz * ziy)
                    + my * (zkz * zix - zkx * ziz)
                    + mz * (zkx * ziy - zky * zix)
                )
            # (z_k × r) × w = (c_y wz, −c_x wz, 0) with c = z_k × r.
            cx = zky * rz - zkz * ry
            cy = zkz * rx - zkx * rz
            v += zix * cy * wz - ziy * cx * wz
            out[i, k] = v


@njit(**_HELPER)
def paper_value(P, Jinv):
    """``E = Σ kᵢᵢ + 2 Σ_{i<j} |kᵢⱼ|`` of ``K = J⁻ᵀ Kq J⁻¹`` from ``Jinv (6, 6)``."""
    e = 0.0
    for i in range(6):
        for j in range(i, 6):
            acc = 0.0
            for k in range(6):
                acc += P[P_KQ + k] * Jinv[k, i] * Jinv[k, j]
            e += acc if i == j else 2.0 * abs(acc)
    return e


@njit(**_HELPER)
def compliance_value(kind, F, load, X):
    """DISPLACEMENT, MIN_STIFFNESS or DEFLECTION from the first three rows ``X[:3] (3, 6)`` of
    the compliance ``C`` (mm/N, 1/N); see :func:`pose_value`."""
    if kind == DISPLACEMENT:  # σ_max(C_tt) = √λ_max(C_ttᵀ C_tt)
        g00 = X[0, 0] * X[0, 0] + X[1, 0] * X[1, 0] + X[2, 0] * X[2, 0]
        g01 = X[0, 0] * X[0, 1] + X[1, 0] * X[1, 1] + X[2, 0] * X[2, 1]
        g02 = X[0, 0] * X[0, 2] + X[1, 0] * X[1, 2] + X[2, 0] * X[2, 2]
        g11 = X[0, 1] * X[0, 1] + X[1, 1] * X[1, 1] + X[2, 1] * X[2, 1]
        g12 = X[0, 1] * X[0, 2] + X[1, 1] * X[1, 2] + X[2, 1] * X[2, 2]
        g22 = X[0, 2] * X[0, 2] + X[1, 2] * X[1, 2] + X[2, 2] * X[2, 2]
        return np.sqrt(eigmax_sym3(g00, g01, g02, g11, g12, g22))
    if kind == MIN_STIFFNESS:  # 1 / λ_max(sym C_tt)
        lam = eigmax_sym3(
            X[0, 0],
            0.5 * (X[0, 1] + X[1, 0]),
            0.5 * (X[0, 2] + X[2, 0]),
            X[1, 1],
            0.5 * (X[1, 2] + X[2, 1]),
            X[2, 2],
        )
        return 1.0 / lam
    # DEFLECTION: |C[:3] · F| for the load's wrench at the TCP (frame F[7]), base frame: the
    # weight (0, 0, w_z) at r = R · cog plus the process force and moment (ToolLoad.wrench).
    wz = load[0]
    rx = F[7, 0, 0] * load[1] + F[7, 0, 1] * load[2] + F[7, 0, 2] * load[3]
    ry = F[7, 1, 0] * load[1] + F[7, 1, 1] * load[2] + F[7, 1, 2] * load[3]
    w = (load[4], load[5], wz + load[6], ry * wz + load[7], -rx * wz + load[8], load[9])
    d2 = 0.0
    for i in range(3):
        acc = 0.0
        for j in range(6):
            acc += X[i, j] * w[j]
        d2 += acc * acc
    return np.sqrt(d2)


@njit(**_HELPER)
def loaded_value(P, F, kind, load, J, Jinv, A, M, X, piv, b):
    """The index with the load's geometric stiffness: ``K = J⁻ᵀ (Kq − K_g) J⁻¹``,
    ``C = J (Kq − K_g)⁻¹ Jᵀ`` (``Jinv`` is used only by the paper index)."""
    geometric_stiffness(J, F, load, M)
    for i in range(6):
        for k in range(6):
            M[i, k] = (P[P_KQ + i] if i == k else 0.0) - M[i, k]
    if kind == PAPER:
        # X = M J⁻¹, K_ij = Σ_k J⁻¹_ki X_kj; E sums K_ii and |K_ij| for i ≠ j.
        for r in range(6):
            for c in range(6):
                acc = 0.0
                for k in range(6):
                    acc += M[r, k] * Jinv[k, c]
                X[r, c] = acc
        e = 0.0
        for i in range(6):
            for j in range(6):
                acc = 0.0
                for k in range(6):
                    acc += Jinv[k, i] * X[k, j]
                e += acc if i == j else abs(acc)
        return e
    # C[:3] = Zᵀ Jᵀ with Z = M⁻ᵀ J[:3]ᵀ (three solves with Mᵀ).
    for r in range(6):
        for c in range(6):
            A[r, c] = M[c, r]
    if not lu6(A, piv):
        return np.nan
    for i in range(3):
        for k in range(6):
            b[k] = J[i, k]
        lu6_solve(A, piv, b)
        for j in range(6):
            acc = 0.0
            for k in range(6):
                acc += b[k] * J[j, k]
            X[i, j] = acc
    return compliance_value(kind, F, load, X)


@njit(**_HELPER)
def pose_value(
    P, F, spherical, kind, geometric, load, inv_length, max_cond, J, Jinv, A, M, X, piv, b
):
    """The index at one solved pose from its frames ``F (8, 4, 4)``.

    ``spherical``: joints 4–6 meet at the wrist centre (closed-form arms), so ``J⁻¹`` comes
    from 3×3 blocks (:func:`inverse_spherical`), else from an LU factorisation. ``J``,
    ``Jinv``, ``A``, ``M``, ``X`` ``(6, 6)``, ``piv (6,)`` int and ``b (6,)`` are work arrays
    (separate arrays, so the compiler knows they do not overlap). Returns
    ``(value, singular)``: ``singular`` by the condition-number rule of
    ``stiffness.cartesian_stiffness``; the paper index is NaN when singular (``K`` unbounded),
    the compliance-based indices are computed from ``C`` either way.

    Indices: PAPER ``Σ kᵢᵢ + Σ_{i≠j} |kᵢⱼ|`` of ``K`` (mixed units); DISPLACEMENT
    ``σ_max(C_tt)`` mm/N; MIN_STIFFNESS ``1 / λ_max(sym C_tt)`` N/mm; DEFLECTION
    ``|(C F)_translation|`` mm. With ``geometric`` the load's ``K_g`` enters as
    ``K = J⁻ᵀ (Kq − K_g) J⁻¹`` and ``C = J (Kq − K_g)⁻¹ Jᵀ``.
    """
    jacobian_from_frames(F, J)
    if spherical:
        inverted = inverse_spherical(F, Jinv)
    else:
        inverted = inverse6(J, A, piv, b, Jinv)
    singular = is_singular(J, Jinv, inverted, inv_length, max_cond, A)
    if kind == PAPER and singular:
        return np.nan, True
    if geometric:
        return loaded_value(P, F, kind, load, J, Jinv, A, M, X, piv, b), singular
    if kind == PAPER:
        return paper_value(P, Jinv), False
    # C[:3] = J[:3] Kq⁻¹ Jᵀ.
    for i in range(3):
        for j in range(6):
            acc = 0.0
            for k in range(6):
                acc += (J[i, k] * P[P_ISQKQ + k]) * (J[j, k] * P[P_ISQKQ + k])
            X[i, j] = acc
    return compliance_value(kind, F, load, X), singular


@njit(**_HELPER)
def finish_status(status, singular, kind):
    """The pose status raised to SINGULAR by the stiffness flag, and whether the value stands
    (NaN beyond SINGULAR, and for the paper index at SINGULAR)."""
    if singular and status < SINGULAR:
        status = SINGULAR
    keep = status <= SINGULAR and not (kind == PAPER and status == SINGULAR)
    return status, keep


@njit(**_STRIPE)
def evaluate_stripe(
    P, T, mask, need, fast, kind, geometric, load, inv_length, max_cond, values, status, first, step
):
    """The fused pipeline on ``T (n, 4, 4)``: IK nearest home on ``mask``'s branches, frames,
    Jacobian, stiffness, index. Writes ``values (n,)`` and ``status (n,)``.

    With ``fast`` (a mask of one shoulder and one elbow, home within the limits)
    :func:`choose_any` replaces the selection: same status and value, and only the angles of
    joints with ``need (6,)`` (those whose range is under a full turn) are computed.

    Only blocks ``first, first + step, …`` of :data:`BLOCK` poses (one stripe); ``(0, 1)``
    runs the whole batch serially, :func:`evaluate_batch` the stripes in parallel.
    """
    n = T.shape[0]
    nblocks = (n + BLOCK - 1) // BLOCK
    P = P.copy()  # stripe-local copies: see the module docstring
    mask = mask.copy()
    need = need.copy()
    load = load.copy()
    Tl = np.empty((1, 4, 4))
    qs = np.empty((8, 6))
    st = np.empty(8, dtype=np.int64)
    trig = np.empty((8, 12))
    q = np.empty((1, 6))
    home = np.empty((1, 6))
    F = np.empty((8, 4, 4))
    J = np.empty((6, 6))
    Jinv = np.empty((6, 6))
    A = np.empty((6, 6))
    M = np.empty((6, 6))
    X = np.empty((6, 6))
    piv = np.empty(6, dtype=np.int64)
    b = np.empty(6)
    for j in range(6):
        home[0, j] = P[P_HOME + j]
    for blk in range(first, nblocks, step):
        for i in range(blk * BLOCK, min(n, (blk + 1) * BLOCK)):
            for j in range(4):
                for k in range(4):
                    Tl[0, j, k] = T[i, j, k]
            ik_solutions(P, Tl, 0, valid_pose(Tl, 0), mask, need, qs, st, trig)
            if fast:
                code, branch = choose_any(P, qs, st, mask, need)
            else:
                code, branch = choose(P, qs, st, mask, home, 0, q, 0)
            value = np.nan
            if code <= SINGULAR:
                chain_frames(P, trig, branch, F)
                v, singular = pose_value(
                    P,
                    F,
                    True,
                    kind,
                    geometric,
                    load,
                    inv_length,
                    max_cond,
                    J,
                    Jinv,
                    A,
                    M,
                    X,
                    piv,
                    b,
                )
                code, keep = finish_status(code, singular, kind)
                if keep:
                    value = v
            values[i] = value
            status[i] = code


@njit(**_PARALLEL)
def evaluate_batch(
    P, T, mask, need, fast, kind, geometric, load, inv_length, max_cond, values, status
):
    """:func:`evaluate_stripe` over the whole batch, its stripes in parallel."""
    nblocks = (T.shape[0] + BLOCK - 1) // BLOCK
    nstripes = min(nblocks, STRIPES)
    for t in prange(nstripes):
        evaluate_stripe(
            P,
            T,
            mask,
            need,
            fast,
            kind,
            geometric,
            load,
            inv_length,
            max_cond,
            values,
            status,
            t,
            nstripes,
        )


@njit(**_STRIPE)
def evaluate_q_stripe(
    P, q, ik_status, kind, geometric, load, inv_length, max_cond, values, status, first, step
):
    """The stiffness half of :func:`evaluate_batch` for solved joints ``q (n, 6)`` with their
    IK status ``ik_status (n,)`` (robots without the closed form).

    Only blocks ``first, first + step, …`` of :data:`BLOCK` poses (one stripe); ``(0, 1)``
    runs the whole batch serially, :func:`evaluate_q_batch` the stripes in parallel.
    """
    n = q.shape[0]
    nblocks = (n + BLOCK - 1) // BLOCK
    P = P.copy()  # stripe-local copies: see the module docstring
    load = load.copy()
    cs = np.empty((1, 12))
    ql = np.empty((1, 6))
    F = np.empty((8, 4, 4))
    J = np.empty((6, 6))
    Jinv = np.empty((6, 6))
    A = np.empty((6, 6))
    M = np.empty((6, 6))
    X = np.empty((6, 6))
    piv = np.empty(6, dtype=np.int64)
    b = np.empty(6)
    for blk in range(first, nblocks, step):
        for i in range(blk * BLOCK, min(n, (blk + 1) * BLOCK)):
            code = ik_status[i]
            value = np.nan
            if code <= SINGULAR:
                for j in range(6):
                    ql[0, j] = q[i, j]
                joint_trig(P, ql, 0, cs)
                chain_frames(P, cs, 0, F)
                v, singular = pose_value(
                    P,
                    F,
                    False,
                    kind,
                    geometric,
                    load,
                    inv_length,
                    max_cond,
                    J,
                    Jinv,
                    A,
                    M,
                    X,
                    piv,
                    b,
                )
                code, keep = finish_status(code, singular, kind)
                if keep:
                    value = v
            values[i] = value
            status[i] = code


@njit(**_PARALLEL)
def evaluate_q_batch(P, q, ik_status, kind, geometric, load, inv_length, max_cond, values, status):
    """:func:`evaluate_q_stripe` over the whole batch, its stripes in parallel."""
    nblocks = (q.shape[0] + BLOCK - 1) // BLOCK
    nstripes = min(nblocks, STRIPES)
    for t in prange(nstripes):
        evaluate_q_stripe(
            P,
            q,
            ik_status,
            kind,
            geometric,
            load,
            inv_length,
            max_cond,
            values,
            status,
            t,
            nstripes,
        )


@njit(**_STRIPE)
def placements_stripe(
    P,
    points,
    positions,
    cos_a,
    sin_a,
    rotation,
    mask,
    need,
    fast,
    kind,
    geometric,
    load,
    inv_length,
    max_cond,
    aggregate,
    larger_is_better,
    start,
    stop,
    value,
    worst,
    status,
    n_failed,
    first_failed,
    point_value,
    point_status,
    first,
    step,
):
    """Placements ``g = p · A + a`` for ``g`` in ``[start, stop)``, every pose built here.

    Placement ``(p, a)`` puts ``points (N, 3)`` (mm, path frame) at ``positions[p]`` turned by
    the angle with cosine/sine ``cos_a[a]``/``sin_a[a]`` about the vertical, with the tool
    rotation ``rotation (3, 3)``; IK runs along the path as ``ik.ik_path`` (first point
    nearest home, then nearest the previous usable solution). Writes the flat outputs at
    ``g``: ``value``/``worst`` (aggregate and worst point, NaN unless every point is OK),
    ``status`` (worst), ``n_failed``, ``first_failed``, and, when ``point_value`` has ``N``
    columns, the per-point values and statuses. ``need`` and ``fast`` as in
    :func:`evaluate_batch`; with ``fast`` no point depends on the previous one (statuses do not
    depend on the reference, values not on the wrist), so the path is not followed.

    Only blocks ``first, first + step, …`` of :data:`BLOCK` poses (one stripe); ``(0, 1)``
    runs the whole batch serially, :func:`placements_batch` the stripes in parallel.
    """
    n_pts = points.shape[0]
    n_ang = cos_a.shape[0]
    per_point = point_value.shape[1] == n_pts
    count = stop - start
    nblocks = (count + BLOCK - 1) // BLOCK
    P = P.copy()  # stripe-local copies: see the module docstring
    mask = mask.copy()
    need = need.copy()
    load = load.copy()
    qs = np.empty((8, 6))
    st = np.empty(8, dtype=np.int64)
    trig = np.empty((8, 12))
    prev = np.empty((1, 6))
    q = np.empty((1, 6))
    T = np.zeros((1, 4, 4))
    F = np.empty((8, 4, 4))
    J = np.empty((6, 6))
    Jinv = np.empty((6, 6))
    A = np.empty((6, 6))
    M = np.empty((6, 6))
    X = np.empty((6, 6))
    piv = np.empty(6, dtype=np.int64)
    b = np.empty(6)
    for r in range(3):
        for c in range(3):
            T[0, r, c] = rotation[r, c]
    T[0, 3, 3] = 1.0
    for blk in range(first, nblocks, step):
        for g in range(start + blk * BLOCK, min(stop, start + (blk + 1) * BLOCK)):
            p = g // n_ang
            a = g - p * n_ang
            ca = cos_a[a]
            sa = sin_a[a]
            for j in range(6):
                prev[0, j] = P[P_HOME + j]
            acc = 0.0
            extreme = np.nan
            worst_code = OK
            failed = 0
            first = -1
            for n in range(n_pts):
                x = points[n, 0]
                y = points[n, 1]
                z = points[n, 2]
                T[0, 0, 3] = ca * x + -sa * y + 0.0 * z + positions[p, 0]
                T[0, 1, 3] = sa * x + ca * y + 0.0 * z + positions[p, 1]
                T[0, 2, 3] = 0.0 * x + 0.0 * y + z + positions[p, 2]
                # The rotation is a checked rotation: the pose is valid when finite.
                valid = (
                    np.isfinite(T[0, 0, 3]) and np.isfinite(T[0, 1, 3]) and np.isfinite(T[0, 2, 3])
                )
                ik_solutions(P, T, 0, valid, mask, need, qs, st, trig)
                if fast:  # statuses do not depend on the reference: no continuity
                    code, branch = choose_any(P, qs, st, mask, need)
                else:
                    code, branch = choose(P, qs, st, mask, prev, 0, q, 0)
                v = np.nan
                if code <= SINGULAR:
                    if not fast:
                        for j in range(6):
                            prev[0, j] = q[0, j]
                    chain_frames(P, trig, branch, F)
                    pv, singular = pose_value(
                        P,
                        F,
                        True,
                        kind,
                        geometric,
                        load,
                        inv_length,
                        max_cond,
                        J,
                        Jinv,
                        A,
                        M,
                        X,
                        piv,
                        b,
                    )
                    code, keep = finish_status(code, singular, kind)
                    if keep:
                        v = pv
                if per_point:
                    point_value[g, n] = v
                    point_status[g, n] = code
                if code != OK:
                    failed += 1
                    if first < 0:
                        first = n
                    if code > worst_code:
                        worst_code = code
                elif failed == 0:
                    if aggregate == AGG_MIN:
                        acc = v if n == 0 else min(acc, v)
                    elif aggregate == AGG_MAX:
                        acc = v if n == 0 else max(acc, v)
                    else:
                        acc += v
                    if n == 0:
                        extreme = v
                    elif larger_is_better:
                        extreme = min(extreme, v)
                    else:
                        extreme = max(extreme, v)
            if failed == 0:
                value[g] = acc / n_pts if aggregate == AGG_MEAN else acc
                worst[g] = extreme
            else:
                value[g] = np.nan
                worst[g] = np.nan
            status[g] = worst_code
            n_failed[g] = failed
            first_failed[g] = first


@njit(**_PARALLEL)
def placements_batch(
    P,
    points,
    positions,
    cos_a,
    sin_a,
    rotation,
    mask,
    need,
    fast,
    kind,
    geometric,
    load,
    inv_length,
    max_cond,
    aggregate,
    larger_is_better,
    start,
    stop,
    value,
    worst,
    status,
    n_failed,
    first_failed,
    point_value,
    point_status,
):
    """:func:`placements_stripe` over the whole batch, its stripes in parallel."""
    nblocks = (stop - start + BLOCK - 1) // BLOCK
    nstripes = min(nblocks, STRIPES)
    for t in prange(nstripes):
        placements_stripe(
            P,
            points,
            positions,
            cos_a,
            sin_a,
            rotation,
            mask,
            need,
            fast,
            kind,
            geometric,
            load,
            inv_length,
            max_cond,
            aggregate,
            larger_is_better,
            start,
            stop,
            value,
            worst,
            status,
            n_failed,
            first_failed,
            point_value,
            point_status,
            t,
            nstripes,
        )
