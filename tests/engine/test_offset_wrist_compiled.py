"""Compiled offset-wrist IK and pipeline against the NumPy reference."""

from __future__ import annotations

import numpy as np
import pytest

from offset_wrist_arms import ROBOTS
from stiffmap import engine
from stiffmap.engine.evaluate import evaluate_poses
from stiffmap.model.robot import Robot
from stiffmap.reference.ik import ik
from stiffmap.reference.kinematics import fk
from stiffmap.reference.pipeline import evaluate_poses_reference


@pytest.mark.parametrize("robot", ROBOTS[:3], ids=lambda r: r.name)
def test_compiled_equals_reference(robot: Robot) -> None:
    q = np.random.default_rng(5).uniform(-np.pi, np.pi, (3000, 6))
    T = fk(robot, q)
    for branch in (None, "front-up", "back-down-flip", "up-flip"):
        ref = np.random.default_rng(6).uniform(-1, 1, (3000, 6))
        want = ik(robot, T, branch=branch, q_prev=ref)
        got = engine.ik(robot, T, branch=branch, q_prev=ref)
        np.testing.assert_array_equal(got.status, want.status)
        np.testing.assert_array_equal(got.branch, want.branch)
        np.testing.assert_allclose(got.q, want.q, atol=1e-9, equal_nan=True)
    for branch in (None, "front-up"):
        v, s = evaluate_poses(robot, T, branch=branch)
        v_ref, s_ref = evaluate_poses_reference(robot, T, branch=branch)
        np.testing.assert_array_equal(s, s_ref)
        np.testing.assert_allclose(v, v_ref, rtol=1e-9, equal_nan=True)
