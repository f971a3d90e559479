"""Link inertias in robot files and URDF files: read, written back, refused in one line."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from stiffmap.errors import InputError
from stiffmap.model.robot import Robot
from stiffmap.model.urdf import read_urdf_chain, robot_from_urdf
from stiffmap.reference.dynamics import mass_matrix

VENDOR = Path(__file__).parent.parent / "data" / "vendor"
IRB120 = VENDOR / "abb_irb120_support/urdf/irb120_3_58.expected.urdf"
K_NM = [4.0e5, 3.5e5, 2.0e5, 6.0e4, 5.0e4, 3.0e4]


def test_a_urdf_robots_inertias_survive_its_robot_file(tmp_path: Path) -> None:
    robot = robot_from_urdf(IRB120, stiffness=K_NM)
    assert robot.inertia is not None
    assert robot.inertia.source.startswith("URDF") and "<inertial>" in robot.inertia.source
    path = tmp_path / "irb120.toml"
    robot.to_file(path)
    text = path.read_text()
    assert text.count("mass_kg") == 6
    again = Robot.from_file(path)
    np.testing.assert_allclose(again.inertia.mass, robot.inertia.mass, rtol=1e-15)
    np.testing.assert_allclose(again.inertia.com, robot.inertia.com, atol=1e-12)
    np.testing.assert_allclose(again.inertia.inertia, robot.inertia.inertia, atol=1e-15)
    q = np.random.default_rng(40).uniform(-2.0, 2.0, (5, 6))
    np.testing.assert_allclose(mass_matrix(again, q), mass_matrix(robot, q), rtol=1e-9)


def _nachi_text(extra: list[str], metres: bool = False) -> str:
    """The Nachi preset's robot file with the TOML lines ``extra[i]`` added to joint ``i``'s
    table; with ``metres``, its lengths in m."""
    doc = tomllib.loads(Robot.preset("nachi-sc300f-02").to_toml())
    for joint, lines in zip(doc["joint"], extra, strict=True):
        joint.update(tomllib.loads(lines))
        if metres:
            joint["d"], joint["a"] = joint["d"] / 1e3, joint["a"] / 1e3
    if metres:
        doc["units"]["length"] = "m"
        doc["tool"]["xyz"] = [v / 1e3 for v in doc["tool"]["xyz"]]
    return tomli_w.dumps(doc)


def test_a_robot_file_gives_each_links_mass_centre_and_inertia(tmp_path: Path) -> None:
    lines = [
        f"mass_kg = {m}\ncom = [0.0, {c}, 0.0]\ninertia = [{i}, {i}, {i}, 0.0, 0.0, 0.0]"
        for m, c, i in zip([90, 60, 40, 15, 8, 2], [-0.1, 0.0, 0.05, 0.1, 0.0, 0.01],
                           [3, 2.5, 1, 0.3, 0.1, 0.01], strict=True)
    ]  # fmt: skip
    path = tmp_path / "nachi-m.toml"
    path.write_text(_nachi_text(lines, metres=True))
    robot = Robot.from_file(path)
    np.testing.assert_allclose(robot.inertia.mass, [90, 60, 40, 15, 8, 2])
    np.testing.assert_allclose(robot.inertia.com[:, 1], [-100, 0, 50, 100, 0, 10])  # m -> mm
    np.testing.assert_allclose(robot.inertia.inertia[3], 0.3 * np.eye(3))
    assert robot.inertia.source == "robot file"
    assert Robot.preset("nachi-sc300f-02").inertia is None


@pytest.mark.parametrize(
    ("joint", "line", "message"),
    [
        (2, "com = [0.0, 0.0, 0.0]", r"joint\[0\]\.mass_kg: missing: a robot file gives every "),
        (0, "mass_kg = -3.0", r"joint\[0\]\.mass_kg: expected a number >= 0, got -3"),
        (1, "mass_kg = 5.0\ninertia = [1.0, -1.0, 1.0, 0.0, 0.0, 0.0]",
         r"joint\[1\]\.inertia: the inertia tensor has a negative principal moment"),
        (1, "mass_kg = 5.0\ninertia = [1.0, 1.0, 3.0, 0.0, 0.0, 0.0]",
         r"joint\[1\]\.inertia: the principal moments break the triangle inequality"),
        (4, "mass_kg = 5.0\ncom = [0.0, 1.0]", r"joint\[4\]\.com: expected 3 numbers, got 2"),
        (3, "mass = 5.0", r"joint\[3\]\.mass: unknown key; expected one of .*mass_kg"),
    ],
)  # fmt: skip
def test_a_bad_link_inertia_names_its_key(
    joint: int, line: str, message: str, tmp_path: Path
) -> None:
    lines = ["mass_kg = 10.0"] * 6
    lines[joint] = line
    if line.startswith("com") or line.startswith("mass ="):
        lines = [""] * 6
        lines[joint] = line
    path = tmp_path / "bad.toml"
    path.write_text(_nachi_text(lines))
    with pytest.raises(InputError, match=message) as info:
        Robot.from_file(path)
    assert str(info.value).startswith(f"{path.name}: ") or "bad.toml" in str(info.value)
    assert "\n" not in str(info.value)


def test_a_urdf_mass_that_is_not_a_number_names_its_link(tmp_path: Path) -> None:
    text = IRB120.read_text().replace('<mass value="3.067"/>', '<mass value="3,067"/>')
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(InputError, match=r"link 'link_1': <inertial><mass value>: expected a "):
        read_urdf_chain(path)


def test_an_unphysical_urdf_inertial_leaves_the_robot_without_inertias(tmp_path: Path) -> None:
    text = IRB120.read_text().replace('<mass value="3.067"/>', '<mass value="-3.067"/>')
    path = tmp_path / "negative.urdf"
    path.write_text(text)
    robot = robot_from_urdf(path, stiffness=K_NM)  # the kinematics still load
    assert robot.inertia is None
    assert "No link inertias: link 'link_1': <inertial> mass -3.067 kg" in robot.notes
