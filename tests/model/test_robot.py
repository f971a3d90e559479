"""Robot model: presets, robot files (round trip and every kind of bad field)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import stiffmap
from stiffmap import engine
from stiffmap.errors import InputError
from stiffmap.model.robot import Robot, presets
from stiffmap.model.rotations import matrix_from_zyx, zyx_from_matrix

NACHI_TEXT = (
    Path(stiffmap.__file__).parent / "model" / "presets" / "nachi-sc300f-02.toml"
).read_text()


def test_presets_listed_and_named_with_source() -> None:
    names = presets()
    assert {"nachi-sc300f-02", "abb-irb2400", "kuka-kr6-r700-sixx"} <= set(names)
    for name in names:
        robot = Robot.preset(name)
        assert robot.name == name
        assert robot.source, f"{name} names no source"
        assert robot.closed_form


def test_nachi_preset_matches_paper_table_1(nachi: Robot) -> None:
    np.testing.assert_array_equal(nachi.d, [1070, 0, 0, 1300, 0, 0])
    np.testing.assert_array_equal(nachi.a, [340, 910, 200, 0, 0, 0])
    np.testing.assert_allclose(np.degrees(nachi.alpha), [90, 0, 90, -90, 90, 0])
    np.testing.assert_allclose(nachi.tool[:3, 3], [0, 0, 235])
    np.testing.assert_allclose(np.degrees(nachi.joint_limits[0]), [-150, 150])
    # 1.0e6 N·m/rad placeholder, returned in N·mm/rad.
    np.testing.assert_allclose(nachi.joint_stiffness, 1.0e9)
    assert "placeholder" in nachi.notes.lower()


def test_robot_is_immutable(nachi: Robot) -> None:
    with pytest.raises(ValueError, match="read-only"):
        nachi.d[0] = 1.0
    with pytest.raises(AttributeError, match="cannot assign to field 'name'"):
        nachi.name = "other"  # type: ignore[misc]


@pytest.mark.parametrize("name", presets())
def test_file_round_trip(name: str, tmp_path: Path) -> None:
    robot = Robot.preset(name)
    path = tmp_path / "robot.toml"
    robot.to_file(path)
    again = Robot.from_file(path)
    for attr in (
        "d",
        "a",
        "alpha",
        "theta_offset",
        "tool",
        "joint_limits",
        "joint_stiffness",
        "controller_sign",
        "controller_offset",
        "controller_matrix",
        "controller_limits",
        "home",
    ):
        np.testing.assert_allclose(getattr(again, attr), getattr(robot, attr), atol=1e-12)
    assert again.source == robot.source


def test_units_are_applied(tmp_path: Path) -> None:
    text = (
        NACHI_TEXT.replace('length = "mm"', 'length = "m"')
        .replace("d = 1070.0", "d = 1.07")
        .replace("a = 340.0", "a = 0.34")
        .replace("d = 1300.0", "d = 1.3")
        .replace("a = 200.0", "a = 0.2")
        .replace("xyz = [0.0, 0.0, 235.0]", "xyz = [0.0, 0.0, 0.235]")
        .replace('joint_stiffness = "N*m/rad"', 'joint_stiffness = "N*mm/rad"')
    )
    path = tmp_path / "r.toml"
    path.write_text(text.replace("a = 910.0", "a = 0.91"))
    robot = Robot.from_file(path)
    assert robot.d[0] == pytest.approx(1070.0)
    assert robot.a[1] == pytest.approx(910.0)
    assert robot.tool[2, 3] == pytest.approx(235.0)
    np.testing.assert_allclose(robot.joint_stiffness, 1.0e6)
    # 910 "m" -> 910,000 mm: the unit is honoured, so the link is refused with its range.
    path.write_text(text)
    message = r"joint\[1\]\.a: expected a length within \[-100000, 100000\] mm, got 910000 mm$"
    with pytest.raises(InputError, match=message):
        Robot.from_file(path)


def test_controller_mapping_round_trip() -> None:
    kuka = Robot.preset("kuka-kr6-r700-sixx")
    ctrl = np.array([10.0, -90.0, 90.0, 20.0, 30.0, -40.0])
    q = kuka.joints_from_controller(ctrl)
    np.testing.assert_allclose(kuka.controller_from_joints(q), ctrl)
    np.testing.assert_allclose(np.degrees(q), [-10.0, 0.0, 0.0, -20.0, 30.0, 40.0])
    np.testing.assert_allclose(kuka.controller_from_joints(kuka.home), [0, -90, 90, 0, 0, 0])


def test_zyx_round_trip() -> None:
    rng = np.random.default_rng(3)
    angles = rng.uniform([-np.pi, -1.5, -np.pi], [np.pi, 1.5, np.pi], size=(50, 3))
    R = matrix_from_zyx(angles)
    np.testing.assert_allclose(
        R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-12
    )
    np.testing.assert_allclose(zyx_from_matrix(R), angles, atol=1e-12)


BAD_CASES = [
    ("d = 1070.0", 'd = "1070"', "joint[0].d: expected a number, got a string"),
    ("d = 1070.0", "d = nan", "joint[0].d: expected a finite number"),
    ("d = 1070.0", "d = inf", "joint[0].d: expected a finite number"),
    ("d = 1070.0", "d = true", "joint[0].d: expected a number, got a boolean"),
    ("d = 1070.0\n", "", "joint[0].d: missing (required)"),
    (
        "stiffness = 1.0e6\nhome = 90.0",
        "stiffness = -5.0\nhome = 90.0",
        "joint[1].stiffness: expected a positive number",
    ),
    (
        "stiffness = 1.0e6\nhome = 90.0",
        "stifness = 1.0e6\nhome = 90.0",
        "joint[1].stifness: unknown key",
    ),
    ('length = "mm"', 'length = "inch"', "units.length: expected one of mm, m"),
    ('angle = "deg"\n', "", "units.angle: missing (required)"),
    ("lower = -150.0", "lower = 200.0", "joint[0].upper: expected a value above lower"),
    ("xyz = [0.0, 0.0, 235.0]", "xyz = [0.0, 235.0]", "tool.xyz: expected 3 numbers, got 2"),
    ('name = "nachi-sc300f-02"', 'name = "x"\nname = "y"', "not valid TOML"),
    ("home = 90.0", "home = 200.0", "joint[1].home: expected a value within [lower, upper]"),
]


@pytest.mark.parametrize(("old", "new", "message"), BAD_CASES)
def test_bad_robot_file_names_file_field_and_expectation(
    old: str, new: str, message: str, tmp_path: Path
) -> None:
    assert old in NACHI_TEXT
    path = tmp_path / "bad.toml"
    path.write_text(NACHI_TEXT.replace(old, new, 1))
    with pytest.raises(InputError, match=re.escape(message)) as info:
        Robot.from_file(path)
    text = str(info.value)
    assert text.startswith(str(path)), text
    assert message in text
    assert "\n" not in text


def test_wrong_joint_count(tmp_path: Path) -> None:
    cut = NACHI_TEXT[: NACHI_TEXT.rindex("[[joint]]")]
    path = tmp_path / "five.toml"
    path.write_text(cut)
    with pytest.raises(InputError, match="expected 6 \\[\\[joint\\]\\] tables, got 5"):
        Robot.from_file(path)


def test_missing_binary_and_unknown_preset(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no such robot file"):
        Robot.from_file(tmp_path / "nope.toml")
    junk = tmp_path / "junk.toml"
    junk.write_bytes(b"\x00\x01\x02binary")
    with pytest.raises(InputError, match="binary data"):
        Robot.from_file(junk)
    with pytest.raises(InputError, match="unknown preset 'nachi'; expected one of"):
        Robot.preset("nachi")


def test_base_table_rpy_zyx_and_round_trip(tmp_path: Path) -> None:
    def robot_with(base: str) -> Robot:
        path = tmp_path / "b.toml"
        path.write_text(NACHI_TEXT.replace("[tool]", f"[base]\n{base}\n\n[tool]", 1))
        return Robot.from_file(path)

    rpy = robot_with("xyz = [100.0, -20.0, 500.0]\nrpy = [10.0, -20.0, 30.0]")
    zyx = robot_with("xyz = [100.0, -20.0, 500.0]\nzyx = [30.0, -20.0, 10.0]")
    np.testing.assert_allclose(rpy.base[:3, 3], [100.0, -20.0, 500.0])
    np.testing.assert_allclose(rpy.base, zyx.base, atol=1e-15)
    # URDF's rpy: Rz(yaw) Ry(pitch) Rx(roll), written out.
    c, s = np.cos(np.radians([10.0, -20.0, 30.0])), np.sin(np.radians([10.0, -20.0, 30.0]))
    Rx = [[1, 0, 0], [0, c[0], -s[0]], [0, s[0], c[0]]]
    Ry = [[c[1], 0, s[1]], [0, 1, 0], [-s[1], 0, c[1]]]
    Rz = [[c[2], -s[2], 0], [s[2], c[2], 0], [0, 0, 1]]
    np.testing.assert_allclose(rpy.base[:3, :3], np.array(Rz) @ Ry @ Rx, atol=1e-15)
    q = np.radians([10.0, 80.0, 5.0, 0.0, 60.0, 0.0])
    plain = Robot.preset("nachi-sc300f-02")
    np.testing.assert_allclose(engine.fk(rpy, q), rpy.base @ engine.fk(plain, q), atol=1e-9)
    rpy.to_file(tmp_path / "again.toml")
    again = Robot.from_file(tmp_path / "again.toml")
    np.testing.assert_allclose(again.base, rpy.base, atol=1e-12)
    assert again.stiffness_source == rpy.stiffness_source
    with pytest.raises(InputError, match="expected one of 'rpy' or 'zyx', not both") as info:
        robot_with("rpy = [0.0, 0.0, 0.0]\nzyx = [0.0, 0.0, 0.0]")
    assert (
        str(info.value)
        == f"{tmp_path / 'b.toml'}: base.zyx: expected one of 'rpy' or 'zyx', not both"
    )
    assert robot_with("xyz = [0.0, 0.0, 0.0]").base_is_identity


def test_presets_state_their_stiffness_provenance() -> None:
    identified = {"fanuc-r2000ic-165f"}  # from the public tests in tests/data/fanuc-r2000ic
    for name in presets():
        robot = Robot.preset(name)
        assert robot.stiffness_is_placeholder == (name not in identified), name
        assert robot.stiffness_source.startswith(
            "identified" if name in identified else "placeholder"
        )
        assert robot.base_is_identity and robot.chain is None


def test_base_must_be_rigid(nachi: Robot) -> None:
    from dataclasses import replace

    with pytest.raises(ValueError, match="rigid transform"):
        replace(nachi, base=np.diag([2.0, 1.0, 1.0, 1.0]))
