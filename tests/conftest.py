"""Shared fixtures: presets and seeded random reachable configurations."""

from __future__ import annotations

import numpy as np
import pytest

from stiffmap.robot import Robot, presets


@pytest.fixture(params=presets())
def preset_robot(request: pytest.FixtureRequest) -> Robot:
    return Robot.preset(request.param)


@pytest.fixture
def nachi() -> Robot:
    return Robot.preset("nachi-sc300f-02")


def random_configurations(robot: Robot, n: int, seed: int = 0, margin: float = 0.05) -> np.ndarray:
    """``(n, 6)`` joint vectors within limits, away from the wrist singularity."""
    rng = np.random.default_rng(seed)
    lo, hi = robot.joint_limits[:, 0] + margin, robot.joint_limits[:, 1] - margin
    q = rng.uniform(lo, hi, size=(4 * n, 6))
    theta5 = q[:, 4] + robot.theta_offset[4]
    q = q[np.abs(np.sin(theta5)) > 0.05]
    return q[:n]
