"""General 6R chains: FK and Jacobian on the chain, the exact DH conversion, the geometric
ortho-parallel test and its tolerance."""

from __future__ import annotations

import numpy as np
import pytest

from stiffmap import engine
from stiffmap.model.chain import ANGLE_TOL, KinematicChain
from stiffmap.model.robot import Robot, presets
from stiffmap.model.rotations import (
    matrix_from_axis_angle,
    matrix_from_rpy,
    matrix_from_zyx,
    rpy_from_matrix,
)
from stiffmap.reference.kinematics import fk, jacobian

from conftest import random_configurations


def _chain(robot: Robot, base: np.ndarray | None = None) -> KinematicChain:
    return KinematicChain.from_dh(
        robot.d, robot.a, robot.alpha, robot.theta_offset, base=base, tool=robot.tool
    )


def _random_chain(seed: int) -> KinematicChain:
    rng = np.random.default_rng(seed)
    origins = np.tile(np.eye(4), (6, 1, 1))
    for T in origins:
        T[:3, :3] = matrix_from_zyx(rng.uniform(-np.pi, np.pi, 3))
        T[:3, 3] = rng.uniform(-400.0, 400.0, 3)
    tool = np.eye(4)
    tool[:3, 3] = rng.uniform(-100.0, 100.0, 3)
    return KinematicChain(origins, rng.normal(size=(6, 3)), tool)


@pytest.mark.parametrize("name", presets())
def test_chain_of_dh_rows_has_the_dh_fk_and_jacobian(name: str) -> None:
    robot = Robot.preset(name)
    base = np.eye(4)
    base[:3, :3] = matrix_from_zyx([0.3, -0.2, 1.0])
    base[:3, 3] = [100.0, 50.0, -20.0]
    chain = _chain(robot, base)
    q = random_configurations(robot, 40, seed=1).reshape(4, 10, 6)
    T = fk(robot, q)
    # Rodrigues rotations about the chain's axes against DH matrices: independent routes.
    np.testing.assert_allclose(chain.fk(q), base @ T, atol=1e-9)
    R = base[:3, :3]
    J = jacobian(robot, q)
    np.testing.assert_allclose(chain.jacobian(q)[..., :3, :], R @ J[..., :3, :], atol=1e-9)
    np.testing.assert_allclose(chain.jacobian(q)[..., 3:, :], R @ J[..., 3:, :], atol=1e-12)
    assert chain.fk(q, frames=True).shape == (4, 10, 8, 4, 4)


def test_chain_jacobian_equals_finite_differences() -> None:
    chain = _random_chain(2)
    q = np.random.default_rng(3).uniform(-np.pi, np.pi, 6)
    J = chain.jacobian(q)
    h = 1e-6
    T0 = chain.fk(q)
    for i in range(6):
        dq = np.zeros(6)
        dq[i] = h
        Tp, Tm = chain.fk(q + dq), chain.fk(q - dq)
        np.testing.assert_allclose(J[:3, i], (Tp[:3, 3] - Tm[:3, 3]) / (2 * h), atol=1e-5)
        dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T0[:3, :3].T  # [ω]×
        np.testing.assert_allclose(J[3:, i], [dR[2, 1], dR[0, 2], dR[1, 0]], atol=1e-8)


@pytest.mark.parametrize("name", presets())
def test_conversion_recovers_the_preset_dh_rows(name: str) -> None:
    robot = Robot.preset(name)
    form = _chain(robot).to_dh()
    assert form.closed_form and form.problem is None
    # The chain's joint-6 frame sits at DH frame 5 (from_dh), so d6 moves into the tool.
    np.testing.assert_allclose(form.d[:5], robot.d[:5], atol=1e-9)
    assert form.d[5] == 0.0
    np.testing.assert_allclose(form.a, robot.a, atol=1e-9)
    np.testing.assert_allclose(form.alpha, robot.alpha, atol=1e-12)
    np.testing.assert_allclose(form.theta_offset, robot.theta_offset, atol=1e-12)
    np.testing.assert_array_equal(form.sign, np.ones(6))
    np.testing.assert_allclose(form.base, np.eye(4), atol=1e-12)
    flange = np.eye(4)
    flange[2, 3] = robot.d[5]
    np.testing.assert_allclose(form.tool, flange @ robot.tool, atol=1e-9)
    assert form.deviation_mm < 1e-9 and form.deviation_rad < 1e-12


@pytest.mark.parametrize("seed", range(6))
def test_conversion_of_a_general_chain_is_exact(seed: int) -> None:
    chain = _random_chain(seed)
    form = chain.to_dh()
    assert not form.closed_form and "not perpendicular" in form.problem
    q = np.random.default_rng(seed + 10).uniform(-np.pi, np.pi, (50, 6))
    np.testing.assert_allclose(form.fk(q), chain.fk(q), atol=1e-8)
    assert form.deviation_mm < 1e-8
    # DH frame i−1 carries joint i's axis, up to the joint's sign.
    frames, joints = form.fk(q, frames=True), chain.fk(q, frames=True)
    axes = np.einsum("nkij,kj->nki", joints[:, 1:7, :3, :3], chain.axes)
    np.testing.assert_allclose(frames[:, :6, :3, 2] * form.sign[:, None], axes, atol=1e-12)


def _turned(chain: KinematicChain, joint: int, angle: float) -> KinematicChain:
    """``chain`` with joint ``joint``'s frame (and so its axis and everything after) turned by
    ``angle`` about the x axis of its frame."""
    origins = chain.origins.copy()
    turn = np.eye(4)
    turn[:3, :3] = matrix_from_axis_angle([1.0, 0.0, 0.0], angle)
    origins[joint] = origins[joint] @ turn
    return KinematicChain(origins, chain.axes, chain.tool)


def test_nearly_ortho_parallel_chain_is_detected_and_idealised(nachi: Robot) -> None:
    chain = _chain(nachi)
    near = _turned(chain, 3, 0.3 * ANGLE_TOL)  # axis 4 off by 3e-7 rad
    form = near.to_dh()
    assert form.closed_form
    np.testing.assert_allclose(form.alpha, nachi.alpha, atol=0)  # snapped: exact
    assert 1e-6 < form.deviation_mm < 1e-2  # the idealisation is reported, sub-micrometre
    far = _turned(chain, 3, 1e-3)
    assert far.ortho_parallel_problem() == (
        "axes 3 and 4 are not perpendicular (89.9427 degrees between them)"
    )
    assert not far.to_dh().closed_form
    tilted = _turned(chain, 2, 1e-3)  # axis 3 no longer parallel to axis 2
    assert tilted.ortho_parallel_problem() == (
        "axes 2 and 3 are not parallel (0.0572958 degrees between them)"
    )


def test_robot_of_nearly_ortho_parallel_chain_uses_the_closed_form(nachi: Robot) -> None:
    from stiffmap.reference.ik import ik

    chain = _turned(_chain(nachi), 4, -0.5 * ANGLE_TOL)
    form = chain.to_dh()
    robot = Robot(
        name="near", d=form.d, a=form.a, alpha=form.alpha, theta_offset=form.theta_offset,
        tool=form.tool, joint_limits=nachi.joint_limits, joint_stiffness=nachi.joint_stiffness,
        controller_sign=form.sign, controller_offset=np.zeros(6), home=nachi.home,
        base=form.base,
    )  # fmt: skip
    assert robot.closed_form
    q = random_configurations(nachi, 30, seed=8)
    T = engine.fk(robot, q)
    sol = ik(robot, T, q_prev=q)
    assert sol.ok.all()
    np.testing.assert_allclose(engine.fk(robot, sol.q), T, atol=1e-8)


def test_rpy_round_trip_and_urdf_convention() -> None:
    rpy = np.random.default_rng(4).uniform([-3, -1.5, -3], [3, 1.5, 3], (20, 3))
    R = matrix_from_rpy(rpy)
    np.testing.assert_allclose(rpy_from_matrix(R), rpy, atol=1e-12)
    r, p, y = rpy[0]
    Rx, Ry, Rz = (matrix_from_axis_angle(e, t) for e, t in zip(np.eye(3), (r, p, y), strict=True))
    np.testing.assert_allclose(R[0], Rz @ Ry @ Rx, atol=1e-15)


def test_chain_rejects_zero_axes() -> None:
    with pytest.raises(ValueError, match="non-zero"):
        KinematicChain(np.tile(np.eye(4), (6, 1, 1)), np.zeros((6, 3)), np.eye(4))
