"""Hand routes for tests: the index of a path at a placement from the NumPy reference modules
only, the placement itself done by complex multiplication (not by stiffmap.paths)."""

from __future__ import annotations

import math

import numpy as np

from stiffmap.model.robot import Robot
from stiffmap.model.rotations import matrix_from_axis_angle
from stiffmap.paths.placement import TOOL_DOWN
from stiffmap.reference.ik import ik_path
from stiffmap.reference.kinematics import jacobian
from stiffmap.reference.stiffness import cartesian_stiffness, paper_index


def by_hand(
    robot: Robot, points: np.ndarray, at: list[float], angle_deg: float, tool_deg: float
) -> tuple[np.ndarray, np.ndarray]:
    """Per-point paper index and controller joints (deg) at one placement: the points turned
    about z by complex multiplication, the tool TOOL_DOWN then turned about its own z, the
    NumPy IK, J, K = J⁻ᵀ Kq J⁻¹ and the index."""
    w = (points[:, 0] + 1j * points[:, 1]) * np.exp(1j * math.radians(angle_deg))
    xyz = np.column_stack([w.real, w.imag, points[:, 2]]) + at
    T = np.tile(np.eye(4), (len(points), 1, 1))
    T[:, :3, :3] = TOOL_DOWN @ matrix_from_axis_angle([0.0, 0.0, 1.0], math.radians(tool_deg))
    T[:, :3, 3] = xyz
    sol = ik_path(robot, T, branch="front-up")
    assert sol.ok.all()
    K = cartesian_stiffness(jacobian(robot, sol.q), robot.joint_stiffness).K
    return paper_index(K), robot.controller_from_joints(sol.q)
