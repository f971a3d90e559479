"""Continuous joints: revolute joints without limits, their angle taken modulo 2π nearest the
previous point of a path. Universal Robots' own UR3e description (wrist 3 continuous,
``tests/data/urdf/ur3e``) and a hand-written Nachi whose joints 4 and 6 are continuous."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from stiffmap import engine
from stiffmap.cli import main
from stiffmap.engine.evaluate import evaluate_placements
from stiffmap.errors import InputError
from stiffmap.model.robot import Robot
from stiffmap.model.rotations import matrix_from_axis_angle
from stiffmap.model.urdf import robot_from_urdf
from stiffmap.paths.placement import TOOL_DOWN
from stiffmap.reference.ik import ik, ik_path
from stiffmap.reference.kinematics import fk
from stiffmap.reference.pipeline import evaluate_placements_reference
from stiffmap.status import Status
from urdf_writer import FLIP, dh_joints, write_urdf

UR3E = Path(__file__).parents[1] / "data" / "urdf" / "ur3e" / "ur3e.urdf"
K_NM = [1.0e5, 1.0e5, 5.0e4, 2.0e4, 2.0e4, 1.0e4]  # N·m/rad, placeholders
NACHI = Robot.preset("nachi-sc300f-02")


def continuous_nachi(tmp_path: Path) -> Robot:
    """The Nachi as a URDF (frames turned away from DH) with joints 4 and 6 continuous: joint 6
    without a ``<limit>``, joint 4 with one whose lower and upper a continuous joint ignores."""
    joints = dh_joints(NACHI, FLIP)
    for j in joints:
        if j["name"] in ("joint_a4", "joint_a6"):
            j["type"] = "continuous"
        if j["name"] == "joint_a6":
            j["limit"] = None
    path = write_urdf(tmp_path / "nachi-continuous.urdf", joints, "nachi")
    return robot_from_urdf(path, stiffness=NACHI.joint_stiffness / 1000.0)


def test_ur3e_loads_from_the_vendor_file_with_wrist_3_continuous() -> None:
    robot = robot_from_urdf(UR3E, stiffness=K_NM)
    assert robot.chain.joint_names[5] == "wrist_3_joint"
    assert robot.continuous.tolist() == [False] * 5 + [True]
    assert robot.joint_limits[5].tolist() == [-np.inf, np.inf]
    np.testing.assert_allclose(
        np.abs(robot.joint_limits[:5, 1]), [2 * np.pi] * 2 + [np.pi] + [2 * np.pi] * 2
    )
    assert robot.closed_form  # UR's offset-wrist family
    # The chain's own FK (URDF joint values) and the DH model agree at random joints.
    rng = np.random.default_rng(3)
    u = rng.uniform(-np.pi, np.pi, (20, 6))
    q = robot.controller_sign * u
    np.testing.assert_allclose(fk(robot, q), robot.chain.fk(u), atol=1e-9)


def test_robot_show_says_continuous(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    png = tmp_path / "ur3e.png"
    assert main(["robot", "show", str(UR3E), "--out", str(png)]) == 0
    rows = capsys.readouterr().out.splitlines()
    table = rows[next(i for i, r in enumerate(rows) if r.startswith(" joint")) + 1 :][:6]
    assert table[5].split()[0] == "6" and "continuous" in table[5]
    assert all("continuous" not in r for r in table[:5])
    assert "-360.0 …   360.0" in table[0]


def test_a_continuous_joint_round_trips_through_a_robot_file(tmp_path: Path) -> None:
    robot = continuous_nachi(tmp_path)
    assert robot.continuous.tolist() == [False, False, False, True, False, True]
    path = tmp_path / "robot.toml"
    robot.to_file(path)
    text = path.read_text()
    assert text.count("continuous = true") == 2
    again = Robot.from_file(path)
    np.testing.assert_array_equal(again.joint_limits, robot.joint_limits)
    np.testing.assert_array_equal(again.continuous, robot.continuous)
    bad = text.replace("continuous = true", "continuous = true\nlower = -10.0", 1)
    path.write_text(bad)
    with pytest.raises(InputError, match=r"joint\[3\]\.lower: a continuous joint has no limits"):
        Robot.from_file(path)


def tool_turns(position: list[float], degrees: np.ndarray) -> np.ndarray:
    """Tool-down poses ``(n, 4, 4)`` at ``position`` turned about the tool axis."""
    T = np.tile(np.eye(4), (len(degrees), 1, 1))
    for k, d in enumerate(np.radians(degrees)):
        T[k, :3, :3] = TOOL_DOWN @ matrix_from_axis_angle([0.0, 0.0, 1.0], d)
    T[:, :3, 3] = position
    return T


def test_a_path_turns_a_continuous_joint_beyond_its_revolute_limits(tmp_path: Path) -> None:
    """The tool turns 600° about its axis in steps of 20°: the Nachi's ±360° joint 6 has to
    jump back a turn at its limit; with joint 6 continuous it turns 600° without a jump, the
    angle nearest the previous point each time, in the reference and compiled IK alike."""
    robot = continuous_nachi(tmp_path)
    steps = np.arange(0.0, 620.0, 20.0)
    T = tool_turns([0.0, 1500.0, 1000.0], steps)
    assert NACHI.joint_limits[5].tolist() == pytest.approx(np.radians([-360.0, 360.0]))
    limited = ik_path(NACHI, T[None], branch="front-up-noflip")
    assert np.max(np.abs(np.diff(limited.q[0, :, 5]))) > np.pi
    res = ik_path(robot, T[None], branch="front-up-noflip")
    assert np.all(res.status == Status.OK)
    q6 = res.q[0, :, 5]
    np.testing.assert_allclose(np.abs(np.diff(q6)), np.radians(20.0), atol=1e-9)
    assert abs(q6[-1] - q6[0]) == pytest.approx(np.radians(600.0), abs=1e-9)
    np.testing.assert_allclose(fk(robot, res.q[0]), T, atol=1e-9)
    # The compiled IK, point by point from the previous solution, gives the same angles.
    prev = robot.home
    for k in range(len(T)):
        sol = engine.ik(robot, T[k], branch="front-up-noflip", q_prev=prev)
        np.testing.assert_allclose(sol.q, res.q[0, k], atol=1e-9)
        prev = sol.q
    # Far from home (q6 = 10 rad), the angle taken is the one nearest it, not one in (−π, π].
    ref = robot.home.copy()
    ref[5] = 10.0
    for solver in (ik, engine.ik):
        q = solver(robot, T[0], branch="front-up-noflip", q_prev=ref).q
        assert abs(q[5] - 10.0) <= np.pi
        np.testing.assert_allclose(fk(robot, q), T[0], atol=1e-9)


def test_a_study_placement_with_continuous_joints(tmp_path: Path) -> None:
    """The study's kernel and the reference agree on a robot with continuous joints, and its
    values are those of the Nachi (the limits do not enter K)."""
    robot = continuous_nachi(tmp_path)
    points = np.array([[0.0, 0.0, 0.0], [100.0, 0.0, 0.0], [100.0, 80.0, 30.0]])
    positions = np.array([[0.0, 1500.0, 1000.0], [-300.0, 1300.0, 900.0]])
    angles = np.radians([0.0, 120.0, 240.0])
    got = evaluate_placements(robot, points, positions, angles, per_point=True)
    want = evaluate_placements_reference(robot, points, positions, angles, per_point=True)
    nachi = evaluate_placements(NACHI, points, positions, angles, per_point=True)
    np.testing.assert_array_equal(got.point_status, want.point_status)
    assert np.all(got.status == Status.OK)
    np.testing.assert_allclose(got.value, want.value, rtol=1e-9)
    np.testing.assert_allclose(got.value, nachi.value, rtol=1e-9)
