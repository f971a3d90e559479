"""Near-ideal geometry: DH rows within a stated tolerance of a closed-form family.

Vendors round: Doosan writes 90° as 1.571 rad (89.9883°), so an ortho-parallel arm misses the
closed form's exact test (:func:`stiffmap.model.opw.opw_geometry`, 1e-9) by 2e-4 rad. Such an
arm is solved by the closed form of its *ideal* arm, the rows snapped to the family's exact
values, and each solution is then polished by Newton's method on the true rows
(:func:`stiffmap.reference.ik.polish`, ``engine.kernels.polish``), so the kinematics stay
exact and the branch names keep their meaning.

The snapping, which :func:`near_ideal` tries when the rows pass neither exact test:

* every twist ``α_i`` within :data:`NEAR_ANGLE_TOL` (1e-3 rad) of a multiple of 90° is set to it;
* the offsets the family needs to vanish, when within :data:`NEAR_LENGTH_TOL_MM` (1 mm), are set
  to 0: ``a4, a5, a6, d5`` for the ortho-parallel family with a spherical wrist, ``a5`` for the
  offset-wrist family;
* the snapped rows must then pass the family's exact test (ortho-parallel first), and the ideal
  arm's frames must lie within :data:`NEAR_DEVIATION_MM` / :data:`NEAR_DEVIATION_RAD` of the
  true arm's at q = 0 and seven fixed random configurations (Newton's method is started there).

Every other row (``d``, ``a`` that need not vanish, the θ offsets) is kept. Lengths in mm,
angles in radians.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from stiffmap.model.offset_wrist import offset_wrist_geometry
from stiffmap.model.opw import opw_geometry
from stiffmap.model.rotations import transform_from_dh

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = [
    "NEAR_ANGLE_TOL",
    "NEAR_DEVIATION_MM",
    "NEAR_DEVIATION_RAD",
    "NEAR_LENGTH_TOL_MM",
    "IdealArm",
    "near_ideal",
]

#: Largest twist error, rad, snapped to a multiple of 90°.
NEAR_ANGLE_TOL = 1e-3
#: Largest offset, mm, snapped to 0 where the family needs it to vanish.
NEAR_LENGTH_TOL_MM = 1.0
#: Largest distance (mm) and rotation (rad, entrywise) between the ideal and the true arm's
#: frames at the check configurations: beyond it the ideal arm is no starting point.
NEAR_DEVIATION_MM = 5.0
NEAR_DEVIATION_RAD = 5e-3
#: Configurations (fixed, seeded) at which the ideal arm is compared with the true one.
_CHECK_Q = np.vstack([np.zeros(6), np.random.default_rng(20160).uniform(-np.pi, np.pi, (7, 6))])
#: The offsets each family needs to vanish, as (row name, joint index 0-based).
_VANISH = {
    "opw": (("a", 3), ("a", 4), ("a", 5), ("d", 4)),
    "offset_wrist": (("a", 4),),
}


class IdealArm(NamedTuple):
    """The ideal arm of a near-ideal robot and how far the true rows are from it.

    ``d, a, alpha`` are the ideal rows ``(6,)`` (mm, mm, rad); ``family`` is ``"opw"`` or
    ``"offset_wrist"``; ``twist_rad`` the largest twist snapped, ``offset_mm`` the largest offset
    snapped; ``deviation_mm`` and ``deviation_rad`` the largest frame difference (origins, mm;
    rotation entries) between the ideal and the true arm at the check configurations."""

    family: str
    d: NDArray[np.float64]
    a: NDArray[np.float64]
    alpha: NDArray[np.float64]
    twist_rad: float
    offset_mm: float
    deviation_mm: float
    deviation_rad: float


def _frames(d: NDArray, a: NDArray, alpha: NDArray, theta: NDArray) -> NDArray:
    """DH frames 1–6 ``(n, 6, 4, 4)`` of rows at DH angles ``theta (n, 6)``."""
    links = transform_from_dh(theta, d, a, alpha)
    out = np.empty(links.shape)
    out[:, 0] = links[:, 0]
    for i in range(1, 6):
        out[:, i] = out[:, i - 1] @ links[:, i]
    return out


def near_ideal(
    d: NDArray[np.float64], a: NDArray[np.float64], alpha: NDArray[np.float64]
) -> IdealArm | None:
    """The ideal arm of DH rows ``d, a, alpha (6,)`` (mm, mm, rad) within the tolerances of the
    module docstring, or ``None`` when the rows are near no closed-form family."""
    quarter = np.pi / 2.0
    snapped = np.rint(alpha / quarter) * quarter
    near = np.abs(alpha - snapped) <= NEAR_ANGLE_TOL
    alpha_i = np.where(near, snapped, alpha)
    for family, test in (("opw", opw_geometry), ("offset_wrist", offset_wrist_geometry)):
        rows = {"d": np.array(d, dtype=float), "a": np.array(a, dtype=float)}
        offset = 0.0
        for name, j in _VANISH[family]:
            value = abs(float(rows[name][j]))
            if 0.0 < value <= NEAR_LENGTH_TOL_MM:
                rows[name][j] = 0.0
                offset = max(offset, value)
        if test(rows["d"], rows["a"], alpha_i) is None:
            continue
        ideal = _frames(rows["d"], rows["a"], alpha_i, _CHECK_Q)
        true = _frames(np.asarray(d), np.asarray(a), np.asarray(alpha), _CHECK_Q)
        dev_mm = float(np.max(np.abs(ideal[..., :3, 3] - true[..., :3, 3])))
        dev_rad = float(np.max(np.abs(ideal[..., :3, :3] - true[..., :3, :3])))
        if dev_mm > NEAR_DEVIATION_MM or dev_rad > NEAR_DEVIATION_RAD:
            return None
        return IdealArm(
            family=family,
            d=rows["d"],
            a=rows["a"],
            alpha=alpha_i,
            twist_rad=float(np.max(np.abs(alpha - alpha_i))),
            offset_mm=offset,
            deviation_mm=dev_mm,
            deviation_rad=dev_rad,
        )
    return None
