"""The numeric IK (Levenberg–Marquardt with restarts) on an arm without a closed form."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from stiffmap.model.robot import Robot
from stiffmap.reference.ik import ik_numeric, ik_path
from stiffmap.reference.ik_numeric import beyond_reach, reach_limits, wrist_points
from stiffmap.reference.kinematics import fk
from stiffmap.status import Status


def _reproduces(robot: Robot, q: np.ndarray, T: np.ndarray) -> None:
    T_q = fk(robot, q)
    assert np.max(np.abs(T_q[..., :3, 3] - T[..., :3, 3])) < 1e-6  # mm
    assert np.max(np.abs(T_q[..., :3, :3] - T[..., :3, :3])) < 1e-9


def test_random_reachable_poses_from_home(bent: Robot) -> None:
    assert not bent.closed_form
    lo, hi = bent.joint_limits.T
    q = np.random.default_rng(11).uniform(lo, hi, (10_000, 6))
    T = fk(bent, q)
    res = ik_numeric(bent, T)
    assert res.ok.mean() >= 0.999
    _reproduces(bent, res.q[res.ok], T[res.ok])
    assert np.all(bent.within_limits(res.q[res.ok]))


def test_paths_are_solved_throughout(bent: Robot) -> None:
    rng = np.random.default_rng(12)
    lo, hi = bent.joint_limits.T
    ends = rng.uniform(lo + 0.3, hi - 0.3, (20, 2, 6))
    t = np.linspace(0.0, 1.0, 40)[:, None]
    q = ends[:, :1, :] * (1 - t) + ends[:, 1:, :] * t  # (20, 40, 6) straight joint moves
    T = fk(bent, q)
    res = ik_path(bent, T)
    assert res.ok.all()
    _reproduces(bent, res.q, T)
    # Path continuation: started on the path's own configuration, the solution follows it.
    follow = ik_path(bent, T, q_start=q[:, 0])
    assert follow.ok.all()
    gap = np.abs(np.mod(follow.q - q + np.pi, 2 * np.pi) - np.pi)
    # (a straight joint move may pass near a singularity, where two solutions meet)
    assert np.mean(np.max(gap, axis=-1) < 1e-6) > 0.95


def test_results_do_not_depend_on_home(bent: Robot) -> None:
    lo, hi = bent.joint_limits.T
    q = np.random.default_rng(13).uniform(lo, hi, (500, 6))
    T = fk(bent, q)
    reference = np.random.default_rng(14).uniform(-1.0, 1.0, 6)
    results = [
        ik_numeric(replace(bent, home=home), T, q0=reference)
        for home in (bent.home, np.zeros(6), np.array([2.0, -1.0, 2.5, 1.0, -2.0, 3.0]))
    ]
    for other in results[1:]:
        np.testing.assert_array_equal(other.status, results[0].status)
        np.testing.assert_array_equal(other.q, results[0].q)
    assert results[0].ok.all()
    # From home itself (the default reference) every home still solves every pose.
    for home in (np.zeros(6), np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0]) + np.pi / 2):
        res = ik_numeric(replace(bent, home=home), T)
        assert res.ok.all()
        _reproduces(bent, res.q, T)


def _tool_down_above_axis_1(robot: Robot, height: float) -> np.ndarray:
    """A tool-down pose whose wrist point o5 is ``height`` mm above the point ``d1`` up axis
    1, beside it by ``a1`` (the nearest point of o1's circle): its distance from o1 is
    ``height``."""
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = [robot.a[0], 0.0, robot.d[0] + height - robot.d[5]]
    return T


def test_failures_say_why(bent: Robot) -> None:
    T = fk(bent, np.zeros(6))
    inner, outer = reach_limits(bent)
    # Rows 2-3 and 4-5 by hand: √(30² + 500² + 80² + 2·80·√(500² + (30 sin 5°)²)) and
    # √(500² + 10² + 20²) (a5 = 0, cos α4 = 0).
    high = np.sqrt(30**2 + 500**2 + 80**2 + 160 * np.hypot(500, 30 * np.sin(np.radians(5))))
    low = np.sqrt(30**2 + 500**2 + 80**2 - 160 * np.hypot(500, 30 * np.sin(np.radians(5))))
    arm = np.sqrt(500**2 + 10**2 + 20**2)
    assert outer == pytest.approx(high + arm, rel=1e-12) and outer < 1101.0
    assert inner == max(0.0, low - arm)
    np.testing.assert_allclose(wrist_points(bent, _tool_down_above_axis_1(bent, 700.0)),
                               [bent.a[0], 0.0, bent.d[0] + 700.0])  # fmt: skip
    far = T.copy()
    far[0, 3] += 2.0 * outer
    assert ik_numeric(bent, far).status == Status.UNREACHABLE
    # Just beyond the bound (by 1 mm; once "not converged" after every start): at once.
    assert ik_numeric(bent, _tool_down_above_axis_1(bent, outer + 1.0)).status == (
        Status.UNREACHABLE
    )
    # Within the bound but out of the arm's true reach: every start fails, not shown.
    gap = _tool_down_above_axis_1(bent, outer - 20.0)
    assert ik_numeric(bent, gap, max_iter=30).status == Status.NOT_CONVERGED
    assert ik_numeric(bent, _tool_down_above_axis_1(bent, 900.0)).status == Status.OK
    # Reachable only with joint 1 beyond its limits.
    q = np.array([2.5, 1.0, 0.3, 0.2, 1.0, 0.1])
    tight = replace(bent, joint_limits=np.array([[-0.5, 0.5]] + [[-np.pi, np.pi]] * 5))
    res = ik_numeric(tight, fk(bent, q))
    assert res.status == Status.JOINT_LIMIT and np.isnan(res.q).all()
    bad = T.copy()
    bad[0, 0] = np.nan
    assert ik_numeric(bent, bad).status == Status.INVALID


def test_the_reach_bound_holds_for_every_configuration(bent: Robot) -> None:
    """No configuration (random, and stretched towards the bound) puts its own TCP pose beyond
    reach, and o5 from the TCP pose is the chain's DH frame-5 origin."""
    rng = np.random.default_rng(21)
    q = rng.uniform(-np.pi, np.pi, (20_000, 6))
    T = fk(bent, q)
    assert not beyond_reach(bent, T).any()
    inner, outer = reach_limits(bent)
    o5 = wrist_points(bent, T)
    # The DH frame-5 origin by the chain's own frames (rows 1-5 only).
    five = Robot(**{**_fields(bent), "d": [*bent.d[:5], 0.0], "a": [*bent.a[:5], 0.0],
                    "alpha": [*bent.alpha[:5], 0.0]})  # fmt: skip
    np.testing.assert_allclose(o5, fk(five, q)[:, :3, 3], atol=1e-9)
    o1 = fk(Robot(**{**_fields(bent), "d": [bent.d[0], 0, 0, 0, 0, 0],
                     "a": [bent.a[0], 0, 0, 0, 0, 0]}), q)[:, :3, 3]  # fmt: skip
    span = np.linalg.norm(o5 - o1, axis=-1)
    assert span.max() <= outer and span.min() >= inner and span.max() > 0.9 * outer


def _fields(robot: Robot) -> dict:
    keys = ("name", "d", "a", "alpha", "theta_offset", "tool", "joint_limits", "joint_stiffness",
            "controller_sign", "controller_offset", "home")  # fmt: skip
    return {k: getattr(robot, k) for k in keys}
