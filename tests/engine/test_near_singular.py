"""The near-singular status: a solved pose whose scaled condition number exceeds the study's
``near_singular_cond`` (default ``stiffness.NEAR_SINGULAR_COND`` = 100).

Checked in the NumPy reference and the compiled engine, pose by pose and along a path, with
the condition number computed independently (``reference.stiffness.condition_number`` of the
reference Jacobian); and the README's table of the wrist singularity, which the default is
chosen from.
"""

from __future__ import annotations

import numpy as np
import pytest

import stiffmap
from stiffmap import Status, engine
from stiffmap.engine.evaluate import evaluate_pairs, evaluate_placements, evaluate_poses
from stiffmap.paths.placement import TOOL_DOWN
from stiffmap.reference import stiffness
from stiffmap.reference.ik import ik
from stiffmap.reference.kinematics import jacobian
from stiffmap.reference.pipeline import evaluate_placements_reference, evaluate_poses_reference

ROBOT = stiffmap.Robot.preset("nachi-sc300f-02")
BRANCH = "front-up"
#: θ5 from 1 rad down to the singularity: OK, near singular, singular by the 1e6 rule, and the
#: geometric singularity itself.
THETA5 = np.array([1.0, 0.3, 0.1, 0.04, 0.03, 1e-2, 1e-3, 1e-5, 1e-7, 0.0])


def wrist_q(theta5: np.ndarray) -> np.ndarray:
    """Joints ``(n, 6)`` of front-up poses with joint 5 at ``theta5`` (README's table)."""
    q = np.tile(np.radians([90.0, 45.0, -45.0, 0.0, 0.0, 90.0]), (len(theta5), 1))
    q[:, 4] = theta5
    return q


def independent_status(q: np.ndarray, near: float) -> np.ndarray:
    """The status by its definition, from the reference Jacobian's condition number (no
    ``cartesian_stiffness``): singular above 1e6 or at θ5 = 0, near singular above ``near``."""
    cond = stiffness.condition_number(jacobian(ROBOT, q, frame="base"))
    status = np.where(cond > near, Status.NEAR_SINGULAR, Status.OK)
    status = np.where((cond > stiffness.SINGULAR_COND) | (q[:, 4] == 0.0), Status.SINGULAR, status)
    return status.astype(np.int8)


def test_the_default_threshold_is_where_e_is_about_225_typical_poses() -> None:
    """README, 'The near-singular threshold': condition number and E over a typical pose's."""
    assert stiffness.NEAR_SINGULAR_COND == 100.0
    q = wrist_q(np.array([0.1, 0.05, 0.03531989, 0.01, 1e-3]))
    J = jacobian(ROBOT, q, frame="base")
    K = stiffness.cartesian_stiffness(J, ROBOT.joint_stiffness)
    np.testing.assert_allclose(K.cond, [35.67, 70.79, 100.0, 351.9, 3515.0], rtol=2e-3)
    typical = engine.fk(ROBOT, ik(ROBOT, _tool_down([0.0, 1500.0, 1000.0]), branch=BRANCH).q)
    E_typical = evaluate_poses(ROBOT, typical, branch=BRANCH)[0]
    assert E_typical == pytest.approx(7.445e9, rel=1e-3)
    ratio = stiffness.paper_index(K.K) / E_typical
    np.testing.assert_allclose(ratio, [30.48, 114.3, 224.9, 2719.0, 2.69e5], rtol=3e-3)
    # E grows as the square of the condition number near the singularity.
    np.testing.assert_allclose(ratio[3] / ratio[2], (K.cond[3] / K.cond[2]) ** 2, rtol=0.05)


def _tool_down(p: list[float]) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = TOOL_DOWN
    T[:3, 3] = p
    return T


@pytest.mark.parametrize("near", [stiffness.NEAR_SINGULAR_COND, 1e3, 1e6, np.inf])
@pytest.mark.parametrize("index", ["paper", "displacement"])
def test_reference_and_engine_statuses_agree_with_the_definition(near: float, index: str) -> None:
    q = wrist_q(THETA5)
    T = engine.fk(ROBOT, q)
    expected = independent_status(q, near)
    values, status = evaluate_poses(ROBOT, T, index=index, branch=BRANCH, near_singular_cond=near)
    ref_values, ref_status = evaluate_poses_reference(
        ROBOT, T, index=index, branch=BRANCH, near_singular_cond=near
    )
    assert status.tolist() == expected.tolist()
    assert ref_status.tolist() == expected.tolist()
    np.testing.assert_allclose(values, ref_values, rtol=1e-9, equal_nan=True)
    # A near-singular pose is a solved pose: it keeps the value it has without the threshold.
    free, _ = evaluate_poses(ROBOT, T, index=index, branch=BRANCH, near_singular_cond=np.inf)
    near_rows = expected == Status.NEAR_SINGULAR
    assert np.all(np.isfinite(values[near_rows]))
    np.testing.assert_array_equal(values[near_rows], free[near_rows])


def test_the_default_flags_theta5_below_two_degrees() -> None:
    """θ5 = 0.04 rad (2.3°) is ok, 0.03 rad (1.7°) near singular."""
    _, status = evaluate_poses(ROBOT, engine.fk(ROBOT, wrist_q(THETA5)), branch=BRANCH)
    assert [Status(s).label for s in status] == (
        ["ok"] * 4 + ["near singular"] * 4 + ["singular"] * 2
    )


def test_a_bad_threshold_is_one_line() -> None:
    T = engine.fk(ROBOT, wrist_q(THETA5[:1]))
    for bad in (0.5, 2e6, np.nan, "x"):
        with pytest.raises(stiffmap.InputError, match=r"^argument: near_singular_cond: expected"):
            evaluate_poses(ROBOT, T, branch=BRANCH, near_singular_cond=bad)
        with pytest.raises(stiffmap.InputError, match=r"^argument: near_singular_cond: expected"):
            evaluate_poses_reference(ROBOT, T, branch=BRANCH, near_singular_cond=bad)


# A tool-down path through the neighbourhood of the wrist singularity: its first point is 1 mm
# from the singular TCP (condition number 5.3e3), the others 100 to 300 mm away (55 to 19).
SINGULAR_TCP = engine.fk(ROBOT, wrist_q(np.array([0.0])))[0, :3, 3]
PATH = np.array([[0.0, 0.0, 0.0], [0.0, 100.0, 0.0], [0.0, 200.0, 0.0], [0.0, 300.0, 0.0]])
POSITIONS = SINGULAR_TCP + np.array([[0.0, 1.0, 0.0], [0.0, 400.0, 0.0]])


@pytest.mark.parametrize("near", [stiffness.NEAR_SINGULAR_COND, 1e6])
@pytest.mark.parametrize("index", ["paper", "displacement"])
def test_a_placement_with_a_near_singular_point(near: float, index: str) -> None:
    kw = dict(index=index, branch=BRANCH, per_point=True, near_singular_cond=near)
    angles = np.array([0.0])
    res = evaluate_placements(ROBOT, PATH, POSITIONS, angles, **kw)
    ref = evaluate_placements_reference(ROBOT, PATH, POSITIONS, angles, **kw)
    for name in ("status", "n_failed", "first_failed", "point_status"):
        np.testing.assert_array_equal(getattr(res, name), getattr(ref, name))
    for name in ("value", "worst", "point_value"):
        np.testing.assert_allclose(getattr(res, name), getattr(ref, name), rtol=1e-9)
    # The same placements one at a time, each with its rotation (the optimiser's route).
    pairs = evaluate_pairs(ROBOT, PATH, POSITIONS, np.zeros(2), np.stack([TOOL_DOWN] * 2), **kw)
    np.testing.assert_array_equal(pairs.status, res.status[:, 0])
    np.testing.assert_array_equal(pairs.n_failed, res.n_failed[:, 0])
    np.testing.assert_allclose(pairs.value, res.value[:, 0], rtol=1e-12)
    q = ik(ROBOT, _tool_down(list(POSITIONS[0])), branch=BRANCH).q
    cond = stiffness.condition_number(jacobian(ROBOT, q))
    assert 5e3 < cond < 6e3
    assert np.all(np.isfinite(res.point_value))  # every point keeps its value
    if near == stiffness.NEAR_SINGULAR_COND:
        assert res.point_status[0, 0].tolist() == [Status.NEAR_SINGULAR] + [Status.OK] * 3
        assert res.status[0, 0] == Status.NEAR_SINGULAR
        assert res.n_failed[0, 0] == 1 and res.first_failed[0, 0] == 0
        assert np.isnan(res.value[0, 0]) and np.isnan(res.worst[0, 0])
    else:
        assert res.status[0, 0] == Status.OK and np.isfinite(res.value[0, 0])
    assert res.status[1, 0] == Status.OK and res.n_failed[1, 0] == 0
