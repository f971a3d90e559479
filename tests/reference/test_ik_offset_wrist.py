"""Closed-form IK of offset-wrist arms (Universal Robots' geometry), NumPy reference: against
FK, branch geometry, singularities, the numeric solver, and the family's detection."""

from __future__ import annotations

import numpy as np
import pytest

from offset_wrist_arms import ROBOTS, ur
from stiffmap.errors import InputError
from stiffmap.model.robot import Robot
from stiffmap.reference.ik import BRANCHES, ik, ik_all, ik_numeric
from stiffmap.reference.kinematics import fk, jacobian
from stiffmap.status import Status


def _angle_gap(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    return np.max(np.abs(np.mod(q1 - q2 + np.pi, 2 * np.pi) - np.pi), axis=-1)


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_every_solution_reproduces_the_pose_and_contains_q(robot: Robot) -> None:
    assert robot.closed_form and robot.opw is None and robot.offset_wrist is not None
    q = np.random.default_rng(3).uniform(-np.pi, np.pi, (2000, 6))
    T = fk(robot, q)
    sol, status = ik_all(robot, T)
    usable = status <= Status.SINGULAR
    assert usable.sum(axis=-1).min() >= 1
    err = np.max(np.abs(fk(robot, sol[usable]) - np.repeat(T, 8, axis=0)[usable.ravel()]))
    assert err < 1e-9  # mm (and rotation entries)
    gap = np.where(usable, _angle_gap(sol, q[:, None, :]), np.inf)
    assert np.all(gap.min(axis=-1) < 1e-7)
    # A generic pose of this family has eight distinct solutions.
    assert np.mean(usable.all(axis=-1)) > 0.5


def test_branch_names_have_their_geometric_meaning() -> None:
    robot = ur("ur5")
    q = np.random.default_rng(4).uniform(-np.pi, np.pi, (500, 6))
    sol, status = ik_all(robot, fk(robot, q))
    frames = fk(robot, np.where(np.isnan(sol), 0.0, sol), frames=True)
    for k, name in enumerate(BRANCHES):
        shoulder, elbow, wrist = name.split("-")
        ok = status[:, k] <= Status.SINGULAR
        F = frames[ok, k]
        o5 = F[:, 5, :3, 3]  # where axes 5 and 6 cross
        x1 = F[:, 1, :3, 0]
        radial = np.sum(o5[:, :2] * x1[:, :2], axis=-1)
        assert np.all(radial >= -1e-6) if shoulder == "front" else np.all(radial <= 1e-6)
        # Joint 3's axis (origin of frame 2) against the line from joint 2's axis (origin of
        # frame 1) to joint 4's axis (origin of frame 3), in frame 1's x-y plane, whose y axis
        # is the world's vertical (alpha1 = +90 degrees): above when seen from the side the
        # line points to.
        R1 = F[:, 1, :3, :3]
        E = np.einsum("nji,nj->ni", R1, F[:, 2, :3, 3] - F[:, 1, :3, 3])
        W = np.einsum("nji,nj->ni", R1, F[:, 3, :3, 3] - F[:, 1, :3, 3])
        assert np.allclose(R1[:, 2, 1], 1.0)
        cross = np.sign(W[:, 0]) * (W[:, 0] * E[:, 1] - W[:, 1] * E[:, 0])
        assert np.all(cross >= -1e-6) if elbow == "up" else np.all(cross <= 1e-6)
        s5 = np.sin(sol[ok, k, 4] + robot.theta_offset[4])
        assert np.all(s5 >= -1e-12) if wrist == "noflip" else np.all(s5 <= 1e-12)


def test_singularities_are_reported() -> None:
    robot = ur("ur5")
    stretched = fk(robot, [0.3, -1.0, 0.0, -0.5, 1.0, 0.2])  # θ3 = 0: elbow
    wrist = fk(robot, [0.3, -1.0, 1.0, -0.5, 0.0, 0.2])  # θ5 = 0: axis 6 ∥ axes 2-4
    for T in (stretched, wrist):
        sol, status = ik_all(robot, T)
        assert Status.SINGULAR in status
        sing = status == Status.SINGULAR
        np.testing.assert_allclose(fk(robot, sol[sing]), np.broadcast_to(T, (sing.sum(), 4, 4)),
                                   atol=1e-9)  # fmt: skip
        assert np.linalg.svd(jacobian(robot, sol[sing]), compute_uv=False)[:, -1].max() < 1e-6
    # Shoulder: o5 in the plane through axis 1 parallel to axis 2 (ρ = 0).
    T = fk(robot, [0.0, -1.0, 1.0, -0.5, 1.0, 0.2])
    R, p = T[:3, :3], T[:3, 3]
    o5 = p - robot.d[5] * R[:, 2]
    z1 = np.array([0.0, -1.0, 0.0])  # axis 2 at θ1 = 0
    radial = o5 - (o5 @ z1) * z1
    T_sh = T.copy()
    T_sh[:2, 3] -= radial[:2]
    _, status = ik_all(robot, T_sh)
    assert np.all((status == Status.SINGULAR) | (status == Status.UNREACHABLE))
    assert Status.SINGULAR in status
    far = fk(robot, np.zeros(6))
    far[:3, 3] += 3000.0  # beyond the reach of every branch
    assert np.all(ik_all(robot, far)[1] == Status.UNREACHABLE)


def test_agrees_with_the_numeric_solver() -> None:
    robot = ur("ur10")
    q = np.random.default_rng(7).uniform(-np.pi, np.pi, (300, 6))
    T = fk(robot, q)
    num = ik_numeric(robot, T, q0=q + 0.05)
    closed = ik(robot, T, q_prev=num.q)
    assert num.ok.mean() > 0.99
    ok = num.ok & closed.ok
    gap = _angle_gap(num.q[ok], closed.q[ok])
    # The numeric solver stops within 1e-7 mm; near the wrist singularity (sin θ5 → 0) that
    # pose error is a larger joint error, so the tight bound holds away from it.
    clear = np.abs(np.sin(closed.q[ok, 4])) > 0.05
    assert clear.mean() > 0.9
    assert np.all(gap[clear] < 1e-7)
    assert np.all(gap < 1e-5)


def test_other_geometries_are_not_taken_for_the_family() -> None:
    tilted = ur("ur5", alpha=np.radians([90.0, 0.0, 1.0, 90.0, -90.0, 0.0]))
    wrist_offset = ur("ur5", a=[0.0, -425.0, -392.25, 0.0, 5.0, 0.0])
    assert not tilted.closed_form and not wrist_offset.closed_form
    with pytest.raises(InputError, match="no closed-form IK"):
        ik_all(tilted, np.eye(4))
