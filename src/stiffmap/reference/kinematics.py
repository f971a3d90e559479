"""Batched forward kinematics and geometric Jacobians of DH robots (mm, radians).

Every function takes joint vectors ``q`` of any leading shape ``(..., 6)``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np

from stiffmap.model.robot import require_robot
from stiffmap.model.rotations import transform_from_dh
from stiffmap.validate import real_array

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from stiffmap.model.robot import Robot

__all__ = ["fk", "jacobian"]

Frame = Literal["base", "tool"]


def _link_matrices(robot: Robot, q: NDArray) -> NDArray:
    """``A_1 … A_6`` stacked: ``(..., 6, 4, 4)``."""
    if q.shape[-1:] != (6,):
        raise ValueError(f"q must have shape (..., 6), got {q.shape}")
    return transform_from_dh(q + robot.theta_offset, robot.d, robot.a, robot.alpha)


def fk(robot: Robot, q: ArrayLike, *, frames: bool = False) -> NDArray:
    """Forward kinematics in the robot's base frame.

    Parameters
    ----------
    robot
        The robot.
    q
        ``(..., 6)`` DH joint variables in radians.
    frames
        If true, return every frame instead of the TCP only.

    Returns
    -------
    ``(..., 4, 4)`` TCP pose ``T_world_tcp`` (translation in mm); with ``frames=True``,
    ``(..., 8, 4, 4)``: DH frame 0 (the robot's ``base``, identity unless the robot has one),
    frames 1–6 of the DH chain, then the TCP. Joint ``i`` (1-based) turns about the z axis of
    frame ``i − 1``. Everything is in the robot's base (world) frame:
    ``T = base · A_1 ⋯ A_6 · tool``.
    """
    require_robot(robot)
    q = real_array(q, "q")
    links = _link_matrices(robot, q)
    out = np.empty((*q.shape[:-1], 8, 4, 4))
    out[..., 0, :, :] = robot.base
    for i in range(6):
        out[..., i + 1, :, :] = out[..., i, :, :] @ links[..., i, :, :]
    out[..., 7, :, :] = out[..., 6, :, :] @ robot.tool
    return out if frames else out[..., 7, :, :]


def jacobian(robot: Robot, q: ArrayLike, frame: Frame = "base") -> NDArray:
    """Geometric Jacobian of the TCP, rows ``(vx, vy, vz, ωx, ωy, ωz)`` (the paper's eq. 8).

    Parameters
    ----------
    robot
        The robot.
    q
        ``(..., 6)`` DH joint variables in radians.
    frame
        ``"base"``: TCP velocity expressed in the base (world) frame, referred to the TCP
        (pinocchio's LOCAL_WORLD_ALIGNED; cross-product construction on the frames of
        :func:`fk`, which start at the robot's ``base``, ``T_world_dh0``).
        ``"tool"``: relative to the TCP frame, by Paul's method (the paper's eq. 21), from
        ``^{i-1}T_tcp = A_i ⋯ A_6 · tool``. The two satisfy
        ``J_base = blockdiag(R, R) · J_tool`` with ``R`` the TCP rotation (in the world);
        ``J_tool`` does not depend on the base.

    Returns
    -------
    ``(..., 6, 6)``; translational rows in mm/rad, rotational rows in rad/rad.
    """
    require_robot(robot)
    q = real_array(q, "q")
    if frame == "base":
        frames = fk(robot, q, frames=True)
        z = frames[..., :6, :3, 2]  # (..., 6, 3) joint axes
        o = frames[..., :6, :3, 3]  # (..., 6, 3) points on the axes
        p = frames[..., 7:8, :3, 3]  # (..., 1, 3) TCP
        jv = np.cross(z, p - o)
        return np.concatenate([np.swapaxes(jv, -1, -2), np.swapaxes(z, -1, -2)], axis=-2)
    if frame == "tool":
        links = _link_matrices(robot, q)
        tail = np.broadcast_to(robot.tool, (*q.shape[:-1], 4, 4)).copy()
        cols = [None] * 6
        for i in range(5, -1, -1):
            tail = links[..., i, :, :] @ tail  # ^{i}T_tcp in frame i-1 (1-based i+1)
            n, o_, a_, p = (tail[..., :3, k] for k in range(4))
            cols[i] = np.stack(
                [
                    -n[..., 0] * p[..., 1] + n[..., 1] * p[..., 0],
                    -o_[..., 0] * p[..., 1] + o_[..., 1] * p[..., 0],
                    -a_[..., 0] * p[..., 1] + a_[..., 1] * p[..., 0],
                    n[..., 2],
                    o_[..., 2],
                    a_[..., 2],
                ],
                axis=-1,
            )
        return np.stack(cols, axis=-1)
    raise ValueError(f"frame must be 'base' or 'tool', got {frame!r}")
