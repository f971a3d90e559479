"""Numerical edge cases of the Nachi SC300F-02: each pose has a defined status and defined values.

Every case is checked in the NumPy route (``reference.ik.ik`` -> ``reference.kinematics.jacobian``
-> ``reference.stiffness.cartesian_stiffness`` / ``compliance``), in the compiled route
(``evaluate_poses``) and inside a study placement (``evaluate_placements``) whose path passes
the point. At a singular pose the paper's index E is NaN while the compliance-based indices stay
finite; a placement with any point that is not OK is not reachable and carries the worst status.
"""

from __future__ import annotations

import numpy as np
import pytest

import stiffmap
from stiffmap import Status, engine
from stiffmap.engine.evaluate import evaluate_placements, evaluate_poses
from stiffmap.paths.placement import TOOL_DOWN
from stiffmap.reference import ik as ref_ik
from stiffmap.reference import kinematics as ref_kinematics

ROBOT = stiffmap.Robot.preset("nachi-sc300f-02")
BRANCH = "front-up"
TOOL_MM = 235.0  # the Nachi's tool: along the flange z, so wrist centre = TCP + 235 mm up
SHOULDER = np.array([0.0, 340.0, 1070.0])  # joint-2 axis point when joint 1 turns to +y
REACH = 910.0 + float(np.hypot(200.0, 1300.0))  # a2 + |(a3, d4)|: joint 2 to wrist centre
LIMIT_1 = float(ROBOT.joint_limits[0, 1])  # joint 1: +150 degrees


def pose(p: np.ndarray, rotation: np.ndarray = TOOL_DOWN) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rotation
    T[:3, 3] = p
    return T


def wrist_pose(theta5: float) -> np.ndarray:
    """A front-up pose with joint 5 at ``theta5`` (rad); at 0 the tool points straight down."""
    q = np.radians([90.0, 45.0, -45.0, 0.0, 0.0, 90.0])
    q[4] = theta5
    return engine.fk(ROBOT, q)


def at_angle(phi: float) -> np.ndarray:
    """A tool-down TCP 1500 mm from the joint-1 axis at azimuth ``phi`` (rad): θ1 = phi."""
    return np.array([1500.0 * np.cos(phi), 1500.0 * np.sin(phi), 1000.0])


def stretched(extra_mm: float) -> np.ndarray:
    """The tool-down TCP whose wrist centre is ``REACH + extra_mm`` from joint 2, level."""
    return SHOULDER + np.array([0.0, REACH + extra_mm, -TOOL_MM])


# case -> (pose, expected status of robot.ik and of evaluate_poses, path offsets around it)
SINGULAR_CASES = {
    "wrist theta5 = 0": (wrist_pose(0.0), [0.0, -20.0, 0.0], [0.0, -20.0, 20.0]),
    "elbow stretched": (pose(stretched(0.0)), [0.0, -20.0, 0.0], [0.0, -40.0, 0.0]),
    "wrist centre on joint-1 axis": (
        pose([0.0, 0.0, 2335.0]),
        [0.0, 30.0, 0.0],
        [30.0, 30.0, 0.0],
    ),
}
FAILING_CASES = {
    "1 um beyond reach": (pose(stretched(1e-3)), Status.UNREACHABLE),
    "1e-6 rad outside joint-1 limit": (pose(at_angle(LIMIT_1 + 1e-6)), Status.JOINT_LIMIT),
}


def numpy_route(T: np.ndarray) -> tuple[int, int, float, float, float]:
    """IK status, stiffness status, E, displacement and min_stiffness from the NumPy modules."""
    sol = ref_ik.ik(ROBOT, T, branch=BRANCH)
    J = ref_kinematics.jacobian(ROBOT, sol.q)
    stiff = stiffmap.reference.stiffness.cartesian_stiffness(J, ROBOT.joint_stiffness)
    C = stiffmap.reference.stiffness.compliance(J, ROBOT.joint_stiffness)
    return (
        int(sol.status),
        int(stiff.status),
        float(stiffmap.reference.stiffness.paper_index(stiff.K)),
        float(stiffmap.reference.stiffness.displacement_index(C)),
        float(stiffmap.reference.stiffness.min_translational_stiffness(C)),
    )


def compiled_route(T: np.ndarray, index: str) -> tuple[float, int]:
    value, status = evaluate_poses(ROBOT, T, index=index, branch=BRANCH)
    return float(value), int(status)


def placement_through(
    point: np.ndarray, before: list[float], after: list[float], index: str, near: float = np.inf
):
    """A three-point path placed so that its middle point (index 1) is at ``point``; ``near``
    the near-singular threshold (none by default: the neighbours of a singular point 20 mm
    away are near singular, ``tests/engine/test_near_singular.py``)."""
    local = np.array([before, [0.0, 0.0, 0.0], after])
    return evaluate_placements(
        ROBOT, local, point[None, :], np.array([0.0]), index=index, branch=BRANCH,
        per_point=True, near_singular_cond=near,
    )  # fmt: skip


@pytest.mark.parametrize("case", SINGULAR_CASES)
def test_singular_poses_numpy_route(case: str) -> None:
    T, _, _ = SINGULAR_CASES[case]
    ik_status, stiff_status, E, disp, kmin = numpy_route(T)
    assert ik_status == Status.SINGULAR
    assert stiff_status == Status.SINGULAR
    assert np.isnan(E)
    assert np.isfinite(disp) and 1e-4 < disp < 1e-1  # mm/N, the size of the OK poses' values
    assert np.isfinite(kmin) and 10.0 < kmin < 1e4  # N/mm


@pytest.mark.parametrize("case", SINGULAR_CASES)
def test_singular_poses_compiled_route(case: str) -> None:
    T, _, _ = SINGULAR_CASES[case]
    _, _, _, disp_np, kmin_np = numpy_route(T)
    E, status = compiled_route(T, "paper")
    assert status == Status.SINGULAR
    assert np.isnan(E)
    for index, reference in (("displacement", disp_np), ("min_stiffness", kmin_np)):
        value, status = compiled_route(T, index)
        assert status == Status.SINGULAR
        assert np.isfinite(value)
        assert value == pytest.approx(reference, rel=1e-6)


@pytest.mark.parametrize("case", SINGULAR_CASES)
@pytest.mark.parametrize("index", ["paper", "displacement", "min_stiffness"])
def test_a_placement_through_a_singular_point_is_not_reachable(case: str, index: str) -> None:
    T, before, after = SINGULAR_CASES[case]
    res = placement_through(T[:3, 3], before, after, index)
    assert res.point_status[0, 0].tolist() == [Status.OK, Status.SINGULAR, Status.OK]
    assert res.status[0, 0] == Status.SINGULAR
    assert res.n_failed[0, 0] == 1
    assert res.first_failed[0, 0] == 1
    assert np.isnan(res.value[0, 0]) and np.isnan(res.worst[0, 0])
    singular_value = res.point_value[0, 0, 1]
    assert np.isnan(singular_value) if index == "paper" else np.isfinite(singular_value)
    assert np.all(np.isfinite(res.point_value[0, 0, [0, 2]]))
    # With the default threshold the neighbours may be near singular too; singular still wins.
    res = placement_through(T[:3, 3], before, after, index, near=100.0)
    assert res.status[0, 0] == Status.SINGULAR and res.point_status[0, 0, 1] == Status.SINGULAR
    assert set(res.point_status[0, 0, [0, 2]]) <= {Status.OK, Status.NEAR_SINGULAR}
    assert np.all(np.isfinite(res.point_value[0, 0, [0, 2]]))


def test_the_singular_placement_status_reaches_a_study_table() -> None:
    """Through ``run_study``: the placement is in the table, not reachable, status 'singular'."""
    from stiffmap.study import Case, Study

    T, before, after = SINGULAR_CASES["wrist theta5 = 0"]
    path = stiffmap.Toolpath.from_polyline(np.array([before, [0.0, 0.0, 0.0], after]))
    ok_point = at_angle(np.pi / 2)
    case = Case(
        name="edge",
        path=path,
        positions=np.array([T[:3, 3], ok_point]),
        angles_deg=np.array([0.0]),
    )
    study = Study(
        robot=ROBOT,
        branch=BRANCH,
        index="paper",
        aggregate="sum",
        secondary_index="displacement",
        load=None,
        geometric=False,
        cases=(case,),
        near_singular_cond=stiffmap.reference.stiffness.SINGULAR_COND,  # neighbours count as ok
    )
    table = stiffmap.run_study(study).table
    assert table["reachable"].tolist() == [False, True]
    assert table["status"].tolist() == ["singular", "ok"]
    assert np.isnan(table["value"][0]) and np.isfinite(table["value"][1])
    assert table["first_failed"][0] == 2  # 1-based: the path's middle point


@pytest.mark.parametrize("case", FAILING_CASES)
def test_unreachable_and_joint_limit_poses(case: str) -> None:
    T, expected = FAILING_CASES[case]
    sol = engine.ik(ROBOT, T, branch=BRANCH)
    assert sol.status == expected
    assert np.all(np.isnan(sol.q))
    assert numpy_route(T)[0] == expected
    for index in ("paper", "displacement", "min_stiffness"):
        value, status = compiled_route(T, index)
        assert status == expected
        assert np.isnan(value)
    res = placement_through(T[:3, 3], [0.0, -20.0, 0.0], [0.0, -20.0, -20.0], "displacement")
    assert res.point_status[0, 0, 1] == expected
    assert res.status[0, 0] == expected
    assert res.n_failed[0, 0] >= 1 and res.first_failed[0, 0] <= 1
    assert np.isnan(res.value[0, 0])


def test_1um_inside_reach_solves_and_e_is_large_but_finite() -> None:
    T = pose(stretched(-1e-3))
    ik_status, stiff_status, E, disp, _ = numpy_route(T)
    assert ik_status == Status.OK and stiff_status == Status.OK
    E_c, status = compiled_route(T, "paper")
    assert status == Status.NEAR_SINGULAR  # scaled condition number 3.7e3: a value, not ok
    assert E_c == pytest.approx(E, rel=1e-6)
    typical = compiled_route(pose(at_angle(np.pi / 2)), "paper")[0]
    assert E > 1000.0 * typical  # near the stretched elbow E is huge ...
    disp_typical = compiled_route(pose(at_angle(np.pi / 2)), "displacement")[0]
    assert disp < 10.0 * disp_typical  # ... while the deflection per newton is ordinary


def test_just_inside_a_joint_limit_is_ok_and_just_outside_is_joint_limit() -> None:
    inside, outside = pose(at_angle(LIMIT_1 - 1e-6)), pose(at_angle(LIMIT_1 + 1e-6))
    sol = engine.ik(ROBOT, np.stack([inside, outside]), branch=BRANCH)
    assert sol.status.tolist() == [Status.OK, Status.JOINT_LIMIT]
    assert sol.q[0, 0] == pytest.approx(LIMIT_1 - 1e-6, abs=1e-9)
    assert np.all(np.isnan(sol.q[1]))
    both = np.stack([inside, outside])
    values, status = evaluate_poses(ROBOT, both, index="paper", branch=BRANCH)
    assert status.tolist() == [Status.OK, Status.JOINT_LIMIT]
    assert np.isfinite(values[0]) and np.isnan(values[1])
    # A path that starts just inside the limit and turns back from it.
    res = placement_through(inside[:3, 3], [20.0, 20.0, 0.0], [20.0, 20.0, 20.0], "paper")
    assert res.point_status[0, 0].tolist() == [Status.OK] * 3
    assert res.status[0, 0] == Status.OK and np.isfinite(res.value[0, 0])
    res = placement_through(outside[:3, 3], [20.0, 20.0, 0.0], [20.0, 20.0, 20.0], "paper")
    assert res.point_status[0, 0].tolist() == [Status.OK, Status.JOINT_LIMIT, Status.OK]
    assert res.status[0, 0] == Status.JOINT_LIMIT and np.isnan(res.value[0, 0])


@pytest.mark.parametrize(
    ("where", "bad"),
    [((0, 3), np.nan), ((1, 3), np.inf), ((2, 3), -np.inf), ((0, 0), np.nan), ((3, 3), np.nan)],
)
def test_nan_or_inf_in_a_pose_is_invalid(where: tuple[int, int], bad: float) -> None:
    T = pose(at_angle(np.pi / 2))
    T[where] = bad
    sol = engine.ik(ROBOT, T, branch=BRANCH)
    assert sol.status == Status.INVALID
    assert np.all(np.isnan(sol.q))
    for index in ("paper", "displacement", "min_stiffness"):
        value, status = compiled_route(T, index)
        assert status == Status.INVALID
        assert np.isnan(value)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_a_placement_with_a_non_finite_point_is_refused(bad: float) -> None:
    """A path or position with NaN/inf never reaches the engine: InputError, naming the input."""
    points = np.array([[0.0, 0.0, 0.0], [bad, 0.0, 0.0]])
    with pytest.raises(stiffmap.InputError, match=r"^argument: points: expected finite numbers"):
        evaluate_placements(ROBOT, points, np.array([[0.0, 1500.0, 1000.0]]), np.array([0.0]))
    with pytest.raises(stiffmap.InputError, match=r"^argument: positions: expected finite"):
        evaluate_placements(ROBOT, points[:1], np.array([[0.0, bad, 1000.0]]), np.array([0.0]))


def test_e_grows_without_bound_near_the_wrist_singularity_while_displacement_stays_bounded():
    """README: E 'grows without bound near a singularity'; C-based indices do not."""
    theta5 = np.array([1e-1, 1e-2, 1e-3, 1e-4, 1e-5])
    T = np.stack([wrist_pose(t) for t in theta5])
    E, status = evaluate_poses(ROBOT, T, index="paper", branch=BRANCH)
    disp, status_d = evaluate_poses(ROBOT, T, index="displacement", branch=BRANCH)
    # From θ5 = 1e-2 (scaled condition number 352) on, near singular: values kept.
    assert status.tolist() == [Status.OK] + [Status.NEAR_SINGULAR] * 4
    assert status_d.tolist() == status.tolist()
    # E ~ 1/θ5²: a hundredfold per decade (the smallest singular value of J is ~θ5).
    assert np.all(E[1:] / E[:-1] > 80.0)
    np.testing.assert_allclose(E[2:] / E[1:-1], 100.0, rtol=0.02)
    assert E[-1] > 1e8 * compiled_route(pose(at_angle(np.pi / 2)), "paper")[0]
    # The displacement index converges to its (finite) value at the singularity itself.
    at_singularity, st = compiled_route(wrist_pose(0.0), "displacement")
    assert st == Status.SINGULAR
    np.testing.assert_allclose(disp, at_singularity, rtol=0.02)
    assert np.all(np.abs(np.diff(disp)) <= np.abs(disp[0] - at_singularity) + 1e-12)
    # The NumPy route agrees, E included.
    for t, e, d in zip(theta5, E, disp, strict=True):
        _, _, e_np, d_np, _ = numpy_route(wrist_pose(t))
        assert e_np == pytest.approx(e, rel=1e-6)
        assert d_np == pytest.approx(d, rel=1e-9)


def test_closer_to_the_wrist_singularity_the_condition_rule_marks_it_singular() -> None:
    """Between the IK's tolerance (|sin θ5| < 1e-9) and θ5 ~ 1e-6 the condition number of J
    (> 1e6) makes the pose SINGULAR, so E is never reported where it is meaningless."""
    for t in (1e-6, 1e-7, 1e-8):
        T = wrist_pose(t)
        assert engine.ik(ROBOT, T, branch=BRANCH).status == Status.OK
        E, status = compiled_route(T, "paper")
        assert status == Status.SINGULAR and np.isnan(E)
        d, status = compiled_route(T, "displacement")
        assert status == Status.SINGULAR and np.isfinite(d)
        _, stiff_status, e_np, d_np, _ = numpy_route(T)
        assert stiff_status == Status.SINGULAR and np.isnan(e_np)
        assert d_np == pytest.approx(d, rel=1e-9)
