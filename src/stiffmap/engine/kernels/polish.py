"""Newton's polish of a near-ideal arm's closed-form solutions on its true DH rows
(:mod:`stiffmap.reference.ik_polish`, step for step: the same error, Jacobian, tests and
number of steps).

The closed form (``ik.ik_solutions``) solves the ideal arm from the packed robot's ideal block
(``layout.P_CAI``, ``P_SAI`` and the family's parameters) and the selection (``ik.choose``)
picks one of its solutions; ``ik.polish_selected`` then moves it to the true rows (``P_D``,
``P_A``, ``P_CA``, ``P_SA``) by :func:`newton`, keeping its branch.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from stiffmap.engine.kernels.layout import HELPER, P_A, P_CA, P_D, P_OFF, P_SA, STRIPE
from stiffmap.engine.kernels.linalg import lu6, lu6_solve
from stiffmap.reference.ik_polish import POLISH_MAX_ITER, POLISH_TOL_MM, POLISH_TOL_RAD


@njit(**HELPER)
def flange_frames(P, qs, k, F, cs):
    """DH frames 0–6 of the true rows at ``qs[k] (6,)`` into ``F (7, 4, 4)`` (DH frame 0), and
    the cosines then sines of its DH angles into ``cs (12,)``."""
    for r in range(4):
        for c in range(4):
            F[0, r, c] = 1.0 if r == c else 0.0
    for i in range(6):
        th = qs[k, i] + P[P_OFF + i]
        ct = math.cos(th)
        st = math.sin(th)
        cs[i] = ct
        cs[6 + i] = st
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


@njit(**HELPER)
def flange_error(F06, F, e):
    """``e (6,)``: position (mm) and rotation error (rad) of ``F[6]`` towards the flange pose
    ``F06 (3, 4)``; returns whether both are within the polish tolerances."""
    # M = R* Rᵀ: only its off-diagonal entries are needed.
    m01 = F06[0, 0] * F[6, 1, 0] + F06[0, 1] * F[6, 1, 1] + F06[0, 2] * F[6, 1, 2]
    m02 = F06[0, 0] * F[6, 2, 0] + F06[0, 1] * F[6, 2, 1] + F06[0, 2] * F[6, 2, 2]
    m10 = F06[1, 0] * F[6, 0, 0] + F06[1, 1] * F[6, 0, 1] + F06[1, 2] * F[6, 0, 2]
    m12 = F06[1, 0] * F[6, 2, 0] + F06[1, 1] * F[6, 2, 1] + F06[1, 2] * F[6, 2, 2]
    m20 = F06[2, 0] * F[6, 0, 0] + F06[2, 1] * F[6, 0, 1] + F06[2, 2] * F[6, 0, 2]
    m21 = F06[2, 0] * F[6, 1, 0] + F06[2, 1] * F[6, 1, 1] + F06[2, 2] * F[6, 1, 2]
    e[3] = 0.5 * (m21 - m12)
    e[4] = 0.5 * (m02 - m20)
    e[5] = 0.5 * (m10 - m01)
    big_p = 0.0
    big_r = 0.0
    for r in range(3):
        e[r] = F06[r, 3] - F[6, r, 3]
        big_p = max(big_p, abs(e[r]))
        big_r = max(big_r, abs(e[3 + r]))
    return big_p <= POLISH_TOL_MM and big_r <= POLISH_TOL_RAD


@njit(**HELPER)
def flange_jacobian(F, J):
    """``J (6, 6)``: the geometric Jacobian at the flange in DH frame 0 from ``F (7, 4, 4)``."""
    for i in range(6):
        zx = F[i, 0, 2]
        zy = F[i, 1, 2]
        zz = F[i, 2, 2]
        rx = F[6, 0, 3] - F[i, 0, 3]
        ry = F[6, 1, 3] - F[i, 1, 3]
        rz = F[6, 2, 3] - F[i, 2, 3]
        J[0, i] = zy * rz - zz * ry
        J[1, i] = zz * rx - zx * rz
        J[2, i] = zx * ry - zy * rx
        J[3, i] = zx
        J[4, i] = zy
        J[5, i] = zz


@njit(**HELPER)
def newton(P, F06, q, k, PW):
    """Newton's method from ``q[k] (6,)`` (radians, updated in place) towards the flange pose
    ``F06 (3, 4)`` (``ik.flange_pose``) on the true rows: returns whether it converged within the
    polish tolerances in at most ``POLISH_MAX_ITER`` steps, the cosines and sines of the final
    DH angles left in ``PW[4]``. ``PW`` is :func:`polish_work`."""
    F, J, piv, e, cs = PW
    for step in range(POLISH_MAX_ITER + 1):
        flange_frames(P, q, k, F, cs)
        if flange_error(F06, F, e):
            return True
        if step == POLISH_MAX_ITER:
            return False
        flange_jacobian(F, J)
        if not lu6(J, piv):
            return False
        lu6_solve(J, piv, e)
        for j in range(6):
            if not math.isfinite(e[j]):
                return False
        for j in range(6):
            q[k, j] += e[j]
    return False


@njit(**dict(STRIPE, inline="always"))  # once per stripe: inlined, not compiled on its own
def polish_work():
    """The work tuple ``(F, J, piv, e, cs)`` of :func:`newton`: ``(7, 4, 4)``, ``(6, 6)``,
    ``(6,)`` int, ``(6,)`` and ``(12,)``, allocated once per stripe."""
    return (
        np.empty((7, 4, 4)),
        np.empty((6, 6)),
        np.empty(6, dtype=np.int64),
        np.empty(6),
        np.empty(12),
    )
