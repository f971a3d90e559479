"""Newton's method on the true DH rows of a near-ideal arm (:mod:`stiffmap.model.near_ideal`).

The closed form of the ideal arm gives each branch's starting point; :func:`polish` moves it to
the true arm's solution by Gauss–Newton steps on the 6×6 Jacobian, ``J(q) Δq = e(q)``, in DH
frame 0 at the flange:

* ``e = (p* − p, ½ vee(R* Rᵀ − R R*ᵀ))``: position (mm) and rotation error (rad; the rotation
  vector to first order, zero exactly where ``R = R*``);
* column ``i`` of ``J`` is ``(z_{i−1} × (p − o_{i−1}), z_{i−1})``, the geometric Jacobian;
* a solution has converged when ``max |e_p| ≤`` :data:`POLISH_TOL_MM` and ``max |e_r| ≤``
  :data:`POLISH_TOL_RAD` (so that a TCP up to 1 m from the flange is within 1e-9 mm); one that
  has not after :data:`POLISH_MAX_ITER` steps, or whose Jacobian cannot be factored, becomes
  ``NOT_CONVERGED``.

Each solution keeps its branch index (its starting point's), so branch names keep their meaning.
The kernel ``engine.kernels.polish`` takes the same steps with the same tests. Lengths in mm,
angles in radians.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from stiffmap.model.rotations import transform_from_dh
from stiffmap.reference.ik_common import wrap_angle
from stiffmap.status import Status

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from stiffmap.model.robot import Robot

__all__ = ["POLISH_MAX_ITER", "POLISH_TOL_MM", "POLISH_TOL_RAD", "polish"]

#: Convergence of a polished solution at the flange: position (mm) and rotation (rad).
POLISH_TOL_MM = 1e-10
POLISH_TOL_RAD = 1e-12
#: Newton steps at most.
POLISH_MAX_ITER = 10


def flange_frames(robot: Robot, q: NDArray) -> NDArray:
    """DH frames 0–6 ``(n, 7, 4, 4)`` in DH frame 0 of the robot's (true) rows at ``q (n, 6)``."""
    links = transform_from_dh(q + robot.theta_offset, robot.d, robot.a, robot.alpha)
    out = np.empty((len(q), 7, 4, 4))
    out[:, 0] = np.eye(4)
    for i in range(6):
        out[:, i + 1] = out[:, i] @ links[:, i]
    return out


def flange_error(target: NDArray, F: NDArray) -> NDArray:
    """``(n, 6)`` error ``e`` of the flange frames ``F (n, 7, 4, 4)`` towards ``target (n, 4, 4)``
    (see the module docstring)."""
    M = target[:, :3, :3] @ np.swapaxes(F[:, 6, :3, :3], -1, -2)
    rot = 0.5 * np.stack(
        [M[:, 2, 1] - M[:, 1, 2], M[:, 0, 2] - M[:, 2, 0], M[:, 1, 0] - M[:, 0, 1]], axis=-1
    )
    return np.concatenate([target[:, :3, 3] - F[:, 6, :3, 3], rot], axis=-1)


def flange_jacobian(F: NDArray) -> NDArray:
    """``(n, 6, 6)`` geometric Jacobian at the flange in DH frame 0 from ``F (n, 7, 4, 4)``."""
    z = F[:, :6, :3, 2]
    r = F[:, 6:7, :3, 3] - F[:, :6, :3, 3]
    return np.concatenate([np.swapaxes(np.cross(z, r), -1, -2), np.swapaxes(z, -1, -2)], axis=-2)


def _solve(J: NDArray, e: NDArray) -> NDArray:
    """``J⁻¹ e`` for ``J (n, 6, 6)``, ``e (n, 6)``; NaN rows where a factor has a zero pivot."""
    try:
        return np.linalg.solve(J, e[..., None])[..., 0]
    except np.linalg.LinAlgError:
        out = np.full_like(e, np.nan)
        for k in range(len(e)):
            try:
                out[k] = np.linalg.solve(J[k], e[k])
            except np.linalg.LinAlgError:
                pass
        return out


def polish(
    robot: Robot, T06: NDArray, q: NDArray, status: NDArray
) -> tuple[NDArray[np.float64], NDArray[np.int8]]:
    """Polish the usable solutions (OK or SINGULAR) ``q (..., 8, 6)`` (radians) of flange poses
    ``T06 (..., 4, 4)`` (DH frame 0) on the robot's true rows.

    Returns ``q`` wrapped to (−π, π] and ``status`` with ``NOT_CONVERGED`` where Newton's method
    failed (see the module docstring); other solutions are returned as they came.
    """
    q = np.array(q, dtype=float)
    status = np.array(status, dtype=np.int8)
    shape = q.shape
    qf = q.reshape(-1, 6)
    sf = status.reshape(-1)
    targets = np.broadcast_to(T06[..., None, :, :], (*shape[:-1], 4, 4)).reshape(-1, 4, 4)
    todo = np.flatnonzero(sf <= Status.SINGULAR)
    failed = np.zeros(len(sf), dtype=bool)
    for step in range(POLISH_MAX_ITER + 1):
        if todo.size == 0:
            break
        F = flange_frames(robot, qf[todo])
        e = flange_error(targets[todo], F)
        done = (np.max(np.abs(e[:, :3]), axis=-1) <= POLISH_TOL_MM) & (
            np.max(np.abs(e[:, 3:]), axis=-1) <= POLISH_TOL_RAD
        )
        todo, e, F = todo[~done], e[~done], F[~done]
        if step == POLISH_MAX_ITER or todo.size == 0:
            failed[todo] = True
            break
        J = flange_jacobian(F)
        fits = np.all(np.isfinite(J), axis=(-1, -2)) & (np.abs(np.linalg.det(J)) > 0.0)
        failed[todo[~fits]] = True
        todo, e, J = todo[fits], e[fits], J[fits]
        dq = _solve(J, e)
        bad = ~np.all(np.isfinite(dq), axis=-1)
        failed[todo[bad]] = True
        todo, dq = todo[~bad], dq[~bad]
        qf[todo] += dq
    sf[failed] = Status.NOT_CONVERGED
    usable = sf <= Status.SINGULAR
    qf[usable] = wrap_angle(qf[usable])
    return qf.reshape(shape), sf.reshape(status.shape)
