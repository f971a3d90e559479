"""Numeric IK for any 6R DH arm: Levenberg–Marquardt with adaptive damping and restarts.

Each pose is solved from a sequence of starts, the first that converges within the joint
limits winning:

1. the reference configuration (``q0``: the previous point along a path, else the robot's
   home), so that a path continues on the configuration it started with;
2. :data:`N_SPREAD` fixed starts spread over joint space (a seeded draw within the limits,
   the same for every pose and independent of home), each with joint 1 turned to face the
   target (both ways), which puts the arm in the right half-space whatever the start.

Every start runs the batched Levenberg–Marquardt iteration
``(JᵀJ + λ diag(JᵀJ) + λ μ I) Δq = Jᵀ e`` on the error ``e`` (position scaled by the arm's
reach, rotation vector), with λ divided by 3 after a step that lowers ``|e|`` and multiplied
by 10 (the step undone) after one that does not. A pose is given up only when every start
fails, with status ``UNREACHABLE`` when its TCP lies beyond the bound of
:func:`reach_bound` (shown unreachable), ``JOINT_LIMIT`` when some start converged only
outside the limits, else ``NOT_CONVERGED``.

For a given reference the result does not depend on the robot's home.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from stiffmap.reference.ik_common import (
    IKResult,
    apply_limits,
    pose_error,
    valid_poses,
    wrap_angle,
)
from stiffmap.reference.kinematics import fk, jacobian
from stiffmap.status import Status
from stiffmap.validate import real_array

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from stiffmap.model.robot import Robot

__all__ = ["N_SPREAD", "levenberg_marquardt", "reach_bound", "solve", "spread_starts"]

#: Fixed joint-space starts tried after the reference (each both ways round joint 1).
N_SPREAD = 16
_SPREAD_SEED = 2016


def reach_bound(robot: Robot) -> float:
    """An upper bound, mm, of the TCP's distance from the point ``d1`` up axis 1 (DH frame 0):
    ``|a1| + Σ_{i=2..6} |(a_i, d_i)| + |tool translation|`` (each link moves the origin by
    ``d_i z_{i−1} + a_i x_i``, two orthogonal vectors)."""
    links = np.hypot(robot.a[1:], robot.d[1:])
    return float(abs(robot.a[0]) + links.sum() + np.linalg.norm(robot.tool[:3, 3]))


def _beyond_reach(robot: Robot, T: NDArray) -> NDArray[np.bool_]:
    """``(...)`` True where the TCP of ``T (..., 4, 4)`` is provably out of reach."""
    p = np.einsum("ij,...j->...i", robot.base_inv[:3, :3], T[..., :3, 3]) + robot.base_inv[:3, 3]
    p[..., 2] -= robot.d[0]
    return np.linalg.norm(p, axis=-1) > reach_bound(robot) * (1.0 + 1e-9)


def spread_starts(robot: Robot) -> NDArray[np.float64]:
    """``(N_SPREAD, 6)`` fixed starts within the joint limits (clipped to ±π), radians."""
    lo = np.maximum(robot.joint_limits[:, 0], -np.pi)
    hi = np.minimum(robot.joint_limits[:, 1], np.pi)
    return np.random.default_rng(_SPREAD_SEED).uniform(lo, hi, (N_SPREAD, 6))


def _facing(robot: Robot, T: NDArray, start: NDArray, flip: bool) -> NDArray:
    """``start (6,)`` per pose with joint 1 turned so that x1 points at the TCP (or away)."""
    p = np.einsum("ij,nj->ni", robot.base_inv[:3, :3], T[:, :3, 3]) + robot.base_inv[:3, 3]
    th1 = np.arctan2(p[:, 1], p[:, 0]) + (np.pi if flip else 0.0)
    q = np.tile(start, (len(T), 1))
    q[:, 0] = wrap_angle(th1 - robot.theta_offset[0])
    return q


def _converged(e: NDArray, tol_mm: float, tol_rad: float) -> NDArray[np.bool_]:
    return (np.max(np.abs(e[..., :3]), axis=-1) < tol_mm) & (
        np.max(np.abs(e[..., 3:]), axis=-1) < tol_rad
    )


def levenberg_marquardt(
    robot: Robot,
    T: NDArray,
    q: NDArray,
    *,
    tol_mm: float,
    tol_rad: float,
    max_iter: int,
) -> tuple[NDArray, NDArray[np.bool_]]:
    """Run the iteration on poses ``T (n, 4, 4)`` from ``q (n, 6)``; returns the final
    ``q (n, 6)`` (radians, unwrapped) and ``converged (n,)``."""
    q = q.copy()
    n = len(q)
    scale = np.array([1.0 / robot.reach] * 3 + [1.0] * 3)
    lam = np.full(n, 1e-3)
    e = pose_error(T, fk(robot, q))
    done = _converged(e, tol_mm, tol_rad)
    cost = np.sum((e * scale) ** 2, axis=-1)
    for _ in range(max_iter):
        act = np.flatnonzero(~done)
        if act.size == 0:
            break
        J = jacobian(robot, q[act]) * scale[:, None]
        es = e[act] * scale
        JtJ = np.swapaxes(J, -1, -2) @ J
        diag = np.einsum("nii->ni", JtJ)
        A = JtJ + (lam[act, None] * (diag + 1e-9))[..., None] * np.eye(6)
        dq = np.linalg.solve(A, (np.swapaxes(J, -1, -2) @ es[..., None]))[..., 0]
        q_new = q[act] + dq
        e_new = pose_error(T[act], fk(robot, q_new))
        cost_new = np.sum((e_new * scale) ** 2, axis=-1)
        better = cost_new < cost[act]
        good = act[better]
        q[good], e[good], cost[good] = q_new[better], e_new[better], cost_new[better]
        lam[act] = np.where(
            better, np.maximum(lam[act] / 3.0, 1e-12), np.minimum(lam[act] * 10, 1e8)
        )
        done[good] = _converged(e_new[better], tol_mm, tol_rad)
    return q, done


def solve(
    robot: Robot,
    T: ArrayLike,
    q0: ArrayLike | None = None,
    *,
    tol_mm: float = 1e-7,
    tol_rad: float = 1e-10,
    max_iter: int = 100,
) -> IKResult:
    """IK of TCP poses ``T (..., 4, 4)`` (mm) from the reference ``q0 (..., 6)`` (radians,
    default home; NaN entries mean home) and then the spread starts (see the module
    docstring). Each joint of a solution is taken modulo 2π within its limits nearest the
    reference. Returns ``q (..., 6)`` (NaN unless OK or SINGULAR), ``status (...)`` and
    ``branch`` −1."""
    T = real_array(T, "T")
    batch = T.shape[:-2]
    flat = T.reshape(-1, 4, 4)
    n = len(flat)
    valid = valid_poses(flat)
    Tt = np.where(valid[:, None, None], flat, np.eye(4))
    ref = np.broadcast_to(robot.home if q0 is None else q0, (*batch, 6)).reshape(-1, 6)
    ref = np.where(np.isfinite(ref), ref, robot.home)
    q_out = np.full((n, 6), np.nan)
    status = np.full(n, Status.NOT_CONVERGED, dtype=np.int8)
    status[~valid] = Status.INVALID
    todo = np.flatnonzero(valid)
    outside = np.zeros(n, dtype=bool)
    spread = spread_starts(robot)
    starts = [None] + [(s, flip) for s in spread for flip in (False, True)]
    opts = dict(tol_mm=tol_mm, tol_rad=tol_rad, max_iter=max_iter)
    for start in starts:
        if todo.size == 0:
            break
        q_init = ref[todo] if start is None else _facing(robot, Tt[todo], *start)
        q, ok = levenberg_marquardt(robot, Tt[todo], q_init, **opts)
        st = np.where(ok, Status.OK, Status.NOT_CONVERGED).astype(np.int8)
        q_lim, st_lim = apply_limits(robot, wrap_angle(q)[:, None, :], st[:, None], ref[todo])
        solved = st_lim[:, 0] == Status.OK
        outside[todo[ok & ~solved]] = True
        q_out[todo[solved]] = q_lim[solved, 0]
        status[todo[solved]] = Status.OK
        todo = todo[~solved]
    status[todo[outside[todo]]] = Status.JOINT_LIMIT
    status[todo[_beyond_reach(robot, Tt[todo])]] = Status.UNREACHABLE
    return IKResult(
        q=q_out.reshape(*batch, 6),
        status=status.reshape(batch),
        branch=np.full(batch, -1, dtype=np.int8),
    )
