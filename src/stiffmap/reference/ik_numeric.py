"""Numeric IK for any 6R DH arm: Levenberg–Marquardt with adaptive damping and restarts.

A pose whose wrist point lies outside the arm's reach (:func:`beyond_reach`, a proven bound) is
``UNREACHABLE`` at once. Every other pose is solved from a sequence of starts, the first that
converges within the joint limits winning:

1. the reference configuration (``q0``: the previous point along a path, else the robot's
   home), so that a path continues on the configuration it started with;
2. :data:`N_SPREAD` fixed starts spread over joint space (a seeded draw within the limits,
   the same for every pose and independent of home), each with joint 1 turned to face the
   target (both ways), which puts the arm in the right half-space whatever the start.

Every start runs the batched Levenberg–Marquardt iteration
``(JᵀJ + λ diag(JᵀJ) + λ μ I) Δq = Jᵀ e`` on the error ``e`` (position scaled by the arm's
reach, rotation vector), with λ divided by 3 after a step that lowers ``|e|`` and multiplied
by 10 (the step undone) after one that does not; a start is given up when λ reaches its cap
:data:`LAMBDA_MAX` (eleven failed steps in a row from the first λ: the iteration has stalled).
A pose is given up only when every start fails, with status ``JOINT_LIMIT`` when some start
converged only outside the limits, else ``NOT_CONVERGED``.

For a given reference the result does not depend on the robot's home. The compiled twin is
``stiffmap.engine.kernels.numeric``, step for step.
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

__all__ = [
    "LAMBDA_MAX",
    "LAMBDA_MIN",
    "MAX_ITER",
    "N_SPREAD",
    "REACH_SLACK",
    "TOL_MM",
    "TOL_RAD",
    "beyond_reach",
    "branch_of",
    "levenberg_marquardt",
    "reach_limits",
    "solve",
    "spread_starts",
    "wrist_points",
]

#: Fixed joint-space starts tried after the reference (each both ways round joint 1).
N_SPREAD = 16
_SPREAD_SEED = 2016
#: The damping's bounds; a start whose λ reaches ``LAMBDA_MAX`` has stalled and is given up.
LAMBDA_MIN = 1e-12
LAMBDA_MAX = 1e8
#: The convergence tolerances (mm on the position, rad on the rotation vector) and the steps
#: of a start: the defaults of :func:`solve`.
TOL_MM = 1e-9
TOL_RAD = 1e-10
MAX_ITER = 100
#: Relative slack of :func:`beyond_reach` (1e-9 of the bound: far above the tolerances of a
#: converged solution, 1e-9 mm and 1e-10 rad, carried to the wrist point).
REACH_SLACK = 1e-9


def _pair_span(robot: Robot, i: int) -> tuple[float, float]:
    """Least and greatest distance, mm, from ``o_{i−1}`` to ``o_{i+1}`` (DH rows ``i``, ``i + 1``,
    1-based), over all joint values (see :func:`reach_limits`)."""
    d0, d1 = robot.d[i - 1], robot.d[i]
    a0, a1 = robot.a[i - 1], robot.a[i]
    alpha = robot.alpha[i - 1]
    mid = d0 * d0 + a0 * a0 + d1 * d1 + a1 * a1 + 2.0 * d0 * d1 * np.cos(alpha)
    swing = 2.0 * abs(a1) * np.hypot(a0, d0 * np.sin(alpha))
    return float(np.sqrt(max(mid - swing, 0.0))), float(np.sqrt(mid + swing))


def reach_limits(robot: Robot) -> tuple[float, float]:
    """``(inner, outer)``, mm: bounds of the distance between the origins ``o1`` and ``o5`` of
    DH frames 1 and 5 over all joint values.

    Proof. Rows ``i`` and ``i + 1`` move the origin from ``o_{i−1}`` to ``o_{i+1}`` by, in frame
    ``i − 1``, ``v = d_i e_z + Rz(θ_i) w`` with ``w = a_i e_x + Rx(α_i) s`` and ``s = d_{i+1} e_z +
    Rz(θ_{i+1}) a_{i+1} e_x`` (``A = Rz(θ) Tz(d) Tx(a) Rx(α)``). ``Rz(θ_i)`` keeps the norm and
    the z component, so ``|v|² = d_i² + |w|² + 2 d_i w_z`` for every ``θ_i``, and with ``s =
    (a_{i+1} cos θ_{i+1}, a_{i+1} sin θ_{i+1}, d_{i+1})``

        |v|² = d_i² + a_i² + d_{i+1}² + a_{i+1}² + 2 d_i d_{i+1} cos α_i
               + 2 a_{i+1} (a_i cos θ_{i+1} + d_i sin α_i sin θ_{i+1}),

    whose least and greatest values over ``θ_{i+1}`` take ``∓ 2 |a_{i+1}| |(a_i, d_i sin α_i)|``
    (:func:`_pair_span`). So ``|o3 − o1|`` lies in ``[m₂₃, M₂₃]`` and ``|o5 − o3|`` in
    ``[m₄₅, M₄₅]``, and by the triangle inequality ``|o5 − o1| ≤ M₂₃ + M₄₅`` and ``≥ max(0,
    m₂₃ − M₄₅, m₄₅ − M₂₃)``."""
    low_a, high_a = _pair_span(robot, 2)
    low_b, high_b = _pair_span(robot, 4)
    return max(0.0, low_a - high_b, low_b - high_a), high_a + high_b


def wrist_points(robot: Robot, T: NDArray) -> NDArray:
    """``(..., 3)`` the origin ``o5`` of DH frame 5 (mm, DH frame 0) that every solution of
    the TCP poses ``T (..., 4, 4)`` shares.

    The flange pose ``T06 = base⁻¹ · T · tool⁻¹`` fixes ``o6`` and ``x6``, and the axis of joint
    6, ``z5 = R06 · Rx(α6)ᵀ · e_z = R06 · (0, sin α6, cos α6)`` (row 6 is
    ``Rz(θ6) Tz(d6) Tx(a6) Rx(α6)``, and ``Rz(θ6)`` keeps ``e_z``); so
    ``o5 = o6 − d6 z5 − a6 x6`` whatever ``θ6``."""
    T06 = robot.base_inv @ T @ np.linalg.inv(robot.tool)
    R, o6 = T06[..., :3, :3], T06[..., :3, 3]
    z5 = R @ np.array([0.0, np.sin(robot.alpha[5]), np.cos(robot.alpha[5])])
    return o6 - robot.d[5] * z5 - robot.a[5] * R[..., :, 0]


def beyond_reach(robot: Robot, T: NDArray) -> NDArray[np.bool_]:
    """``(...)`` True where the TCP pose ``T (..., 4, 4)`` is provably out of reach: no joint
    values put ``o5`` (:func:`wrist_points`) there.

    ``o1`` runs over the circle of radius ``|a1|`` about axis 1 at height ``d1``, so the
    distance from ``o5`` (at ``ρ`` from the axis, ``h`` above ``d1``) to ``o1`` lies between
    ``√((ρ − |a1|)² + h²)`` and ``√((ρ + |a1|)² + h²)``; the pose is out of reach when the first
    exceeds the outer bound of :func:`reach_limits` or the second falls short of the inner one
    (each by :data:`REACH_SLACK` of the outer bound)."""
    inner, outer = reach_limits(robot)
    p = wrist_points(robot, T)
    rho = np.hypot(p[..., 0], p[..., 1])
    h = p[..., 2] - robot.d[0]
    a1 = abs(robot.a[0])
    slack = REACH_SLACK * outer
    near = np.hypot(rho - a1, h)
    far = np.hypot(rho + a1, h)
    return (near > outer + slack) | (far < inner - slack)


def branch_of(robot: Robot, q: NDArray) -> NDArray[np.int8]:
    """``(...)`` the branch of joint values ``q (..., 6)``, an index into
    :data:`stiffmap.reference.ik.BRANCHES`, told from the arm's frames as the closed form names
    its solutions (``reference.ik``'s module docstring), for any arm:

    * shoulder ``back`` when ``x1`` points away from the wrist point ``o5`` seen from above
      (``x1 · (o5 − o0) < 0``);
    * elbow ``down`` when the elbow ``o2`` lies below the line from the shoulder ``o1`` to
      ``o5``: ``side · ((o5 − o1) × (o2 − o1)) · z1 < 0``, ``side`` the sign of ``sin α1 · x1 ·
      (o5 − o1)`` (``+1`` at 0);
    * wrist ``flip`` when ``sin θ5 < 0`` (DH angle).

    On an ortho-parallel arm with a spherical wrist this is the closed form's own labelling of
    its eight solutions (tested)."""
    F = fk(robot, q, frames=True)  # (..., 8, 4, 4): base, DH frames 1-6, TCP
    o0, o1, o2, o5 = (F[..., i, :3, 3] for i in (0, 1, 2, 5))
    x1, z1 = F[..., 1, :3, 0], F[..., 1, :3, 2]
    w = o5 - o1
    back = np.einsum("...i,...i", x1, o5 - o0) < 0
    side = np.where(np.sin(robot.alpha[0]) * np.einsum("...i,...i", x1, w) >= 0, 1.0, -1.0)
    down = side * np.einsum("...i,...i", np.cross(w, o2 - o1), z1) < 0
    flip = np.sin(q[..., 4] + robot.theta_offset[4]) < 0
    return (4 * back + 2 * down + flip).astype(np.int8)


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
    ``q (n, 6)`` (radians, unwrapped) and ``converged (n,)``. A pose stops when it converges
    or when its λ reaches :data:`LAMBDA_MAX` (stalled)."""
    q = q.copy()
    n = len(q)
    scale = np.array([1.0 / robot.reach] * 3 + [1.0] * 3)
    lam = np.full(n, 1e-3)
    e = pose_error(T, fk(robot, q))
    done = _converged(e, tol_mm, tol_rad)
    stalled = np.zeros(n, dtype=bool)
    cost = np.sum((e * scale) ** 2, axis=-1)
    for _ in range(max_iter):
        act = np.flatnonzero(~done & ~stalled)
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
            better, np.maximum(lam[act] / 3.0, LAMBDA_MIN), np.minimum(lam[act] * 10, LAMBDA_MAX)
        )
        stalled[act] = lam[act] >= LAMBDA_MAX
        done[good] = _converged(e_new[better], tol_mm, tol_rad)
    return q, done


def solve(
    robot: Robot,
    T: ArrayLike,
    q0: ArrayLike | None = None,
    *,
    tol_mm: float = TOL_MM,
    tol_rad: float = TOL_RAD,
    max_iter: int = MAX_ITER,
    mask: NDArray[np.bool_] | None = None,
) -> IKResult:
    """IK of TCP poses ``T (..., 4, 4)`` (mm) from the reference ``q0 (..., 6)`` (radians,
    default home; NaN entries mean home) and then the spread starts (see the module
    docstring). Each joint of a solution is taken modulo 2π within its limits nearest the
    reference. With ``mask (8,)`` (``reference.ik.branch_mask``) a start's solution counts only
    on an allowed branch (:func:`branch_of`); a pose solved on none is ``NOT_CONVERGED`` (or
    ``JOINT_LIMIT``). Returns ``q (..., 6)`` (NaN unless OK), ``status (...)`` and ``branch
    (...)`` (:func:`branch_of`, −1 unless OK)."""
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
    far = valid & beyond_reach(robot, Tt)
    status[far] = Status.UNREACHABLE
    todo = np.flatnonzero(valid & ~far)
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
        if mask is not None:
            solved[solved] = mask[branch_of(robot, q_lim[solved, 0])]
        q_out[todo[solved]] = q_lim[solved, 0]
        status[todo[solved]] = Status.OK
        todo = todo[~solved]
    status[todo[outside[todo]]] = Status.JOINT_LIMIT
    branch = np.full(n, -1, dtype=np.int8)
    done = status == Status.OK
    branch[done] = branch_of(robot, q_out[done])
    return IKResult(
        q=q_out.reshape(*batch, 6), status=status.reshape(batch), branch=branch.reshape(batch)
    )
