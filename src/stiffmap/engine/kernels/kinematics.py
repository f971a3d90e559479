"""Forward kinematics and the geometric Jacobian in the base frame, per pose and batched.

The frames ``F (8, 4, 4)`` of a pose are the base (``T_world_dh0``), DH frames 1–6 and the TCP,
all in the world ("base") frame; the Jacobian's rows are ``(vx, vy, vz, ωx, ωy, ωz)`` in that
frame (pinocchio's LOCAL_WORLD_ALIGNED at the TCP).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from stiffmap.engine.kernels.layout import (
    BLOCK,
    HELPER,
    P_A,
    P_BASE,
    P_CA,
    P_D,
    P_OFF,
    P_SA,
    P_TOOL,
    STRIPE,
)


# ---------------------------------------------------------------------- forward kinematics
@njit(**HELPER)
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


@njit(**HELPER)
def joint_trig(P, q, n, cs):
    """``cs[0] (12,)``: cosines then sines of the DH angles ``q[n] + offset``, ``q (m, 6)``."""
    for i in range(6):
        th = q[n, i] + P[P_OFF + i]
        cs[0, i] = math.cos(th)
        cs[0, 6 + i] = math.sin(th)


@njit(**HELPER)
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


@njit(**STRIPE)
def fk_stripe(P, q, out, first, step):
    """Frames of ``q (n, 6)``: ``out (n, 8, 4, 4)`` gets all eight, ``out (n, 1, 4, 4)`` the TCP.

    Only blocks ``first, first + step, …`` of :data:`BLOCK` poses (one stripe); ``(0, 1)``
    runs the whole batch serially; ``engine.launch`` runs stripes on threads.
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


@njit(**STRIPE)
def jacobian_stripe(P, q, out, first, step):
    """Base-frame Jacobians ``out (n, 6, 6)`` of ``q (n, 6)``.

    Only blocks ``first, first + step, …`` of :data:`BLOCK` poses (one stripe); ``(0, 1)``
    runs the whole batch serially; ``engine.launch`` runs stripes on threads.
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
