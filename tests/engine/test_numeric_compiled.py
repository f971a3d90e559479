"""The compiled numeric IK (``engine.kernels.numeric``) against the NumPy reference
(``reference.ik_numeric``) and against forward kinematics, on the tests' bent arm and on the
Fanuc CRX-10iA/L as its vendor ships it (wrist axes 150 mm apart: no closed form)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from test_evaluate import assert_same_placements, zigzag_points

from stiffmap import engine
from stiffmap.engine import evaluate as ev
from stiffmap.model.robot import Robot
from stiffmap.model.urdf import robot_from_urdf
from stiffmap.paths.placement import TOOL_DOWN
from stiffmap.reference import pipeline
from stiffmap.reference.ik import branch_mask, ik, ik_all, ik_path
from stiffmap.reference.ik_numeric import beyond_reach, branch_of, reach_limits, wrist_points
from stiffmap.reference.kinematics import fk
from stiffmap.status import Status

VENDOR = Path(__file__).parent.parent / "data" / "vendor"


@pytest.fixture(scope="module")
def crx() -> Robot:
    robot = robot_from_urdf(
        VENDOR / "fanuc_crx10ia_support/urdf/crx10ial.xacro",
        packages=[VENDOR],
        stiffness=[1.0e6, 1.0e6, 5.0e5, 1.0e5, 1.0e5, 5.0e4],
    )
    assert not robot.closed_form and "150 mm apart" in robot.closed_form_problem
    return robot


def _poses(robot: Robot, n: int, seed: int) -> np.ndarray:
    """``(n, 4, 4)`` TCP poses of random configurations, the last fifth moved 40 % of the
    reach outwards (many then out of reach) and one made invalid."""
    lo, hi = np.clip(robot.joint_limits.T, -np.pi, np.pi)
    T = fk(robot, np.random.default_rng(seed).uniform(lo, hi, (n, 6)))
    far = slice(4 * n // 5, n)
    T[far, :3, 3] += (
        0.4 * robot.reach * T[far, :3, 3] / np.linalg.norm(T[far, :3, 3], axis=-1)[:, None]
    )
    T[0, 0, 0] = np.nan
    return T


def _residuals(robot: Robot, q: np.ndarray, T: np.ndarray) -> tuple[float, float]:
    """Largest position (mm) and rotation (rad, entrywise) error of ``fk(q)`` against ``T``."""
    back = fk(robot, q)
    return (
        float(np.max(np.abs(back[..., :3, 3] - T[..., :3, 3]))),
        float(np.max(np.abs(back[..., :3, :3] - T[..., :3, :3]))),
    )


@pytest.mark.parametrize("arm", ["bent", "crx"])
def test_the_kernel_takes_the_references_decisions(arm: str, request: pytest.FixtureRequest):
    robot = request.getfixturevalue(arm)
    T = _poses(robot, 600, seed=31)
    ref_q = np.random.default_rng(32).uniform(-1.0, 1.0, (len(T), 6))
    for q_prev in (None, ref_q):
        got = engine.ik(robot, T, q_prev=q_prev)
        want = ik(robot, T, q_prev=q_prev)
        np.testing.assert_array_equal(got.status, want.status)
        np.testing.assert_array_equal(got.branch, want.branch)
        ok = got.status == Status.OK
        assert ok.mean() > 0.6 and (got.status == Status.UNREACHABLE).sum() > 20
        assert got.status[0] == Status.INVALID
        np.testing.assert_array_equal(np.isnan(got.q), np.isnan(want.q))
        assert np.nanmax(np.abs(got.q - want.q)) < 1e-9
        # Independently of the reference: the solutions reproduce their poses (forward
        # kinematics) within the limits, and every UNREACHABLE pose is beyond the bound.
        pos, rot = _residuals(robot, got.q[ok], T[ok])
        assert pos <= 1e-9 and rot <= 1e-9
        assert robot.within_limits(got.q[ok]).all()
        np.testing.assert_array_equal(
            got.status[1:] == Status.UNREACHABLE, beyond_reach(robot, T[1:])
        )


def _wrist_moved(robot: Robot, T: np.ndarray, o5: np.ndarray) -> np.ndarray:
    """``T (4, 4)`` translated so that its wrist point (``wrist_points``) is ``o5`` (DH frame 0)."""
    moved = T.copy()
    moved[:3, 3] += robot.base[:3, :3] @ (o5 - wrist_points(robot, T))
    return moved


def test_a_point_out_of_reach_is_unreachable_at_once(crx: Robot) -> None:
    """Just beyond the proven bound (1 mm): UNREACHABLE at once, in both routes."""
    inner, outer = reach_limits(crx)
    # By hand: rows 2-3 span exactly 710 mm (a3 = d3 = 0), rows 4-5 √(540² + 150²) (cos α4 = 0).
    assert outer == pytest.approx(710.0 + np.hypot(540.0, 150.0), rel=1e-12)
    assert inner == pytest.approx(710.0 - np.hypot(540.0, 150.0), rel=1e-12)
    T = fk(crx, np.array([0.3, 0.2, -0.4, 0.5, 0.6, 0.1]))
    above = np.array([crx.a[0], 0.0, crx.d[0]])  # the point of o1's circle below o5
    for gap, status in ((outer + 1.0, Status.UNREACHABLE), (inner - 1.0, Status.UNREACHABLE),
                        (inner + 30.0, Status.OK), (outer - 30.0, Status.OK)):  # fmt: skip
        moved = _wrist_moved(crx, T, above + np.array([0.0, 0.0, gap]))
        assert engine.ik(crx, moved).status == ik(crx, moved).status == status, gap
        assert beyond_reach(crx, moved) == (status == Status.UNREACHABLE)


def test_joint_limits(bent: Robot) -> None:
    q = np.array([2.5, 1.0, 0.3, 0.2, 1.0, 0.1])
    tight = replace(bent, joint_limits=np.array([[-0.5, 0.5]] + [[-np.pi, np.pi]] * 5))
    got = engine.ik(tight, fk(bent, q))
    assert got.status == Status.JOINT_LIMIT and np.isnan(got.q).all() and got.branch == -1


def test_branches_are_told_as_the_closed_form_names_them(preset_robot: Robot) -> None:
    """On an ortho-parallel arm ``branch_of`` gives each of the closed form's solutions its
    own index in ``BRANCHES``."""
    q = np.random.default_rng(41).uniform(*preset_robot.joint_limits.T, (400, 6))
    qs, st = ik_all(preset_robot, fk(preset_robot, q))
    ok = st == Status.OK
    assert ok.any(axis=0).sum() >= 6  # (some back-down solutions never fit the limits)
    labels = branch_of(preset_robot, np.where(ok[..., None], qs, 0.0))
    np.testing.assert_array_equal(labels[ok], np.broadcast_to(np.arange(8), ok.shape)[ok])


@pytest.mark.parametrize("arm", ["bent", "crx"])
@pytest.mark.parametrize("branch", ["front-up", "back", "down-flip"])
def test_numeric_branches_in_both_routes(arm: str, branch: str, request: pytest.FixtureRequest):
    """A branch keeps only solutions on it: the kernel takes the reference's decisions, and
    the poses made on an allowed branch are solved on it."""
    robot = request.getfixturevalue(arm)
    lo, hi = np.clip(robot.joint_limits.T, -np.pi, np.pi)
    q = np.random.default_rng(42).uniform(lo, hi, (300, 6))
    T = fk(robot, q)
    got = engine.ik(robot, T, branch=branch)
    want = ik(robot, T, branch=branch)
    np.testing.assert_array_equal(got.status, want.status)
    np.testing.assert_array_equal(got.branch, want.branch)
    assert np.nanmax(np.abs(got.q - want.q)) < 1e-9
    allowed = np.flatnonzero(branch_mask(branch))
    ok = got.status == Status.OK
    assert np.isin(got.branch[ok], allowed).all() and (got.branch[~ok] == -1).all()
    np.testing.assert_array_equal(got.branch[ok], branch_of(robot, got.q[ok]))
    pos, rot = _residuals(robot, got.q[ok], T[ok])
    assert pos <= 1e-9 and rot <= 1e-9
    own = np.isin(branch_of(robot, q), allowed)
    assert ok[own].mean() > 0.8 and ok[own].sum() > 20


def test_paths_follow_the_previous_point(crx: Robot) -> None:
    """Along a path each point starts from the previous one's solution: the compiled route
    gives the reference's ``ik_path`` joints (path continuation) and its placements' results."""
    pts = zigzag_points(length=100.0, passes=4, pitch=25.0, layers=2)
    pos = np.array([[700.0, 0.0, 300.0], [0.0, 900.0, 100.0], [1250.0, 300.0, 200.0],
                    [-300.0, 600.0, 800.0]])  # fmt: skip
    ang = np.radians([0.0, 90.0, 200.0])
    kwargs = dict(rotation=TOOL_DOWN, branch=None, per_point=True)
    for index in ("paper", "displacement"):
        got = ev.evaluate_placements(crx, pts, pos, ang, index=index, **kwargs)
        want = pipeline.evaluate_placements_reference(crx, pts, pos, ang, index=index, **kwargs)
        assert_same_placements(got, want)
    assert (got.status == Status.OK).sum() >= 4
    # The third position is partly too far: some points beyond the bound, others not solved.
    assert (got.point_status[2] == Status.UNREACHABLE).any()
    assert (got.point_status[2] == Status.NOT_CONVERGED).any()
    # The reference's joints along one solved placement, by the kernel's own IK per point.
    p, a = np.argwhere(got.status == Status.OK)[0]
    c, s = np.cos(ang[a]), np.sin(ang[a])
    T = np.tile(np.eye(4), (len(pts), 1, 1))
    T[:, :3, :3] = TOOL_DOWN
    T[:, :3, 3] = pts @ np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]) + pos[p]
    path = ik_path(crx, T)
    prev = crx.home
    for i in range(len(pts)):
        step = engine.ik(crx, T[i], q_prev=prev)
        assert step.status == Status.OK
        assert np.max(np.abs(step.q - path.q[i])) < 1e-9
        prev = step.q
    # Continuation keeps the configuration: no joint jumps between neighbouring points.
    assert np.max(np.abs(np.diff(path.q, axis=0))) < 0.5


def test_chunks_of_placements_join_to_the_whole(crx: Robot, monkeypatch: pytest.MonkeyPatch):
    """A study in chunks of a few placements (``CHUNK_PLACEMENTS`` over the path's points) gives
    the one-chunk result, every field to the bit, in the ``(P, A)`` layout."""
    pts = zigzag_points(length=60.0, passes=2, pitch=30.0, layers=1)
    pos = np.array([[700.0, 0.0, 300.0], [1250.0, 300.0, 200.0], [0.0, 900.0, 100.0]])
    ang = np.radians([0.0, 120.0])
    whole = ev.evaluate_placements(crx, pts, pos, ang, branch=None, per_point=True)
    monkeypatch.setattr(ev, "CHUNK_PLACEMENTS", 3 * len(pts))  # three placements a chunk
    parts = ev.evaluate_placements(crx, pts, pos, ang, branch=None, per_point=True)
    assert whole.value.shape == (3, 2) and whole.point_status.shape == (3, 2, len(pts))
    for field in ("value", "worst", "status", "n_failed", "first_failed", "point_value",
                  "point_status"):  # fmt: skip
        np.testing.assert_array_equal(getattr(parts, field), getattr(whole, field))
    assert (whole.status == Status.OK).any() and (whole.status != Status.OK).any()
    empty = ev.evaluate_placements(crx, pts, pos[:0], ang, branch=None)
    assert empty.value.shape == (0, 2)
