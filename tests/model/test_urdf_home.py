"""The default home of a URDF robot: 0 where the limits allow it, else the middle of the
joint's range, named in the robot's notes; a home given outside the limits is refused."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from stiffmap.errors import InputError
from stiffmap.model.robot import Robot
from stiffmap.model.urdf import robot_from_urdf
from urdf_writer import FLIP, dh_joints, write_urdf

LINKS = ("link_0", "link_8")


def _urdf(tmp_path: Path, limits: dict[int, tuple[float, float]]) -> Path:
    """The Nachi preset as a URDF, with the URDF limits (radians) of some joints replaced."""
    joints = dh_joints(Robot.preset("nachi-sc300f-02"), FLIP)
    for i, limit in limits.items():
        joints[i + 1]["limit"] = limit  # joints[0] is the fixed mount
    return write_urdf(tmp_path / "arm.urdf", joints)


def test_zero_inside_every_range_is_the_home(tmp_path: Path) -> None:
    robot = robot_from_urdf(_urdf(tmp_path, {}), *LINKS, stiffness=[1e6] * 6)
    np.testing.assert_array_equal(robot.controller_from_joints(robot.home), np.zeros(6))
    assert "home" not in robot.notes


def test_a_range_without_zero_gives_its_middle_and_says_so(tmp_path: Path) -> None:
    # Joint 2 may move within [0.5, 1.5] rad only, joint 3 (reversed in the DH model) within
    # [-2, -1]: a clip would put them at 0.5 and -1, on their limits; the middle is 1 and -1.5.
    path = _urdf(tmp_path, {1: (0.5, 1.5), 2: (-2.0, -1.0)})
    robot = robot_from_urdf(path, *LINKS, stiffness=[1e6] * 6)
    u_deg = robot.controller_from_joints(robot.home)  # URDF joint values, degrees
    np.testing.assert_allclose(u_deg, np.degrees([0.0, 1.0, -1.5, 0.0, 0.0, 0.0]), atol=1e-12)
    lo, hi = robot.joint_limits.T  # DH joint variables, radians
    assert np.all((lo < robot.home) & (robot.home < hi))  # strictly inside, on no limit
    assert robot.notes.endswith(
        "No home given and 0 lies outside the limits of some joints: home is the middle of "
        f"their range (joint_a2 {np.degrees(1.0):g}°, joint_a3 {np.degrees(-1.5):g}°, URDF "
        "values)."
    )


def test_a_home_outside_the_limits_is_refused_not_clamped(tmp_path: Path) -> None:
    path = _urdf(tmp_path, {1: (0.5, 1.5)})
    with pytest.raises(
        InputError,
        match="^" + re.escape("argument: home: expected URDF joint values within the limits"),
    ):
        robot_from_urdf(path, *LINKS, stiffness=[1e6] * 6, home=np.zeros(6))
    robot = robot_from_urdf(path, *LINKS, stiffness=[1e6] * 6, home=[0, 0.7, 0, 0, 0, 0])
    np.testing.assert_allclose(robot.controller_from_joints(robot.home)[1], np.degrees(0.7))
    assert "home" not in robot.notes
