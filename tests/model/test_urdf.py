"""Robots from URDF files written by the tests: the Nachi preset (ortho-parallel) and a variant
with a wrist offset (not), stiffness side files, bad files, and studies with a URDF robot."""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import stiffmap
from stiffmap import engine
from stiffmap.errors import InputError
from stiffmap.model.robot import Robot
from stiffmap.model.urdf import robot_from_urdf
from stiffmap.reference.stiffness import cartesian_stiffness
from stiffmap.study import load_study, parse_study, run_study
from urdf_writer import FLIP, dh_joints, nachi_urdf, write_urdf

from conftest import random_configurations, zigzag_study

LINKS = ("link_0", "link_8")
K_NM = [1.2e6, 1.1e6, 9.0e5, 2.0e5, 1.5e5, 1.0e5]  # N·m/rad


@pytest.fixture
def nachi_file(tmp_path: Path) -> Path:
    return nachi_urdf(tmp_path / "nachi.urdf")


def _urdf_robot(path: Path, **kw) -> Robot:
    nachi = Robot.preset("nachi-sc300f-02")
    kw.setdefault("stiffness", [1.0e6] * 6)
    return robot_from_urdf(path, *LINKS, home=FLIP * nachi.home, **kw)


def test_nachi_urdf_equals_the_dh_preset(nachi: Robot, nachi_file: Path) -> None:
    robot = _urdf_robot(nachi_file)
    assert robot.closed_form and robot.chain is not None
    # The reversed axis of joint 3 (antiparallel to 2) is turned back: sign −1; joint 5's
    # reversal is absorbed by the DH frames.
    np.testing.assert_array_equal(robot.controller_sign, [1, 1, -1, 1, 1, 1])
    q = random_configurations(nachi, 200, seed=3)
    u = FLIP * q  # the URDF (controller) joint values of the same configurations
    q_u = robot.joints_from_controller(np.degrees(u))
    T = engine.fk(nachi, q)
    np.testing.assert_allclose(engine.fk(robot, q_u), T, atol=1e-9)
    np.testing.assert_allclose(robot.chain.fk(u), T, atol=1e-9)  # the chain itself
    # Jacobians with respect to the URDF values: dq/du = diag(sign) resp. diag(FLIP).
    J_u = engine.jacobian(robot, q_u) * robot.controller_sign
    np.testing.assert_allclose(J_u, engine.jacobian(nachi, q) * FLIP, atol=1e-9)
    np.testing.assert_allclose(robot.chain.jacobian(u), J_u, atol=1e-9)
    K = cartesian_stiffness(engine.jacobian(robot, q_u), robot.joint_stiffness).K
    K_ref = cartesian_stiffness(engine.jacobian(nachi, q), nachi.joint_stiffness).K
    np.testing.assert_allclose(K, K_ref, rtol=1e-9, atol=1e-9 * np.abs(K_ref).max())
    # The closed form solves the same poses to the same configurations, on the same branches.
    for branch, ref in ((None, q), ("front-up", None)):
        sol = engine.ik(robot, T, branch=branch, q_prev=None if ref is None else q_u)
        want = engine.ik(nachi, T, branch=branch, q_prev=ref)
        np.testing.assert_array_equal(sol.status, want.status)
        ok = sol.ok
        assert ok.sum() > 50
        np.testing.assert_allclose(engine.fk(robot, sol.q[ok]), T[ok], atol=1e-8)
        u_sol = robot.controller_from_joints_rad(sol.q[ok])
        np.testing.assert_allclose(u_sol, FLIP * want.q[ok], atol=1e-8)
    np.testing.assert_allclose(np.sort(robot.joint_limits, axis=1), nachi.joint_limits)


def test_nachi_urdf_gives_the_presets_study_results(nachi_file: Path) -> None:
    study = load_study_text(SMALL_STUDY.replace("URDF", nachi_file.as_posix()), nachi_file)
    via_urdf = run_study(study).table
    preset = run_study(replace(study, robot=Robot.preset("nachi-sc300f-02"))).table
    assert study.branch == "front-up"
    for col in ("status", "reachable", "rank", "n_failed"):
        assert via_urdf[col].tolist() == preset[col].tolist()
    assert via_urdf["reachable"].any()
    np.testing.assert_allclose(via_urdf["value"], preset["value"], rtol=1e-9)


SMALL_STUDY = zigzag_study(
    "small",
    angles=(0, 120),
    height=20.0,
    placements='kind = "list"\n'
    "positions = [[0.0, 1500.0, 1000.0], [300.0, 1700.0, 600.0], [0.0, 4000.0, 1000.0]]",
    head='[robot]\nurdf = "URDF"\nbase_link = "link_0"\ntip_link = "link_8"\n'
    "stiffness = [1.0e6, 1.0e6, 1.0e6, 1.0e6, 1.0e6, 1.0e6]\n"
    "home = [0.0, 90.0, 0.0, 0.0, 0.0, 0.0]\n",
)


def load_study_text(text: str, near: Path) -> stiffmap.study.Study:
    path = near.parent / "study.toml"
    path.write_text(text)
    return load_study(path)


def test_wrist_offset_urdf_is_general_and_solved_numerically(tmp_path: Path) -> None:
    path = nachi_urdf(tmp_path / "offset.urdf", wrist_offset=30.0)
    robot = robot_from_urdf(path, stiffness=K_NM)  # the root and the only end link
    assert not robot.closed_form
    assert robot.closed_form_problem == "axes 5 and 6 do not meet (30 mm apart)"
    q = random_configurations(robot, 50, seed=4)
    u = robot.controller_from_joints_rad(q)
    np.testing.assert_allclose(engine.fk(robot, q), robot.chain.fk(u), atol=1e-9)
    np.testing.assert_allclose(
        engine.jacobian(robot, q) * robot.controller_sign, robot.chain.jacobian(u), atol=1e-9
    )
    np.testing.assert_allclose(robot.joint_stiffness, np.array(K_NM) * 1e3)
    T = robot.chain.fk(u[:10])
    sol = engine.ik(robot, T, q_prev=q[:10] + 0.02)
    assert sol.ok.all()
    np.testing.assert_allclose(robot.chain.fk(robot.controller_from_joints_rad(sol.q)), T,
                               atol=1e-6)  # fmt: skip


def test_wrist_offset_urdf_runs_through_a_study_file(tmp_path: Path) -> None:
    path = nachi_urdf(tmp_path / "offset.urdf", wrist_offset=30.0)
    (tmp_path / "k.toml").write_text(
        f'units = "N*m/rad"\nsource = "placeholder: test values"\nstiffness = {K_NM}\n'
    )
    text = SMALL_STUDY.replace('"URDF"', '"offset.urdf"').replace(
        "stiffness = [1.0e6, 1.0e6, 1.0e6, 1.0e6, 1.0e6, 1.0e6]", 'stiffness_file = "k.toml"'
    )
    text = text.replace("[0.0, 4000.0, 1000.0]", "[0.0, 1500.0, 1100.0]")
    study = load_study_text(text, path)
    assert study.branch is None and study.robot.stiffness_is_placeholder
    table = run_study(study).table
    assert len(table) == 6 and table["reachable"].all()
    assert np.isfinite(table["value"]).all()


def test_stiffness_side_file_by_joint_name_and_units(nachi_file: Path, tmp_path: Path) -> None:
    names = [f"joint_a{i}" for i in range(1, 7)]
    body = "\n".join(f"{n} = {k * 1e3}" for n, k in zip(names[::-1], K_NM[::-1], strict=True))
    side = tmp_path / "k.toml"
    side.write_text(f'units = "N*mm/rad"\nsource = "identified: test"\n[stiffness]\n{body}\n')
    robot = robot_from_urdf(nachi_file, *LINKS, stiffness_file=side)
    np.testing.assert_allclose(robot.joint_stiffness, np.array(K_NM) * 1e3)
    assert robot.stiffness_source == "identified: test" and not robot.stiffness_is_placeholder
    by_name = robot_from_urdf(nachi_file, *LINKS, stiffness=dict(zip(names, K_NM, strict=True)))
    np.testing.assert_allclose(by_name.joint_stiffness, robot.joint_stiffness)


def test_extra_tool_transform(nachi_file: Path) -> None:
    tool = np.eye(4)
    tool[:3, 3] = [10.0, 0.0, 50.0]
    plain, tooled = _urdf_robot(nachi_file), _urdf_robot(nachi_file, tool=tool)
    q = random_configurations(plain, 5, seed=5)
    np.testing.assert_allclose(engine.fk(tooled, q), engine.fk(plain, q) @ tool, atol=1e-9)
    assert tooled.closed_form


# ---------------------------------------------------------------------- bad inputs
def _six_revolute(n: int = 6, kinds: dict[int, str] | None = None) -> list[dict]:
    joints = []
    for i in range(n):
        origin = np.eye(4)
        origin[:3, 3] = [0.0, 0.0, 100.0 * (i + 1)]
        kind = (kinds or {}).get(i, "revolute")
        joints.append({"name": f"j{i + 1}", "type": kind, "origin": origin,
                       "axis": [0.0, 1.0, 0.0], "limit": (-1.0, 1.0)})  # fmt: skip
    return joints


def _message(path: Path, **kw) -> str:
    kw.setdefault("stiffness", K_NM)
    # Every message starts with where the bad value came from: the file or the argument.
    with pytest.raises(InputError, match=f"^({re.escape(str(path))}|argument): ") as info:
        robot_from_urdf(path, **kw)
    text = str(info.value)
    assert "\n" not in text
    return text


def test_bad_urdfs_have_exact_one_line_messages(nachi_file: Path, tmp_path: Path) -> None:
    f = nachi_file
    assert _message(f, base_link="link_0", tip_link="flange") == (
        f"{f}: tip_link: no link named 'flange' (links: link_0, link_1, link_2, link_3, "
        "link_4, link_5, link_6, link_7, ...)"
    )
    assert _message(f, base_link="link_3", tip_link="link_1") == (
        f"{f}: tip_link: link 'link_1' is not below base_link 'link_3'"
    )
    prismatic = write_urdf(tmp_path / "p.urdf", _six_revolute(kinds={2: "prismatic"}))
    assert _message(prismatic) == (
        f"{prismatic}: joint 'j3': type 'prismatic', expected revolute, continuous or fixed "
        "(a 6R arm)"
    )
    five = write_urdf(tmp_path / "five.urdf", _six_revolute(n=5))
    assert _message(five) == (
        f"{five}: chain 'link_0' -> 'link_5': has 5 revolute joints (j1, j2, j3, j4, j5), "
        "expected 6"
    )
    seven = write_urdf(tmp_path / "seven.urdf", _six_revolute(n=7))
    assert "has 7 revolute joints" in _message(seven)
    assert _message(f, base_link=LINKS[0], tip_link=LINKS[1], stiffness=None) == (
        f"{f}: stiffness: missing: URDF has no joint stiffness; give a stiffness file or the "
        "values (N*m/rad), one per joint"
    )
    assert _message(f, stiffness={"joint_a1": 1.0}) == (
        "argument: stiffness: no value for joint 'joint_a2'; expected one for each of "
        "joint_a1, joint_a2, joint_a3, joint_a4, joint_a5, joint_a6"
    )
    assert _message(f, stiffness=[1.0, 2.0]) == "argument: stiffness: expected 6 numbers, got 2"
    nolimit = _six_revolute()
    nolimit[4]["limit"] = None
    nolimit_file = write_urdf(tmp_path / "nolimit.urdf", nolimit)
    assert _message(nolimit_file) == (
        f"{nolimit_file}: joint 'j5': missing <limit lower upper> (radians)"
    )
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='a'>")
    assert _message(broken).startswith(f"{broken}: not well-formed XML (")
    other = tmp_path / "other.urdf"
    other.write_text("<sdf/>")
    assert (
        _message(other) == f"{other}: root element <sdf>, expected <robot> (neither URDF nor xacro)"
    )
    assert _message(tmp_path / "none.urdf") == f"{tmp_path / 'none.urdf'}: no such URDF file"


def test_bad_stiffness_file(nachi_file: Path, tmp_path: Path) -> None:
    side = tmp_path / "k.toml"
    side.write_text('units = "N*m/rad"\n[stiffness]\njoint_a1 = 1.0\njoint_b2 = 2.0\n')
    with pytest.raises(InputError, match=r"stiffness\.joint_b2: unknown key") as info:
        robot_from_urdf(nachi_file, *LINKS, stiffness_file=side)
    assert str(info.value) == (
        f"{side}: stiffness.joint_b2: unknown key; expected one of joint_a1, joint_a2, "
        "joint_a3, joint_a4, joint_a5, joint_a6"
    )
    side.write_text('units = "N*m/rad"\n')
    with pytest.raises(InputError, match="stiffness: missing: one value per joint") as info:
        robot_from_urdf(nachi_file, *LINKS, stiffness_file=side)
    assert str(info.value) == (
        f"{side}: stiffness: missing: one value per joint (joint_a1, joint_a2, joint_a3, "
        "joint_a4, joint_a5, joint_a6)"
    )


def test_study_file_urdf_errors(nachi_file: Path) -> None:
    base = nachi_file.parent
    no_k = SMALL_STUDY.replace("URDF", "nachi.urdf").replace(
        "stiffness = [1.0e6, 1.0e6, 1.0e6, 1.0e6, 1.0e6, 1.0e6]\n", ""
    )
    with pytest.raises(InputError, match=r"robot\.stiffness: missing: a URDF robot needs") as info:
        parse_study(no_k, source="s.toml", base=base)
    assert str(info.value) == (
        "s.toml: robot.stiffness: missing: a URDF robot needs its joint stiffness, as "
        "'stiffness' (N*m/rad, six numbers or a table by joint name) or 'stiffness_file'"
    )
    short = SMALL_STUDY.replace("URDF", "nachi.urdf").replace("1.0e6, 1.0e6]", "1.0e6]")
    with pytest.raises(InputError, match=r"^s\.toml: robot\.stiffness: expected 6 numbers"):
        parse_study(short, source="s.toml", base=base)
    with pytest.raises(InputError, match=r"^s\.toml: robot\.tip_link: only for a URDF robot"):
        parse_study('[robot]\npreset = "nachi-sc300f-02"\ntip_link = "x"\n' + SMALL_STUDY[
            SMALL_STUDY.index("[[study]]"):], source="s.toml", base=base)  # fmt: skip


def test_cli_study_with_a_urdf_robot(nachi_file: Path, tmp_path: Path) -> None:
    from stiffmap.cli import main

    study = tmp_path / "study.toml"
    study.write_text(SMALL_STUDY.replace('"URDF"', '"nachi.urdf"'))
    assert main(["study", str(study), "--out", str(tmp_path / "out")]) == 0
    text = (tmp_path / "out" / "results.csv").read_text()
    assert text.count("\n") == 7 and ",ok," in text


def test_joint_1_about_minus_z_keeps_the_branch_names(tmp_path: Path) -> None:
    """ROS-Industrial KUKA files turn joint 1 about -z. DH frame 0 still points up, so
    "front-up" is the same physical configuration as for the preset (elbow above the line)."""
    nachi = Robot.preset("nachi-sc300f-02")
    flip = FLIP * np.array([-1.0, 1, 1, 1, 1, 1])
    path = write_urdf(tmp_path / "down.urdf", dh_joints(nachi, flip), "nachi")
    robot = robot_from_urdf(path, *LINKS, stiffness=[1.0e6] * 6, home=flip * nachi.home)
    assert robot.controller_sign[0] == -1.0 and robot.base[2, 2] == pytest.approx(1.0)
    T = engine.fk(nachi, random_configurations(nachi, 40, seed=12))
    want = engine.ik(nachi, T, branch="front-up")
    got = engine.ik(robot, T, branch="front-up")
    ok = want.ok & got.ok
    assert ok.sum() > 20
    np.testing.assert_allclose(engine.fk(robot, got.q[ok]), T[ok], atol=1e-7)
    # Shoulder and elbow (joints 1-3) are what the branch fixes; the wrist is either.
    np.testing.assert_allclose(
        robot.controller_from_joints(got.q[ok])[:, :3],
        np.degrees(flip * want.q[ok])[:, :3],
        atol=1e-7,
    )


def test_more_bad_urdfs(nachi_file: Path, tmp_path: Path) -> None:
    joints = _six_revolute()
    loop = write_urdf(tmp_path / "loop.urdf", joints).read_text()
    loop = loop.replace(
        "</robot>",
        '  <joint name="back" type="fixed"><parent link="link_3"/><child link="link_1"/>'
        "</joint>\n</robot>",
    )
    (tmp_path / "loop.urdf").write_text(loop)
    assert _message(tmp_path / "loop.urdf", base_link="link_0", tip_link="link_6") == (
        f"{tmp_path / 'loop.urdf'}: joint 'back': link 'link_1' is already the child of joint "
        "'j1': expected a tree of links"
    )
    two = write_urdf(tmp_path / "two.urdf", joints).read_text()
    (tmp_path / "two.urdf").write_text(
        two.replace('<axis xyz="0.0 1.0 0.0"/>', '<axis xyz="0 1"/>', 1)
    )
    assert _message(tmp_path / "two.urdf") == (
        f"{tmp_path / 'two.urdf'}: joint 'j1': <axis xyz>: expected 3 finite numbers (plain "
        "decimals), got '0 1'"
    )
    degrees = [dict(j, limit=(-190.0, 45.0)) if j["name"] == "j2" else j for j in joints]
    deg_file = write_urdf(tmp_path / "deg.urdf", degrees)
    assert _message(deg_file) == (
        f"{deg_file}: joint 'j2': limits -190, 45 are more than two turns: URDF limits are "
        "radians (degrees written by mistake?)"
    )
    assert _message(nachi_file, base_link=LINKS[0], tip_link=LINKS[1], stiffness=["a"] * 6) == (
        "argument: stiffness[0]: expected a number, got a string ('a')"
    )


def test_nearly_parallel_axes_of_a_general_arm_fall_back_with_a_note(tmp_path: Path) -> None:
    """Axes parallel but for rounding (90° written as 1.5708 rad) put the exact common normal
    far away, so no exact DH model holds; the arm still loads, those axes taken as parallel,
    with a note naming them and what it costs."""
    joints = _six_revolute()
    tilt = np.eye(4)
    tilt[:3, :3] = stiffmap.model.chain.matrix_from_axis_angle([1.0, 0.0, 0.0], 2e-6)
    joints[2]["origin"] = joints[2]["origin"] @ tilt  # axis 3 off axis 2 by 2 µrad
    joints[3]["axis"] = [0.0, 0.0, 1.0]  # not ortho-parallel
    path = write_urdf(tmp_path / "near.urdf", joints)
    robot = robot_from_urdf(path, stiffness=K_NM)
    assert "No exact DH model" in robot.notes
    assert "axes 2 and 3 (2e-06 rad from parallel) put their common normal far away" in robot.notes
    urdf_q = np.random.default_rng(3).uniform(-1.0, 1.0, (20, 6))
    dh = engine.fk(robot, robot.controller_sign * urdf_q)
    moved = np.abs(dh[:, :3, 3] - robot.chain.fk(urdf_q)[:, :3, 3])
    assert 1e-6 < moved.max() < 0.1
    exact = _six_revolute()
    exact[3]["axis"] = [0.0, 0.0, 1.0]
    robot = robot_from_urdf(write_urdf(tmp_path / "exact.urdf", exact), stiffness=K_NM)
    assert not robot.closed_form
