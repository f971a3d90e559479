"""The offset-wrist geometry of DH rows (axes 2, 3, 4 parallel, a non-spherical wrist): the
parameters of its closed-form IK (:mod:`stiffmap.reference.ik_offset_wrist`), detected from the
rows.

This is the geometry of the Universal Robots arms (UR3/5/10/16 and their e-Series) and of the
many cobots built the same way. In standard DH rows it reads ``α1 = ±90°``, ``α2 = α3 = 0``,
``α4 = ±90°``, ``α5 = ±90°`` and ``a5 = 0`` (``a2``, ``a3`` non-zero); every other ``d``,
``a1``, ``a4``, ``a6`` and ``α6`` may take any value. Lengths in mm, angles in radians.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = ["GEOMETRY_TOL", "OffsetWristGeometry", "offset_wrist_geometry"]

#: Tolerance of the DH test (|sin| or |cos| of a twist, mm of ``a5``): the closed form treats
#: the twists as exact, so a looser test would trade exactness for coverage.
GEOMETRY_TOL = 1e-12


class OffsetWristGeometry(NamedTuple):
    """DH quantities the offset-wrist closed form needs (lengths in mm)."""

    s1: float  # sin α1 (±1)
    d1: float
    a1: float
    a2: float
    a3: float
    a4: float
    b: float  # lateral offset d2 + d3 + d4
    d5: float
    d6: float
    s4: float  # sin α4 (±1)
    s5: float  # sin α5 (±1)
    c6: tuple[tuple[float, ...], ...]  # (4, 4) (Tx(a6) Rx(α6))⁻¹


def offset_wrist_geometry(
    d: NDArray[np.float64],
    a: NDArray[np.float64],
    alpha: NDArray[np.float64],
    tol: float = GEOMETRY_TOL,
) -> OffsetWristGeometry | None:
    """The closed form's parameters of DH rows ``d, a (6,)`` mm and ``alpha (6,)`` rad, or
    ``None`` when the rows are not of the offset-wrist family (see the module docstring)."""
    sa, ca = np.sin(alpha), np.cos(alpha)

    def is_pm90(k: int) -> bool:
        return abs(abs(sa[k]) - 1.0) < tol

    ok = (
        is_pm90(0)
        and abs(sa[1]) < tol
        and ca[1] > 0
        and abs(sa[2]) < tol
        and ca[2] > 0
        and is_pm90(3)
        and is_pm90(4)
        and abs(a[4]) < tol
        and abs(a[1]) > tol
        and abs(a[2]) > tol
    )
    if not ok:
        return None
    # T06 = T05 · Rz(θ6) Tz(d6) Tx(a6) Rx(α6), so T' = T06 · (Tx(a6) Rx(α6))⁻¹.
    tail = np.eye(4)
    tail[:3, :3] = [[1.0, 0.0, 0.0], [0.0, ca[5], -sa[5]], [0.0, sa[5], ca[5]]]
    tail[0, 3] = a[5]
    c6 = np.linalg.inv(tail)
    return OffsetWristGeometry(
        s1=float(np.sign(sa[0])),
        d1=float(d[0]),
        a1=float(a[0]),
        a2=float(a[1]),
        a3=float(a[2]),
        a4=float(a[3]),
        b=float(d[1] + d[2] + d[3]),
        d5=float(d[4]),
        d6=float(d[5]),
        s4=float(np.sign(sa[3])),
        s5=float(np.sign(sa[4])),
        c6=tuple(tuple(float(v) for v in row) for row in c6),
    )
