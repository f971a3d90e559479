"""Per-pose linear algebra without allocation: 3×3 helpers, 6×6 LU and inverses, the
Jacobian's condition number, the largest eigenvalue of a symmetric 3×3 matrix.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from stiffmap.engine.kernels.layout import HELPER, INLINE
from stiffmap.reference.ik import TWO_PI


# ---------------------------------------------------------------------- small helpers
@njit(**HELPER)
def wrap_angle(x):
    """Angle wrapped to (−π, π], bit for bit as ``stiffmap.reference.ik.wrap_angle``
    (``fmod`` only when needed)."""
    y = np.pi - x
    if 0.0 <= y < TWO_PI:
        return np.pi - y
    return np.pi - np.mod(y, TWO_PI)


@njit(**INLINE)
def mark(mask, st, lo, hi, code):
    """Give the branches ``lo … hi − 1`` that ``mask`` allows the status ``code``."""
    for k in range(lo, hi):
        if mask[k]:
            st[k] = code


@njit(**HELPER)
def cos_sin(y, x):
    """``(cos, sin)`` of ``atan2(y, x)`` from its arguments (trig only if degenerate)."""
    h = math.sqrt(x * x + y * y)
    if h > 0.0 and h < np.inf:
        f = 1.0 / h
        return x * f, y * f
    angle = math.atan2(y, x)
    return math.cos(angle), math.sin(angle)


@njit(**HELPER)
def dh_rotation(c, s, ca, sa):
    """Rotation part of a DH link ``Rz(θ) Rx(α)`` as a row-major 9-tuple."""
    return (c, -s * ca, s * sa, s, c * ca, -c * sa, 0.0, sa, ca)


@njit(**HELPER)
def mat3(P, o):
    """The row-major 3×3 matrix stored at ``P[o : o + 9]`` as a 9-tuple."""
    return (P[o], P[o + 1], P[o + 2], P[o + 3], P[o + 4], P[o + 5], P[o + 6], P[o + 7], P[o + 8])


@njit(**HELPER)
def mul3(A, B):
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


# ---------------------------------------------------------------------- 6×6 linear algebra
@njit(**HELPER)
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


@njit(**HELPER)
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


@njit(**HELPER)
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


@njit(**HELPER)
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


@njit(**HELPER)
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
    if not (detA != 0.0 and math.isfinite(detA) and detC != 0.0 and math.isfinite(detC)):
        return False
    G = mul3(mul3(Ci, B), Ai)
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


@njit(**HELPER)
def cond_svd(J, inv_length, A):
    """2-norm condition number of ``diag(1/L, 1/L, 1/L, 1, 1, 1) · J`` by one-sided Jacobi.

    ``A (6, 6)`` is a work array. Returns ``inf`` for a rank-deficient or non-finite ``J``
    (as ``stiffness.condition_number``).
    """
    for r in range(6):
        s = inv_length if r < 3 else 1.0
        for c in range(6):
            A[r, c] = J[r, c] * s
            if not math.isfinite(A[r, c]):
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
                if gamma == 0.0 or abs(gamma) <= 1e-15 * math.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                tan = 1.0 / (abs(zeta) + math.hypot(1.0, zeta))
                if zeta < 0.0:
                    tan = -tan
                cos = 1.0 / math.sqrt(1.0 + tan * tan)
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
        s = math.sqrt(s2)
        smax = max(smax, s)
        smin = min(smin, s)
    if smin == 0.0:
        return np.inf
    return smax / smin


@njit(**HELPER)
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
    kf = math.sqrt(jt * inv_length * inv_length + jr) * math.sqrt(it * length * length + ir)
    if kf <= max_cond * (1.0 - 1e-8):
        return 0
    if kf > 6.0 * max_cond * (1.0 + 1e-8):
        return 1
    return 2


@njit(**HELPER)
def is_singular(J, Jinv, inverted, inv_length, max_cond, A):
    """True when ``cond(diag(1/L ×3, 1 ×3) · J) > max_cond``, the rule of
    ``stiffness.cartesian_stiffness`` (``inf`` and NaN count as singular); ``A (6, 6)`` work."""
    verdict = cond_bracket(J, Jinv, inverted, inv_length, max_cond)
    if verdict == 2:
        return not cond_svd(J, inv_length, A) <= max_cond
    return verdict == 1


@njit(**HELPER)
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
    p = math.sqrt((b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * off) / 6.0)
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
    return q + 2.0 * p * math.cos(math.acos(r) / 3.0)


@njit(**HELPER)
def _jacobi_tan(app, aqq, apq):
    """Tangent of the Jacobi rotation that zeroes ``apq`` (the smaller angle)."""
    theta = (aqq - app) / (2.0 * apq)
    t = 1.0 / (abs(theta) + math.sqrt(theta * theta + 1.0))
    return -t if theta < 0.0 else t


@njit(**HELPER)
def _eigmax_jacobi3(a, d, e, b, f, c):
    """Largest eigenvalue of ``[[a, d, e], [d, b, f], [e, f, c]]`` by cyclic Jacobi sweeps."""
    for _ in range(50):
        if d * d + e * e + f * f <= 1e-36 * (a * a + b * b + c * c):
            break
        if d != 0.0:  # plane (0, 1)
            t = _jacobi_tan(a, b, d)
            cs = 1.0 / math.sqrt(1.0 + t * t)
            sn = t * cs
            a, b = a - t * d, b + t * d
            e, f = cs * e - sn * f, sn * e + cs * f
            d = 0.0
        if e != 0.0:  # plane (0, 2)
            t = _jacobi_tan(a, c, e)
            cs = 1.0 / math.sqrt(1.0 + t * t)
            sn = t * cs
            a, c = a - t * e, c + t * e
            d, f = cs * d - sn * f, sn * d + cs * f
            e = 0.0
        if f != 0.0:  # plane (1, 2)
            t = _jacobi_tan(b, c, f)
            cs = 1.0 / math.sqrt(1.0 + t * t)
            sn = t * cs
            b, c = b - t * f, c + t * f
            d, e = cs * d - sn * e, sn * d + cs * e
            f = 0.0
    return max(a, b, c)
