"""Forward kinematics and Jacobians: the paper's matrices, finite differences, two frames."""

from __future__ import annotations

import numpy as np
import pytest

from stiffmap import engine
from stiffmap.model.robot import Robot
from stiffmap.model.rotations import transform_from_dh

from conftest import random_configurations


def paper_A(i: int, th: float) -> np.ndarray:
    """The paper's eq. 11–16, typed from the text for the Nachi SC300F-02."""
    C, S = np.cos(th), np.sin(th)
    d1, a1, a2, a3, d4 = 1070.0, 340.0, 910.0, 200.0, 1300.0
    mats = {
        1: [[C, 0, S, a1 * C], [S, 0, -C, a1 * S], [0, 1, 0, d1], [0, 0, 0, 1]],
        2: [[C, -S, 0, a2 * C], [S, C, 0, a2 * S], [0, 0, 1, 0], [0, 0, 0, 1]],
        3: [[C, 0, S, a3 * C], [S, 0, -C, a3 * S], [0, 1, 0, 0], [0, 0, 0, 1]],
        4: [[C, 0, -S, 0], [S, 0, C, 0], [0, -1, 0, d4], [0, 0, 0, 1]],
        5: [[C, 0, S, 0], [S, 0, -C, 0], [0, 1, 0, 0], [0, 0, 0, 1]],
        6: [[C, -S, 0, 0], [S, C, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]],
    }
    return np.array(mats[i], dtype=float)


@pytest.mark.parametrize("theta", [0.0, 0.3, -1.2, 2.5])
def test_link_matrices_equal_paper_eq_11_to_16(nachi: Robot, theta: float) -> None:
    for i in range(6):
        A = transform_from_dh(theta + nachi.theta_offset[i], nachi.d[i], nachi.a[i], nachi.alpha[i])
        np.testing.assert_allclose(A, paper_A(i + 1, theta), atol=1e-12)


def test_fk_is_product_of_paper_matrices(nachi: Robot) -> None:
    q = np.array([0.2, 1.1, -0.4, 0.7, 1.3, -2.0])
    T = np.eye(4)
    for i, th in enumerate(q):
        T = T @ paper_A(i + 1, th)
    T[:3, 3] += 235.0 * T[:3, 2]
    np.testing.assert_allclose(engine.fk(nachi, q), T, atol=1e-9)


def test_issue_check_pose(nachi: Robot) -> None:
    T = engine.fk(nachi, [0, np.pi / 2, 0, 0, 0, 0])
    np.testing.assert_allclose(T[:3, 3], [1875.0, 0.0, 2180.0], atol=1e-9)
    np.testing.assert_allclose(T[:3, 2], [1.0, 0.0, 0.0], atol=1e-12)  # tool along +x


def test_fk_frames_and_batch_shapes(preset_robot: Robot) -> None:
    q = random_configurations(preset_robot, 24, seed=1).reshape(2, 3, 4, 6)
    frames = engine.fk(preset_robot, q, frames=True)
    assert frames.shape == (2, 3, 4, 8, 4, 4)
    np.testing.assert_allclose(frames[..., 7, :, :], engine.fk(preset_robot, q))
    np.testing.assert_allclose(frames[..., 0, :, :], np.broadcast_to(np.eye(4), (2, 3, 4, 4, 4)))
    # Element-by-element equals batched.
    flat = q.reshape(-1, 6)
    one = np.stack([engine.fk(preset_robot, x) for x in flat])
    np.testing.assert_allclose(one, engine.fk(preset_robot, q).reshape(-1, 4, 4), atol=1e-12)


def _rotvec(R: np.ndarray) -> np.ndarray:
    angle = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return w * (0.5 if angle < 1e-12 else angle / (2 * np.sin(angle)))


def test_jacobian_equals_finite_differences(preset_robot: Robot) -> None:
    h = 1e-6
    for q in random_configurations(preset_robot, 8, seed=2):
        J = engine.jacobian(preset_robot, q)
        T0 = engine.fk(preset_robot, q)
        fd = np.empty((6, 6))
        for j in range(6):
            dq = np.zeros(6)
            dq[j] = h
            Tp, Tm = engine.fk(preset_robot, q + dq), engine.fk(preset_robot, q - dq)
            fd[:3, j] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
            wp = _rotvec(Tp[:3, :3] @ T0[:3, :3].T)
            wm = _rotvec(Tm[:3, :3] @ T0[:3, :3].T)
            fd[3:, j] = (wp - wm) / (2 * h)
        np.testing.assert_allclose(J[:3], fd[:3], atol=1e-5 * preset_robot.reach)
        np.testing.assert_allclose(J[3:], fd[3:], atol=1e-8)


def test_tool_jacobian_by_pauls_method_is_base_jacobian_rotated(preset_robot: Robot) -> None:
    q = random_configurations(preset_robot, 50, seed=4)
    Jb = engine.jacobian(preset_robot, q, frame="base")
    Jt = engine.jacobian(preset_robot, q, frame="tool")
    R = engine.fk(preset_robot, q)[..., :3, :3]
    rotated = np.concatenate([R @ Jt[..., :3, :], R @ Jt[..., 3:, :]], axis=-2)
    np.testing.assert_allclose(rotated, Jb, atol=1e-9 * preset_robot.reach)


def test_jacobian_rejects_unknown_frame(nachi: Robot) -> None:
    with pytest.raises(ValueError, match="frame must be"):
        engine.jacobian(nachi, np.zeros(6), frame="world")  # type: ignore[arg-type]


def test_base_transform_starts_every_frame(nachi: Robot) -> None:
    from dataclasses import replace

    from stiffmap.model.rotations import matrix_from_zyx
    from stiffmap.reference.kinematics import fk, jacobian

    base = np.eye(4)
    base[:3, :3] = matrix_from_zyx([0.5, -0.3, 2.0])
    base[:3, 3] = [250.0, -100.0, 400.0]
    moved = replace(nachi, base=base)
    q = random_configurations(nachi, 30, seed=11).reshape(3, 10, 6)
    frames = fk(moved, q, frames=True)
    np.testing.assert_array_equal(frames[..., 0, :, :], np.broadcast_to(base, (3, 10, 4, 4)))
    np.testing.assert_allclose(frames, base @ fk(nachi, q, frames=True), atol=1e-9)
    R = base[:3, :3]
    J, J0 = jacobian(moved, q), jacobian(nachi, q)
    np.testing.assert_allclose(J[..., :3, :], R @ J0[..., :3, :], atol=1e-9)
    np.testing.assert_allclose(J[..., 3:, :], R @ J0[..., 3:, :], atol=1e-12)
    # Relative to the TCP nothing changes; the two frames still satisfy J_base = diag(R, R) J_tool.
    Jt = jacobian(moved, q, frame="tool")
    np.testing.assert_allclose(Jt, jacobian(nachi, q, frame="tool"), atol=1e-9)
    Rt = frames[..., 7, :3, :3]
    np.testing.assert_allclose(J[..., :3, :], Rt @ Jt[..., :3, :], atol=1e-9)
