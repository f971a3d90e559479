"""Near-ideal arms (twists written 1.571 rad): the ideal arm's closed form, polished by Newton's
method on the true rows, against an independent numeric solve on the true chain."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from offset_wrist_arms import ur
from stiffmap import engine
from stiffmap.engine.kernels import layout
from stiffmap.model.chain import KinematicChain
from stiffmap.model.near_ideal import NEAR_ANGLE_TOL, near_ideal
from stiffmap.model.robot import Robot, presets
from stiffmap.model.urdf import robot_from_urdf
from stiffmap.reference.ik import BRANCHES, ik, ik_all, ik_path
from stiffmap.reference.ik_common import wrap_angle
from stiffmap.reference.ik_numeric import levenberg_marquardt
from stiffmap.reference.pipeline import evaluate_placements_reference, evaluate_poses_reference
from stiffmap.reference.stiffness import DEFAULT_LENGTH_MM
from stiffmap.status import Status

from conftest import random_configurations

_KEYS = ("name", "d", "a", "theta_offset", "tool", "joint_limits", "joint_stiffness",
         "controller_sign", "controller_offset", "home", "base")  # fmt: skip


def rounded(robot: Robot, quarter: float = 1.571, **rows: np.ndarray) -> Robot:
    """``robot`` with every ±90° twist written as ±``quarter`` rad (Doosan writes 1.571)."""
    alpha = np.where(np.isclose(np.abs(robot.alpha), np.pi / 2), np.sign(robot.alpha) * quarter,
                     robot.alpha)  # fmt: skip
    kw = {k: getattr(robot, k) for k in _KEYS} | rows
    return Robot(alpha=alpha, **kw)


def _tcp_error(chain: KinematicChain, q: np.ndarray, T: np.ndarray) -> tuple[float, float]:
    """Largest TCP position (mm) and rotation-entry error of ``chain.fk(q)`` against ``T``."""
    Tq = chain.fk(q)
    return (
        float(np.max(np.abs(Tq[..., :3, 3] - T[..., :3, 3]))),
        float(np.max(np.abs(Tq[..., :3, :3] - T[..., :3, :3]))),
    )


def _well_conditioned(robot: Robot, n: int, seed: int) -> np.ndarray:
    """``(m, 6)`` random configurations whose scaled Jacobian has a condition number below
    1e3: near a singularity a slightly different arm may have its solutions far away."""
    q = random_configurations(robot, n, seed=seed)
    scale = np.diag([1.0 / DEFAULT_LENGTH_MM] * 3 + [1.0] * 3)
    return q[np.linalg.cond(scale @ engine.jacobian(robot, q)) < 1e3]


def _true_chain(robot: Robot) -> KinematicChain:
    """The true rows as a general chain: its FK is an independent route (axis-angle products)."""
    return KinematicChain.from_dh(
        robot.d, robot.a, robot.alpha, robot.theta_offset, base=robot.base, tool=robot.tool
    )


NEAR = [rounded(Robot.preset(name)) for name in presets()] + [
    rounded(ur("ur5")),
    rounded(Robot.preset("nachi-sc300f-02"), a=[340.0, 910.0, 200.0, 0.4, 0.0, 0.0]),
]


def test_exact_arms_are_not_polished_and_rounded_ones_are() -> None:
    for name in presets():
        exact = Robot.preset(name)
        assert exact.ideal is None
        assert layout.switches(exact, geometric=False, fast=False)[3] is layout.OFF
    for robot in NEAR:
        assert robot.ideal is not None and robot.closed_form
        assert 0.0 < robot.ideal.twist_rad <= NEAR_ANGLE_TOL
        assert layout.switches(robot, geometric=False, fast=False)[3] is layout.ON
    assert NEAR[-2].ideal.family == "offset_wrist" and NEAR[0].ideal.family == "opw"
    assert NEAR[-1].ideal.offset_mm == pytest.approx(0.4)
    # Beyond the tolerances: no ideal arm.
    nachi = Robot.preset("nachi-sc300f-02")
    assert rounded(nachi, 1.5695).ideal is None  # 1.3e-3 rad off
    assert near_ideal(nachi.d, np.array([340.0, 910.0, 200.0, 1.5, 0.0, 0.0]), nachi.alpha) is None


@pytest.mark.parametrize("robot", NEAR, ids=lambda r: f"{r.name}-{r.ideal.family}")
def test_every_branch_is_exact_on_the_true_chain_and_matches_a_numeric_solve(
    robot: Robot,
) -> None:
    q = _well_conditioned(robot, 300, seed=27)
    T = engine.fk(robot, q)
    q_all, status = ik_all(robot, T)
    assert len(q) > 100 and np.all(status != Status.NOT_CONVERGED)
    chain = _true_chain(robot)
    usable = status <= Status.SINGULAR
    assert usable[:, :4].any(axis=0).all()
    # The ideal arm's unpolished solutions: the numeric solve's starting points.
    ideal = Robot(alpha=robot.ideal.alpha, **{k: getattr(robot, k) for k in _KEYS}
                  | {"d": robot.ideal.d, "a": robot.ideal.a})  # fmt: skip
    q_ideal, st_ideal = ik_all(ideal, T)
    for k in range(8):
        sel = usable[:, k] & (st_ideal[:, k] <= Status.SINGULAR)
        if not sel.any():
            continue
        pos, rot = _tcp_error(chain, q_all[sel, k], T[sel])
        assert pos < 1e-9 and rot < 1e-12, (BRANCHES[k], pos, rot)
        # Levenberg–Marquardt on the true rows, from the ideal arm's solution of this branch.
        q_lm, done = levenberg_marquardt(
            robot, T[sel], q_ideal[sel, k], tol_mm=1e-11, tol_rad=1e-13, max_iter=50
        )
        assert done.all()
        assert np.max(np.abs(wrap_angle(q_lm - q_all[sel, k]))) < 1e-9
        assert np.max(np.abs(chain.fk(q_lm)[:, :3, 3] - chain.fk(q_all[sel, k])[:, :3, 3])) < 1e-9
        # The polish moved the ideal solution (the rows are not exact), by little.
        moved = np.max(np.abs(wrap_angle(q_all[sel, k] - q_ideal[sel, k])))
        assert 1e-9 < moved < 0.2
    # The configuration we started from is among the solutions.
    diff = np.abs(wrap_angle(q_all - q[:, None, :])).max(axis=-1)
    assert np.all(np.nanmin(diff, axis=1) < 1e-9)


@pytest.mark.parametrize("robot", NEAR[:1] + NEAR[-2:], ids=lambda r: r.ideal.family)
def test_compiled_polish_agrees_with_the_reference(robot: Robot) -> None:
    q = random_configurations(robot, 200, seed=5)
    T = engine.fk(robot, q)
    for branch in (None, "front-up", "back-down-flip"):
        got, want = engine.ik(robot, T, branch=branch), ik(robot, T, branch=branch)
        assert np.array_equal(got.status, want.status)
        assert np.array_equal(got.branch, want.branch)
        assert np.nanmax(np.abs(got.q - want.q)) < 1e-10
    values, status = engine.evaluate_poses(robot, T, branch="front-up")
    v_ref, s_ref = evaluate_poses_reference(robot, T, branch="front-up")
    assert np.array_equal(status, s_ref)
    ok = np.isfinite(v_ref)
    assert ok.sum() > 50 and np.allclose(values[ok], v_ref[ok], rtol=1e-9, atol=0.0)
    points = np.array([[0.0, 0.0, 0.0], [80.0, 0.0, 0.0], [80.0, 40.0, 0.0], [0.0, 40.0, 0.0]])
    reach = robot.reach
    positions = np.array([[x * reach, y * reach, z * reach] for x in (0.35, 0.55)
                          for y in (-0.3, 0.0, 0.3) for z in (0.0, 0.3)])  # fmt: skip
    angles = np.radians([0.0, 60.0, 150.0])
    got = engine.evaluate_placements(robot, points, positions, angles, per_point=True)
    want = evaluate_placements_reference(robot, points, positions, angles, per_point=True)
    assert np.array_equal(got.point_status, want.point_status)
    fine = np.isfinite(want.point_value)
    assert fine.sum() > 10
    assert np.allclose(got.point_value[fine], want.point_value[fine], rtol=1e-9, atol=0.0)


def test_a_path_keeps_its_branch_on_the_polished_arm() -> None:
    robot = NEAR[presets().index("nachi-sc300f-02")]
    q0 = np.radians([10.0, 20.0, -10.0, 30.0, 40.0, 10.0])
    q = q0 + np.linspace(0.0, 0.3, 40)[:, None] * np.array([1.0, 0.5, -0.5, 1.0, 0.5, 1.0])
    T = engine.fk(robot, q)
    res = ik_path(robot, T, branch="front-up", q_start=q0)
    assert np.all(res.status == Status.OK)
    assert np.max(np.abs(res.q - q)) < 1e-9
    assert len(set(res.branch.tolist())) == 1


M1013 = Path(__file__).parents[1] / "data/vendor/dsr_description2/urdf/m1013.white.urdf"


def test_the_doosan_m1013_as_shipped_is_exact_against_its_urdf_chain() -> None:
    robot = robot_from_urdf(M1013, stiffness=[1e3] * 6)
    assert robot.ideal is not None and robot.ideal.family == "opw"
    assert robot.ideal.twist_rad == pytest.approx(1.571 - np.pi / 2, rel=1e-6)
    assert 0.02 < robot.ideal.offset_mm < 0.03  # axes 5 and 6 meet 0.025 mm off the centre
    assert "near-ideal" in robot.notes
    urdf_q = np.random.default_rng(1013).uniform(-2.5, 2.5, (300, 6))
    T = robot.chain.fk(urdf_q)  # the URDF chain itself: axis-angle products of its joints
    q_all, status = ik_all(robot, T)
    usable = status <= Status.SINGULAR
    assert np.mean(status == Status.NOT_CONVERGED) < 0.01  # close to singularities only
    got = robot.chain.fk(robot.controller_sign * np.where(usable[..., None], q_all, 0.0))
    assert np.max(np.abs(got[..., :3, 3] - T[:, None, :3, 3])[usable]) < 1e-9
    assert np.max(np.abs(got[..., :3, :3] - T[:, None, :3, :3])[usable]) < 1e-11
    back = np.abs(wrap_angle(robot.controller_sign * q_all - urdf_q[:, None, :])).max(axis=-1)
    assert np.all(np.nanmin(back, axis=1) < 1e-9)  # every configuration found again
    compiled = engine.ik(robot, T, branch="front-up")
    assert np.array_equal(compiled.status, ik(robot, T, branch="front-up").status)
