"""Mirror compensation of a placed path: the commanded poses whose loaded poses are nominal.

Under the wrench ``w`` applied to the robot at the TCP (base frame; see
:mod:`stiffmap.reference.loads` and :mod:`stiffmap.paths.processload`), the joints deflect
by ``Δq = Kq⁻¹ J(q)ᵀ w`` and the TCP by ``δ = J Δq = C(q) w`` (``C = J Kq⁻¹ Jᵀ``, or
``J (Kq − K_g)⁻¹ Jᵀ`` with the geometric stiffness), translation mm and a small rotation
vector rad, base frame. The loaded pose of a commanded pose ``x_c`` is
``L(x_c) = (p_c + δ_t, exp([δ_r]) R_c)`` with ``δ`` evaluated at the joints of ``x_c``.
:func:`compensate` solves ``L(x_c) = x_nominal`` at every path point by the fixed-point
iteration ``p_c ← p_n − δ_t(x_c)``, ``R_c ← exp(−[δ_r(x_c)]) R_n``, which converges because
``δ`` changes little with the pose. The wrench is that of the loaded pose, the nominal one.

Every point keeps its row: a point whose commanded pose is unreachable, outside the joint
limits or not converged carries that status and NaN values; a singular one carries
``SINGULAR`` with its (finite) values.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stiffmap.engine.kinematics import ik
from stiffmap.errors import InputError
from stiffmap.model.robot import Robot, require_robot
from stiffmap.model.rotations import matrix_from_rotvec, rotvec_from_matrix
from stiffmap.paths.placement import Placement, tcp_poses
from stiffmap.paths.processload import PathLoad, PointLoads, path_frames
from stiffmap.paths.toolpath import Toolpath
from stiffmap.reference.ik import ik_path
from stiffmap.reference.kinematics import fk, jacobian
from stiffmap.reference.loads import ToolLoad
from stiffmap.reference.stiffness import (
    DEFAULT_LENGTH_MM,
    SINGULAR_COND,
    compliance,
    condition_number,
    geometric_stiffness,
)
from stiffmap.status import Status
from stiffmap.study.toolaxis import tool_rotation

__all__ = ["Compensation", "compensate", "loaded_pose", "pose_error"]

TOL_MM = 1e-9
"""Default convergence tolerance of the model residual, mm (and ``TOL_MM * 1e-3`` rad)."""
MAX_ITER = 50


def pose_error(T_target: ArrayLike, T: ArrayLike) -> NDArray[np.float64]:
    """``(..., 6)`` error of poses ``T`` towards ``T_target`` (``(..., 4, 4)`` each), base
    frame: ``p_target − p`` (mm) and the rotation vector of ``R_target Rᵀ`` (rad)."""
    T_target, T = np.asarray(T_target, float), np.asarray(T, float)
    dp = T_target[..., :3, 3] - T[..., :3, 3]
    Re = T_target[..., :3, :3] @ np.swapaxes(T[..., :3, :3], -1, -2)
    rv = rotvec_from_matrix(Re)
    return np.concatenate([dp, rv], axis=-1)


def _displace(T: NDArray, d: NDArray) -> NDArray:
    """Poses ``T (N, 4, 4)`` moved by ``d (N, 6)``: ``p + d_t``, ``exp([d_r]) R``."""
    out = T.copy()
    out[:, :3, 3] += d[:, :3]
    out[:, :3, :3] = matrix_from_rotvec(d[:, 3:]) @ T[:, :3, :3]
    return out


def loaded_pose(T_commanded: ArrayLike, deflection: ArrayLike) -> NDArray[np.float64]:
    """``(N, 4, 4)`` the loaded poses ``L = (p + δ_t, exp([δ_r]) R)`` of commanded poses
    ``(N, 4, 4)`` under deflections ``δ (N, 6)`` (mm, rad, base frame)."""
    return _displace(np.asarray(T_commanded, float), np.asarray(deflection, float))


@dataclass(frozen=True, eq=False)
class Compensation:
    """What :func:`compensate` found, one row per path point (N points, path order).

    All poses are ``T_base_tcp`` in the robot's base frame, mm; 6-vectors are
    ``(x, y, z)`` mm and a small rotation vector ``(rx, ry, rz)`` rad, base frame.

    Attributes
    ----------
    nominal
        ``(N, 4, 4)`` the poses the path asks for.
    commanded
        ``(N, 4, 4)`` the poses to command; NaN where the status is worse than SINGULAR.
    q
        ``(N, 6)`` DH joints of the commanded poses, rad; NaN likewise.
    status
        ``(N,)`` :class:`~stiffmap.status.Status` codes (int8): the worst of the nominal and
        the commanded pose.
    wrench
        ``(N, 6)`` load applied to the robot at the TCP, base frame, N and N·mm.
    deflection
        ``(N, 6)`` predicted deflection at the nominal pose, before compensation.
    residual
        ``(N, 6)`` ``x_nominal ⊖ L(x_commanded)`` under the linear model (:func:`pose_error`).
    nonlinear
        ``(N, 6)`` ``x_nominal ⊖ FK(q + Kq⁻¹ Jᵀ w)``: the joints deflected, the chain moved
        exactly (the linearisation error of the model; without the geometric stiffness).
    iterations
        Fixed-point iterations used.
    """

    nominal: NDArray[np.float64]
    commanded: NDArray[np.float64]
    q: NDArray[np.float64]
    status: NDArray[np.int8]
    wrench: NDArray[np.float64]
    deflection: NDArray[np.float64]
    residual: NDArray[np.float64]
    nonlinear: NDArray[np.float64]
    iterations: int
    placement: Placement
    toolpath: Toolpath

    @property
    def usable(self) -> NDArray[np.bool_]:
        """``(N,)`` True where the point was compensated (OK or SINGULAR)."""
        return self.status <= Status.SINGULAR

    def in_part(self, T: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
        """Positions ``(N, 3)`` mm and tool axes ``(N, 3)`` of base-frame poses in the part
        (path local) frame."""
        T_path_base = np.linalg.inv(self.placement.T_base_path)
        local = T_path_base @ T
        return local[:, :3, 3], local[:, :3, 2]


def _deflection(
    robot: Robot,
    q: NDArray,
    wrench: NDArray,
    load: ToolLoad | None,
    extra: NDArray,
    geometric: bool,
) -> tuple[NDArray, NDArray]:
    """``δ = C(q) w`` ``(N, 6)`` and the condition number of the scaled Jacobian ``(N,)``."""
    J = jacobian(robot, q)
    Kg = None
    if geometric:
        Kg = geometric_stiffness(robot, q, extra)
        if load is not None:
            Kg = Kg + geometric_stiffness(robot, q, load)
    C = compliance(J, robot.joint_stiffness, Kg)
    return np.einsum("nij,nj->ni", C, wrench), condition_number(J, DEFAULT_LENGTH_MM)


def compensate(
    robot: Robot,
    toolpath: Toolpath,
    placement: Placement,
    load: ToolLoad | None = None,
    *,
    path_load: PathLoad | None = None,
    point_loads: PointLoads | None = None,
    branch: str | None = None,
    tool_angle: ArrayLike = 0.0,
    geometric: bool = False,
    tol_mm: float = TOL_MM,
    max_iter: int = MAX_ITER,
) -> Compensation:
    """Commanded poses of every path point so that the loaded TCP lands on the nominal one.

    Parameters
    ----------
    robot
        The robot.
    toolpath
        The path (local frame, mm); every point is compensated, not only the turning points.
    placement
        Where the path is placed in the base frame.
    load
        The tool's weight and a constant process wrench in the base frame.
    path_load
        A process wrench in the moving path frame
        (:class:`~stiffmap.paths.processload.PathLoad`).
    point_loads
        One wrench per point (:class:`~stiffmap.paths.processload.PointLoads`).
    branch
        IK branch (``None``: nearest the previous point).
    tool_angle
        Turn of the tool about its axis, rad, scalar or ``(N,)``: the nominal orientation is
        ``TOOL_DOWN · Rz(γ)`` (:func:`stiffmap.study.toolaxis.tool_rotation`).
    geometric
        Add the load's geometric stiffness to ``C``
        (:func:`stiffmap.reference.stiffness.compliance`).
    tol_mm
        Convergence of the model residual, mm; rotations to ``tol_mm * 1e-3`` rad.
    max_iter
        Iterations before a point is ``NOT_CONVERGED``.

    Returns
    -------
    Compensation
    """
    require_robot(robot)
    if point_loads is not None and len(point_loads.wrench) != len(toolpath.points):
        raise InputError(
            point_loads.source, None,
            f"expected {len(toolpath.points)} rows (one per path point), got "
            f"{len(point_loads.wrench)}",
        )  # fmt: skip
    n = len(toolpath.points)
    gamma = np.broadcast_to(np.asarray(tool_angle, dtype=float), (n,))
    T_nom = tcp_poses(placement.place(toolpath.points), tool_rotation(gamma))
    frames = path_frames(toolpath, placement, T_nom)
    extra = np.zeros((n, 6))
    if path_load is not None:
        extra += path_load.wrench(frames)
    if point_loads is not None:
        extra += point_loads.in_base(placement, frames, T_nom)
    wrench = extra + (load.wrench(T_nom) if load is not None else 0.0)

    nominal_ik = ik_path(robot, T_nom, branch=branch)
    status = nominal_ik.status.copy()
    q = nominal_ik.q.copy()
    usable = status <= Status.SINGULAR
    d0 = np.full((n, 6), np.nan)
    d, cond = _deflection(robot, q[usable], wrench[usable], load, extra[usable], geometric)
    d0[usable] = d
    sing = np.zeros(n, bool)
    sing[usable] = ~(cond <= SINGULAR_COND)
    status[sing & (status == Status.OK)] = Status.SINGULAR

    T_cmd = T_nom.copy()
    delta = d0.copy()
    active = usable.copy()
    iterations = 0
    while active.any() and iterations < max_iter:
        iterations += 1
        rows = np.flatnonzero(active)
        T_cmd[rows] = _displace(T_nom[rows], -delta[rows])
        res = ik(robot, T_cmd[rows], branch=branch, q_prev=q[rows])
        bad = res.status > Status.SINGULAR
        status[rows[bad]] = res.status[bad]
        q[rows] = res.q
        good = rows[~bad]
        d, cond = _deflection(robot, q[good], wrench[good], load, extra[good], geometric)
        sing_now = ~(cond <= SINGULAR_COND)
        status[good[sing_now & (status[good] == Status.OK)]] = Status.SINGULAR
        err = pose_error(T_nom[good], _displace(T_cmd[good], d))
        done = (np.max(np.abs(err[:, :3]), axis=1) <= tol_mm) & (
            np.max(np.abs(err[:, 3:]), axis=1) <= tol_mm * 1e-3
        )
        delta[good] = d
        active[rows[bad]] = False
        active[good[done]] = False
    status[active] = Status.NOT_CONVERGED
    ok = status <= Status.SINGULAR
    q = np.where(ok[:, None], q, np.nan)
    T_cmd = np.where(ok[:, None, None], T_cmd, np.nan)
    d_final = np.where(ok[:, None], delta, np.nan)
    residual = np.full((n, 6), np.nan)
    nonlinear = np.full((n, 6), np.nan)
    if ok.any():
        residual[ok] = pose_error(T_nom[ok], _displace(T_cmd[ok], d_final[ok]))
        J = jacobian(robot, q[ok])
        dq = np.einsum("nji,nj->ni", J, wrench[ok]) / robot.joint_stiffness
        nonlinear[ok] = pose_error(T_nom[ok], fk(robot, q[ok] + dq))
    return Compensation(
        nominal=T_nom,
        commanded=T_cmd,
        q=q,
        status=status.astype(np.int8),
        wrench=wrench,
        deflection=d0,
        residual=residual,
        nonlinear=nonlinear,
        iterations=iterations,
        placement=placement,
        toolpath=toolpath,
    )
