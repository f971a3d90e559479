"""The ortho-parallel, spherical-wrist geometry (Brandstötter, Angerer & Hofbaur 2014) of DH
rows: the parameters of the closed-form IK, detected from the rows.

It applies when ``α1, α3 = ±90°``, ``α2 = 0``, ``α4 = −α5 = ±90°``, ``a4 = a5 = a6 = 0`` and
``d5 = 0`` (``d2 + d3`` is the lateral offset). Lengths in mm, angles in radians.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = ["OPWGeometry", "opw_geometry"]


class OPWGeometry(NamedTuple):
    """DH quantities the closed form needs (lengths in mm)."""

    s1: float  # sin α1 (±1)
    s3: float  # sin α3 (±1)
    sigma5: float  # sin α5 (±1)
    b: float  # lateral offset d2 + d3
    d1: float
    a1: float
    a2: float
    l3: float  # |(a3, d4)|, elbow to wrist centre
    psi: float  # angle of the elbow-to-wrist vector in frame 3
    d6: float
    w: tuple[float, float, float]  # z5 in frame-6 coordinates: Rx(-α6) e_z
    rx_alpha6_t: tuple[tuple[float, ...], ...]  # Rx(-α6)


def opw_geometry(
    d: NDArray[np.float64], a: NDArray[np.float64], alpha: NDArray[np.float64], tol: float = 1e-9
) -> OPWGeometry | None:
    """The closed form's parameters of DH rows ``d, a (6,)`` mm and ``alpha (6,)`` rad, or
    ``None`` when the arm is not ortho-parallel with a spherical wrist in the closed form's
    DH convention (then the IK is numeric)."""
    al = alpha

    def is_pm90(x: float) -> bool:
        return abs(abs(np.sin(x)) - 1.0) < tol

    ok = (
        is_pm90(al[0])
        and abs(np.sin(al[1])) < tol
        and np.cos(al[1]) > 0
        and is_pm90(al[2])
        and is_pm90(al[3])
        and abs(np.sin(al[3]) + np.sin(al[4])) < tol
        and max(abs(a[3]), abs(a[4]), abs(a[5]), abs(d[4])) < tol
        and abs(a[1]) > tol
        and np.hypot(a[2], d[3]) > tol
    )
    if not ok:
        return None
    s3 = float(np.sign(np.sin(al[2])))
    ca6, sa6 = np.cos(al[5]), np.sin(al[5])
    return OPWGeometry(
        s1=float(np.sign(np.sin(al[0]))),
        s3=s3,
        sigma5=float(np.sign(np.sin(al[4]))),
        b=float(d[1] + d[2]),
        d1=float(d[0]),
        a1=float(a[0]),
        a2=float(a[1]),
        l3=float(np.hypot(a[2], d[3])),
        psi=float(np.arctan2(-s3 * d[3], a[2])),
        d6=float(d[5]),
        w=(0.0, float(sa6), float(ca6)),
        rx_alpha6_t=((1.0, 0.0, 0.0), (0.0, ca6, sa6), (0.0, -sa6, ca6)),
    )
