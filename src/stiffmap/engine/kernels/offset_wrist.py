"""Numba kernel of the offset-wrist closed form (:mod:`stiffmap.reference.ik_offset_wrist`).

:func:`offset_wrist_solutions` follows ``reference.ik_offset_wrist.offset_wrist_angles`` step
by step, with the same tolerances and tie-breaking, on one pose. The family's numbers are the
block of the packed robot at :data:`~.layout.P_OW` (layout in ``layout.pack_robot``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from stiffmap.engine.kernels.layout import HELPER, INLINE, OK, P_OW, SINGULAR, UNREACHABLE
from stiffmap.engine.kernels.linalg import mark
from stiffmap.reference.ik import ELBOW_TOL, SHOULDER_TOL_MM, WRIST_TOL


@njit(**INLINE)
def _row(R, i, P, c):
    """Row ``i // 3`` of ``R · C`` with ``R`` a row-major 9-tuple and ``C`` at ``P[c : c + 9]``."""
    return (
        R[i] * P[c] + R[i + 1] * P[c + 3] + R[i + 2] * P[c + 6],
        R[i] * P[c + 1] + R[i + 1] * P[c + 4] + R[i + 2] * P[c + 7],
        R[i] * P[c + 2] + R[i + 1] * P[c + 5] + R[i + 2] * P[c + 8],
    )


@njit(**HELPER)
def offset_wrist_solutions(P, R, p0, p1, p2, mask, qs, st, trig):
    """The eight solutions of one flange pose in DH frame 0: rotation ``R`` (row-major
    9-tuple) and position ``(p0, p1, p2)`` mm.

    Writes the DH angles ``θ`` (radians, not wrapped, offsets not taken off) of the solutions
    ``mask (8,)`` allows into ``qs (8, 6)``, ``cos θ`` and ``sin θ`` into ``trig (8, 12)`` and
    the geometric status (OK, SINGULAR, UNREACHABLE) into ``st (8,)``; the caller has set
    excluded branches. Branch order of ``reference.ik.BRANCHES``.
    """
    o = P_OW
    s1g = P[o]
    d1 = P[o + 1]
    a1 = P[o + 2]
    a2 = P[o + 3]
    a3 = P[o + 4]
    a4 = P[o + 5]
    b = P[o + 6]
    d5 = P[o + 7]
    d6 = P[o + 8]
    s4g = P[o + 9]
    s5g = P[o + 10]
    c = o + 11
    t = o + 20
    # T' = T06 · (Tx(a6) Rx(α6))⁻¹: rotation columns x', y', z' and position.
    r00, r01, r02 = _row(R, 0, P, c)
    r10, r11, r12 = _row(R, 3, P, c)
    r20, r21, r22 = _row(R, 6, P, c)
    q0 = R[0] * P[t] + R[1] * P[t + 1] + R[2] * P[t + 2] + p0
    q1 = R[3] * P[t] + R[4] * P[t + 1] + R[5] * P[t + 2] + p1
    q2 = R[6] * P[t] + R[7] * P[t + 1] + R[8] * P[t + 2] + p2
    ox = q0 - d6 * r02
    oy = q1 - d6 * r12
    oz = q2 - d6 * r22

    rho2 = ox * ox + oy * oy - b * b
    if rho2 < -1e-12:
        mark(mask, st, 0, 8, UNREACHABLE)
        return
    rho = math.sqrt(0.0 if rho2 < 0.0 else rho2)
    shoulder_sing = rho < SHOULDER_TOL_MM
    phi = math.atan2(oy, ox)
    beta = math.atan2(s1g * b, rho)
    for s in range(2):
        if not (mask[4 * s] or mask[4 * s + 1] or mask[4 * s + 2] or mask[4 * s + 3]):
            continue
        th1 = phi + beta if s == 0 else phi + np.pi - beta
        c1 = math.cos(th1)
        s1 = math.sin(th1)
        z10 = s1g * s1
        z11 = -s1g * c1
        # u = R'ᵀ z1 (z1 has no z component).
        u0 = r00 * z10 + r10 * z11
        u1 = r01 * z10 + r11 * z11
        u2 = r02 * z10 + r12 * z11
        h = math.hypot(u0, u1)
        c5 = -s4g * s5g * u2
        wrist_sing = h < WRIST_TOL
        for w in range(2):
            if not (mask[4 * s + w] or mask[4 * s + 2 + w]):
                continue
            sgn = 1.0 if w == 0 else -1.0
            th5 = math.atan2(sgn * h, c5)
            kk = s4g * sgn
            th6 = 0.0 if wrist_sing else math.atan2(-u1 * kk, u0 * kk)
            cth5 = math.cos(th5)
            sth5 = math.sin(th5)
            cth6 = math.cos(th6)
            sth6 = math.sin(th6)
            # x4 = cos θ5 x5 + s5 sin θ5 z', z4 = s5 y5, with x5, y5 from x', y' and θ6.
            x40 = cth5 * (cth6 * r00 - sth6 * r01) + s5g * sth5 * r02
            x41 = cth5 * (cth6 * r10 - sth6 * r11) + s5g * sth5 * r12
            x42 = cth5 * (cth6 * r20 - sth6 * r21) + s5g * sth5 * r22
            o40 = ox - d5 * s5g * (sth6 * r00 + cth6 * r01)
            o41 = oy - d5 * s5g * (sth6 * r10 + cth6 * r11)
            o42 = oz - d5 * s5g * (sth6 * r20 + cth6 * r21)
            th234 = math.atan2(x42 * s1g, x40 * c1 + x41 * s1)
            X = o40 * c1 + o41 * s1 - a1 - a4 * math.cos(th234)
            Y = s1g * (o42 - d1) - a4 * math.sin(th234)
            D = (X * X + Y * Y - a2**2 - a3**2) / (2.0 * a2 * a3)
            if abs(D) > 1.0 + 1e-12:
                for e in range(2):
                    k = 4 * s + 2 * e + w
                    if mask[k]:
                        st[k] = UNREACHABLE
                continue
            Dc = min(1.0, max(-1.0, D))
            elbow_sing = math.sqrt(1.0 - Dc * Dc) < ELBOW_TOL
            gam = math.acos(Dc)
            ayx = math.atan2(Y, X)
            th2p = ayx - math.atan2(a3 * math.sin(gam), a2 + a3 * math.cos(gam))
            th2m = ayx - math.atan2(-a3 * math.sin(gam), a2 + a3 * math.cos(gam))
            side = 1.0 if s1g * X >= 0 else -1.0
            up_plus = side * (-Y * math.cos(th2p) + X * math.sin(th2p)) * a2 >= 0
            gam_up = gam if up_plus else -gam
            code = SINGULAR if (shoulder_sing or wrist_sing or elbow_sing) else OK
            for e in range(2):
                k = 4 * s + 2 * e + w
                if not mask[k]:
                    continue
                if e == 0:
                    th2 = th2p if up_plus else th2m
                    th3 = gam_up
                else:
                    th2 = th2m if up_plus else th2p
                    th3 = -gam_up
                th4 = th234 - th2 - th3
                qs[k, 0] = th1
                qs[k, 1] = th2
                qs[k, 2] = th3
                qs[k, 3] = th4
                qs[k, 4] = th5
                qs[k, 5] = th6
                trig[k, 0] = c1
                trig[k, 6] = s1
                for j in range(1, 4):
                    trig[k, j] = math.cos(qs[k, j])
                    trig[k, 6 + j] = math.sin(qs[k, j])
                trig[k, 4] = cth5
                trig[k, 10] = sth5
                trig[k, 5] = cth6
                trig[k, 11] = sth6
                st[k] = code
