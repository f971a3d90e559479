"""Twelve real arms as ROS-Industrial publishes them (URDF and xacro written by the tests from
the published dimensions, see ros_robots.py): they load with the ROS-I defaults, match an
independent FK, run the paper's small study, and every usability point of a ROS user."""

from __future__ import annotations

import math
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from ros_robots import BY_KEY, ROBOTS, RosRobot, reference_fk, write_urdf, write_xacro_package
from stiffmap.cli import main
from stiffmap.engine import fk
from stiffmap.errors import InputError
from stiffmap.model.robot import Robot
from stiffmap.model.urdf import robot_from_urdf
from stiffmap.study import load_study, run_study

K_NM = [1.0e6, 1.0e6, 5.0e5, 1.0e5, 1.0e5, 5.0e4]  # N·m/rad, test values
NACHI_REACH = Robot.preset("nachi-sc300f-02").reach
IDS = [r.key for r in ROBOTS]


def _random_u(r: RosRobot, n: int, seed: int) -> np.ndarray:
    lim = np.radians(np.array(r.limits_deg, dtype=float))
    return np.random.default_rng(seed).uniform(lim[:, 0], lim[:, 1], size=(n, 6))


def _check_fk(robot: Robot, r: RosRobot, T_world_base_link: np.ndarray, seed: int) -> None:
    u = _random_u(r, 40, seed)
    want = np.array([T_world_base_link @ reference_fk(r, x) for x in u])
    np.testing.assert_allclose(robot.chain.fk(u), want, rtol=0, atol=1e-9)
    q = robot.joints_from_controller(np.degrees(u))
    np.testing.assert_allclose(fk(robot, q), want, rtol=0, atol=1e-9)  # the DH conversion


@pytest.mark.parametrize("r", ROBOTS, ids=IDS)
def test_urdf_and_xacro_load_with_ros_defaults_and_match_the_published_fk(
    r: RosRobot, tmp_path: Path
) -> None:
    urdf = robot_from_urdf(write_urdf(r, tmp_path / f"{r.key}.urdf"), stiffness=K_NM)
    top = write_xacro_package(r, tmp_path / "ws")
    xacro = robot_from_urdf(
        top, xacro_args={"prefix": "r1_", "scale": "1.0"}, packages=[tmp_path / "ws"],
        stiffness=K_NM,
    )  # fmt: skip
    for robot, prefix in ((urdf, ""), (xacro, "r1_")):
        assert robot.description.endswith(f"{prefix}base_link -> {prefix}tool0")
        assert robot.chain.joint_names == tuple(prefix + n for n in r.joint_names)
        # Every one of the twelve has a closed form: OPW, or the offset wrist for the URs.
        family = "ortho-parallel" if r.opw is not None else "offset wrist"
        assert robot.closed_form and robot.closed_form_family.startswith(family)
        _check_fk(robot, r, np.eye(4), seed=1)
        lo, hi = np.sort(robot.controller_sign[:, None] * robot.joint_limits, axis=1).T
        np.testing.assert_allclose(np.degrees(lo), [v[0] for v in r.limits_deg], atol=1e-9)
        np.testing.assert_allclose(np.degrees(hi), [v[1] for v in r.limits_deg], atol=1e-9)


@pytest.mark.parametrize("key", ["fanuc_m10ia", "ur5", "kuka_kr16_2"])
def test_the_ros_base_frame_can_be_the_base_link(key: str, tmp_path: Path) -> None:
    """ROS-I's ``base`` is a child of ``base_link`` (Fanuc: at joint-2 height; UR: turned half
    a turn): the chain from it runs up a fixed joint and down the arm."""
    r = BY_KEY[key]
    robot = robot_from_urdf(write_urdf(r, tmp_path / "arm.urdf"), "base", stiffness=K_NM)
    T_base_link_base = np.eye(4)
    if r.style == "fanuc":
        T_base_link_base[2, 3] = r.opw[3]
    if r.style == "ur":
        T_base_link_base = np.diag([-1.0, -1.0, 1.0, 1.0])
    _check_fk(robot, r, np.linalg.inv(T_base_link_base), seed=2)
    if r.style == "fanuc":  # joint 2 sits at the base frame's height: c2 - a2
        assert fk(robot, robot.home)[2, 3] == pytest.approx(r.opw[4] - r.opw[1], abs=1e-9)


def test_a_base_link_behind_a_moving_joint_is_refused(tmp_path: Path) -> None:
    path = write_urdf(BY_KEY["abb_irb2400"], tmp_path / "arm.urdf")
    text = path.read_text().replace(
        "</robot>",
        '  <link name="side"/><joint name="side_joint" type="revolute"><parent link="base_link"/>'
        '<child link="side"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="0" '
        'velocity="1"/></joint>\n</robot>',
    )
    path.write_text(text)
    with pytest.raises(InputError, match=re.escape(
        f"{path}: base_link: the chain from 'side' to 'tool0' runs against revolute joint "
        "'side_joint': expected only fixed joints between base_link and the arm (choose a link "
        "below 'side_joint')"
    )):  # fmt: skip
        robot_from_urdf(path, "side", stiffness=K_NM)


def test_a_base_offset_for_a_urdf_robot(tmp_path: Path) -> None:
    r = BY_KEY["motoman_gp25"]
    B = np.eye(4)
    B[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]  # 90° about z
    B[:3, 3] = [100.0, -200.0, 350.0]
    robot = robot_from_urdf(write_urdf(r, tmp_path / "arm.urdf"), base=B, stiffness=K_NM)
    _check_fk(robot, r, B, seed=3)
    assert robot.closed_form
    study = _study(r, tmp_path, 'urdf = "arm.urdf"\nbase = { xyz = [100.0, -200.0, 350.0], '
                   "rpy = [0.0, 0.0, 90.0] }")  # fmt: skip
    np.testing.assert_allclose(fk(study.robot, study.robot.home), fk(robot, robot.home), atol=1e-9)
    with pytest.raises(InputError, match=re.escape("base: expected a (4, 4) rigid transform")):
        robot_from_urdf(tmp_path / "arm.urdf", base=2 * B, stiffness=K_NM)


# ----------------------------------------------------------------------------- the study
def _study_text(r: RosRobot, robot_lines: str) -> str:
    """The paper's small study (200 mm cubes over x ±500, y 1200…1800, z 800…1400 mm of the
    Nachi, six angles) with the grid scaled by the robot's reach over the Nachi's."""
    cube = round(200.0 * r.reach / NACHI_REACH)  # whole mm, so the spans hold whole cubes

    def span(lo: float, hi: float) -> str:
        return f"[{lo / 200.0 * cube}, {hi / 200.0 * cube}]"

    return f"""
[robot]
{robot_lines}
stiffness = {K_NM}
[[study]]
name = "paper-small-scaled"
angles = [0, 60, 120, 180, 240, 300]
[study.path]
kind = "zigzag"
length = 100.0
width = 100.0
height = 30.0
layer = 10.0
track_width = 20.0
overlap = 0.3
[study.placements]
kind = "grid"
x = {span(-500.0, 500.0)}
y = {span(1200.0, 1800.0)}
z = {span(800.0, 1400.0)}
cube = {cube}
"""


def _study(r: RosRobot, folder: Path, robot_lines: str):
    path = folder / "study.toml"
    path.write_text(_study_text(r, robot_lines))
    return load_study(path)


@pytest.mark.parametrize("r", ROBOTS, ids=IDS)
def test_the_paper_small_study_scaled_to_the_robot_solves_every_reachable_placement(
    r: RosRobot, tmp_path: Path
) -> None:
    write_urdf(r, tmp_path / "arm.urdf")
    study = _study(r, tmp_path, 'urdf = "arm.urdf"')
    assert study.robot.closed_form  # OPW, or the offset wrist for the URs
    table = run_study(study).table
    assert len(table) == 270
    # Nothing is left unsolved: a placement fails only for reach, limits or a singularity.
    assert "not converged" not in set(table["status"])
    assert table["reachable"].sum() >= 27
    assert np.isfinite(table.loc[table["reachable"], "value"]).all()
    # The same arm written as DH rows solves the same placements to the same values.
    dh = study.robot
    plain = replace(dh, chain=None, name="dh")
    again = run_study(replace(study, robot=plain)).table
    assert again["status"].tolist() == table["status"].tolist()
    np.testing.assert_allclose(again["value"], table["value"], rtol=1e-9)


# ----------------------------------------------------------------------------- usability
def test_a_study_with_a_xacro_robot_equals_the_urdf_study(tmp_path: Path) -> None:
    r = BY_KEY["kuka_kr6r700sixx"]
    top = write_xacro_package(r, tmp_path / "ws")
    urdf = write_urdf(r, tmp_path / "arm.urdf")
    lines = (f'urdf = "{top.relative_to(tmp_path).as_posix()}"\npackages = ["ws"]\n'
             'xacro_args = { prefix = "", scale = 1.0 }')  # fmt: skip
    via_xacro = _study(r, tmp_path, lines)
    assert via_xacro.robot.closed_form and via_xacro.branch == "front-up"
    via_urdf = _study(r, tmp_path, f'urdf = "{urdf.name}"')
    a, b = run_study(via_xacro).table, run_study(via_urdf).table
    assert a["status"].tolist() == b["status"].tolist() and a["reachable"].any()
    np.testing.assert_allclose(a["value"], b["value"], rtol=1e-12)


def test_xacro_errors_name_the_missing_package_and_argument(tmp_path: Path) -> None:
    r = BY_KEY["abb_irb2400"]
    top = write_xacro_package(r, tmp_path / "ws")
    # Packages are found below a search folder (tmp_path would find ws/src/<pkg>).
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(InputError, match=re.escape(
        f"{top}: packages: no ROS package 'abb_irb2400_support' in the packages search path "
        f"({empty}); add the folder that holds it"
    )):  # fmt: skip
        robot_from_urdf(top, xacro_args={"scale": "1"}, packages=[empty], stiffness=K_NM)
    with pytest.raises(InputError, match=re.escape(
        f"{top}: xacro_args: no value for the xacro argument 'scale' (the file uses "
        "$(arg scale) and gives no default)"
    )):  # fmt: skip
        robot_from_urdf(top, packages=[tmp_path / "ws"], stiffness=K_NM)
    text = _study_text(r, f'urdf = "{top.as_posix()}"\npackages = ["nowhere"]')
    (tmp_path / "bad.toml").write_text(text)
    with pytest.raises(InputError, match=re.escape(
        f"{tmp_path / 'bad.toml'}: robot.packages: no such folder 'nowhere'"
    )):  # fmt: skip
        load_study(tmp_path / "bad.toml")


def test_robot_show_takes_urdf_and_xacro_whatever_the_extension(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    r = BY_KEY["fanuc_m20ia"]
    xml = write_urdf(r, tmp_path / "m20ia.xml")
    # A hostile robot name must never become a path: the drawing is named after the file.
    xml.write_text(xml.read_text().replace('name="fanuc_m20ia"', 'name="/some/dir/pwned"'))
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    assert main(["robot", "show", str(xml)]) == 0
    out = capsys.readouterr().out
    assert (work / "m20ia.png").stat().st_size > 1000
    assert sorted(p.name for p in work.iterdir()) == ["m20ia.png"]
    assert "chain: URDF joints joint_1, joint_2" in out and "closed-form IK: yes" in out
    top = write_xacro_package(r, tmp_path / "ws")
    arm = top.rename(top.with_name("arm.urdf.xacro"))
    drawings = tmp_path / "drawings"
    drawings.mkdir()
    args = ["robot", "show", str(arm), "--xacro-arg", "scale=1.0", "--xacro-arg", "prefix=a_",
            "--packages", str(tmp_path / "ws"), "--out", str(drawings)]  # fmt: skip
    assert main(args) == 0
    out = capsys.readouterr().out
    assert (drawings / "arm.png").exists()
    assert "URDF joints a_joint_1" in out
    assert main(["robot", "show", str(arm), "--packages", str(tmp_path / "ws")]) == 2
    assert "xacro_args: no value for the xacro argument 'scale'" in capsys.readouterr().err
    assert main(["robot", "show", str(xml), "--xacro-arg", "scale"]) == 2
    assert "--xacro-arg: expected NAME=VALUE, got 'scale'" in capsys.readouterr().err


def test_robot_show_prints_the_full_tool_transform(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    nachi = Robot.preset("nachi-sc300f-02")
    z, y, x = np.radians([10.0, 20.0, 30.0])  # Rz(10°) Ry(20°) Rx(30°), written out
    Rz = np.array([[math.cos(z), -math.sin(z), 0], [math.sin(z), math.cos(z), 0], [0, 0, 1]])
    Ry = np.array([[math.cos(y), 0, math.sin(y)], [0, 1, 0], [-math.sin(y), 0, math.cos(y)]])
    Rx = np.array([[1, 0, 0], [0, math.cos(x), -math.sin(x)], [0, math.sin(x), math.cos(x)]])
    R = Rz @ Ry @ Rx
    tool = np.eye(4)
    tool[:3, :3] = R
    tool[:3, 3] = [1.5, -2.0, 250.0]
    path = tmp_path / "turned.toml"
    replace(nachi, tool=tool).to_file(path)
    assert main(["robot", "show", str(path), "--out", str(tmp_path / "t.png")]) == 0
    line = next(s for s in capsys.readouterr().out.splitlines() if s.startswith("tool "))
    xyz, rpy = re.search(r"xyz \[(.*?)\] mm, rpy \[(.*?)\] deg", line).groups()
    np.testing.assert_allclose([float(v) for v in xyz.split(",")], [1.5, -2.0, 250.0])
    np.testing.assert_allclose([float(v) for v in rpy.split(",")], [30.0, 20.0, 10.0], atol=1e-6)
    assert (tmp_path / "t.png").exists()


def test_a_relative_packages_folder_is_taken_from_the_working_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    r = BY_KEY["motoman_mh12"]
    top = write_xacro_package(r, tmp_path / "ws")
    monkeypatch.chdir(tmp_path)
    robot = robot_from_urdf(
        top.relative_to(tmp_path), xacro_args={"scale": "1"}, packages=["ws"], stiffness=K_NM
    )
    _check_fk(robot, r, np.eye(4), seed=5)
