"""Forward kinematics, Jacobians and IK (closed form or numeric), compiled and batched: the
fast twins of :mod:`stiffmap.reference.kinematics` and :mod:`stiffmap.reference.ik` (same
arguments, same results to rounding, tested against them).

Frames: poses are ``T_world_tcp`` in the robot's base ("world") frame, the frame
:attr:`stiffmap.model.robot.Robot.base` maps DH frame 0 into; lengths in mm, angles in rad.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from stiffmap.engine.kernels.ik import ik_stripe
from stiffmap.engine.kernels.kinematics import fk_stripe, jacobian_stripe
from stiffmap.engine.kernels.layout import switches
from stiffmap.engine.kernels.numeric import numeric_ik_stripe
from stiffmap.engine.launch import CHUNK_POSES, as_poses, as_q, chunks, kernel_array, launch, packed
from stiffmap.model.robot import require_robot
from stiffmap.reference.ik import IKResult, branch_mask
from stiffmap.reference.kinematics import Frame
from stiffmap.validate import real_array

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from stiffmap.model.robot import Robot

__all__ = ["fk", "ik", "jacobian"]


def fk(robot: Robot, q: ArrayLike, *, frames: bool = False) -> NDArray[np.float64]:
    """Forward kinematics, compiled; same result as :func:`stiffmap.reference.kinematics.fk`.

    Parameters
    ----------
    robot
        The robot.
    q
        ``(..., 6)`` DH joint variables, radians.
    frames
        If true, return every frame instead of the TCP only.

    Returns
    -------
    ndarray
        ``(..., 4, 4)`` TCP pose ``T_world_tcp`` (mm); with ``frames=True`` ``(..., 8, 4, 4)``: the
        base (identity), frames 1–6 of the DH chain, then the TCP.
    """
    require_robot(robot)
    q = as_q(q)
    batch = q.shape[:-1]
    flat = q.reshape(-1, 6)
    n_frames = 8 if frames else 1
    out = np.empty((flat.shape[0], n_frames, 4, 4))
    P = packed(robot)
    for lo in chunks(flat.shape[0], CHUNK_POSES):
        q_c = kernel_array(flat[lo : lo + CHUNK_POSES])
        launch(fk_stripe, len(q_c), P, q_c, out[lo:])
    return out.reshape(*batch, 8, 4, 4) if frames else out.reshape(*batch, 4, 4)


def jacobian(robot: Robot, q: ArrayLike, frame: Frame = "base") -> NDArray[np.float64]:
    """Geometric Jacobian of the TCP, compiled; same result as
    :func:`stiffmap.reference.kinematics.jacobian`.

    Parameters
    ----------
    robot
        The robot.
    q
        ``(..., 6)`` DH joint variables, radians.
    frame
        ``"base"``: the TCP's velocity in the base (world) frame, referred to the TCP
        (pinocchio's LOCAL_WORLD_ALIGNED); ``"tool"``: the same in the TCP frame,
        ``J_tool = blockdiag(Rᵀ, Rᵀ) · J_base`` with ``R`` the TCP rotation.

    Returns
    -------
    ndarray
        ``(..., 6, 6)``, rows ``(vx, vy, vz, ωx, ωy, ωz)``: translational rows mm/rad, rotational
        rows rad/rad.
    """
    require_robot(robot)
    if frame not in ("base", "tool"):
        raise ValueError(f"frame must be 'base' or 'tool', got {frame!r}")
    q = as_q(q)
    flat = q.reshape(-1, 6)
    out = np.empty((flat.shape[0], 6, 6))
    P = packed(robot)
    for lo in chunks(flat.shape[0], CHUNK_POSES):
        q_c = kernel_array(flat[lo : lo + CHUNK_POSES])
        launch(jacobian_stripe, len(q_c), P, q_c, out[lo:])
    J = out.reshape(*q.shape[:-1], 6, 6)
    if frame == "base":
        return J
    Rt = np.swapaxes(fk(robot, q)[..., :3, :3], -1, -2)
    return np.concatenate([Rt @ J[..., :3, :], Rt @ J[..., 3:, :]], axis=-2)


def ik(
    robot: Robot,
    T: ArrayLike,
    branch: str | None = None,
    q_prev: ArrayLike | None = None,
) -> IKResult:
    """Inverse kinematics of TCP poses, compiled; same result as :func:`stiffmap.reference.ik.ik`.

    The closed form for ortho-parallel arms with a spherical wrist: the eight solutions in the
    order of :data:`stiffmap.reference.ik.BRANCHES`, each joint modulo 2π within its limits (plus
    :data:`~stiffmap.reference.ik.LIMIT_SLACK`) nearest the reference, then among the allowed usable
    solutions OK before SINGULAR and the nearest; with none usable, the mildest allowed status.
    A robot without the closed form takes the compiled numeric IK
    (:mod:`stiffmap.engine.kernels.numeric`, the twin of :func:`stiffmap.reference.ik.ik_numeric`)
    from the reference, keeping solutions on the allowed branches (told from the joint values,
    :func:`stiffmap.reference.ik_numeric.branch_of`).

    Parameters
    ----------
    robot
        The robot.
    T
        ``(..., 4, 4)`` TCP poses ``T_world_tcp`` (mm).
    branch
        Branch name such as ``"front-up"`` (:func:`stiffmap.reference.ik.branch_mask`);
        ``None`` allows all eight.
    q_prev
        Reference configuration ``(..., 6)`` broadcast against the batch, radians; NaN entries
        and ``None`` mean the robot's home.

    Returns
    -------
    IKResult
        ``q (..., 6)`` rad (NaN where unusable), ``status (...)`` and ``branch (...)`` int8.
    """
    require_robot(robot)
    T = as_poses(T)
    batch = T.shape[:-2]
    mask = branch_mask(branch)
    flat = T.reshape(-1, 4, 4)
    n = flat.shape[0]
    if q_prev is None:
        ref = robot.home.reshape(1, 6).copy()
        shared = True
    else:
        r = real_array(q_prev, "q_prev")
        r = np.where(np.isfinite(r), r, robot.home)
        shared = r.shape[:-1] == () or all(s == 1 for s in r.shape[:-1])
        ref = r.reshape(1, 6) if shared else np.broadcast_to(r, (*batch, 6)).reshape(-1, 6)
    q = np.empty((n, 6))
    status = np.empty(n, dtype=np.int8)
    br = np.empty(n, dtype=np.int8)
    P = packed(robot)
    family, _, _, polish = switches(robot, geometric=False, fast=False)
    for lo in chunks(n, CHUNK_POSES):
        hi = min(n, lo + CHUNK_POSES)
        ref_c = ref if shared else kernel_array(ref[lo:hi])
        T_c = kernel_array(flat[lo:hi])
        out = (q[lo:hi], status[lo:hi], br[lo:hi])
        if not robot.closed_form:
            launch(numeric_ik_stripe, hi - lo, P, T_c, ref_c, mask, *out)
            continue
        launch(ik_stripe, hi - lo, P, family, polish, T_c, mask, ref_c, *out)
    return IKResult(q=q.reshape(*batch, 6), status=status.reshape(batch), branch=br.reshape(batch))
