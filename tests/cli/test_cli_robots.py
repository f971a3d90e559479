"""``stiffmap robots`` and ``stiffmap robot show`` for presets, robot files and URDF files."""

from __future__ import annotations

from pathlib import Path

import pytest

from stiffmap.cli import main
from stiffmap.model.robot import Robot, presets
from urdf_writer import nachi_urdf


def test_robots_lists_source_stiffness_provenance_and_reach(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    for name in presets():
        robot = Robot.preset(name)
        provenance = "identified" if name == "fanuc-r2000ic-165f" else "placeholder"
        assert robot.stiffness_source.startswith(provenance)
        block = out[out.index(f"{name}: ") :]
        assert f"reach {robot.reach:.0f} mm; source: {robot.source}" in block
        assert f"joint stiffness: {robot.stiffness_source}" in block


def test_robot_show_urdf_prints_base_chain_and_closed_form(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    urdf = nachi_urdf(tmp_path / "nachi.urdf")
    side = tmp_path / "k.toml"
    side.write_text(
        'units = "N*m/rad"\nsource = "placeholder: test"\nstiffness = [1e6, 1e6, 1e6, 1, 1, 1]\n'
    )
    png = tmp_path / "n.png"
    assert main(["robot", "show", str(urdf), "--png", str(png), "--stiffness-file", str(side)]) == 0
    out = capsys.readouterr().out
    assert "chain: URDF joints joint_a1, joint_a2, joint_a3, joint_a4, joint_a5, joint_a6" in out
    assert "closed-form IK: yes (ortho-parallel with a spherical wrist)" in out
    assert "base (world -> DH frame 0): xyz [0.0, 0.0, 0.0] mm, rpy [0.0, 0.0, 0.0] deg" in out
    assert "joint stiffness source: placeholder: test" in out
    assert png.read_bytes().startswith(b"\x89PNG")


def test_robot_show_urdf_without_stiffness_and_not_ortho_parallel(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    urdf = nachi_urdf(tmp_path / "offset.urdf", wrist_offset=30.0)
    assert main(["robot", "show", str(urdf), "--png", str(tmp_path / "o.png")]) == 0
    out = capsys.readouterr().out
    assert "closed-form IK: no, numeric IK (axes 5 and 6 do not meet (30 mm apart))" in out
    assert "joint stiffness: not given (--stiffness-file)" in out
    assert out.count("not given") == 7


def test_robot_show_rejects_urdf_flags_for_a_preset(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["robot", "show", "nachi-sc300f-02", "--tip-link", "x", "--png", str(tmp_path / "p.png")]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err == (
        "stiffmap: error: argument: --tip-link: only for a URDF or xacro file (NAME is not XML)\n"
    )


def test_robot_show_of_a_robot_file_with_a_base(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = (Path(__file__).parents[2] / "src/stiffmap/model/presets/abb-irb2400.toml").read_text()
    path = tmp_path / "r.toml"
    path.write_text(
        text.replace("[tool]", "[base]\nxyz = [0.0, 0.0, 500.0]\nrpy = [180.0, 0.0, 0.0]\n\n[tool]")
    )
    assert main(["robot", "show", str(path), "--png", str(tmp_path / "r.png")]) == 0
    out = capsys.readouterr().out
    assert "base (world -> DH frame 0): xyz [0.0, 0.0, 500.0] mm, rpy [180.0, 0.0, 0.0] deg" in out
    assert "chain: DH rows" in out


def test_robot_show_reports_a_near_ideal_arm(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    nachi = Robot.preset("nachi-sc300f-02")
    path = tmp_path / "doosan-style.toml"
    nachi.to_file(path)
    # Every ±90° twist written as ±1.571 rad (89.9883°), as Doosan writes it.
    path.write_text(path.read_text().replace("alpha = 90.0", "alpha = 90.01166961").replace(
        "alpha = -90.0", "alpha = -90.01166961"))  # fmt: skip
    assert main(["robot", "show", str(path), "--png", str(tmp_path / "a.png")]) == 0
    out = capsys.readouterr().out
    assert "closed-form IK: yes (ortho-parallel with a spherical wrist)" in out
    assert "  near-ideal: twists up to 0.000204 rad and offsets up to 0 mm" in out
    assert "solutions polished by Newton's method on the true rows" in out
    assert main(["robot", "show", "nachi-sc300f-02", "--png", str(tmp_path / "b.png")]) == 0
    assert "near-ideal" not in capsys.readouterr().out


def test_robots_help_describes_the_command(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit, match=r"^0$"):
        main(["robots", "--help"])
    out = capsys.readouterr().out
    usage, description = out.split("\n\n")[:2]
    assert usage.startswith("usage: stiffmap robots")
    assert "robot presets" in description and "joint stiffness" in description


def test_robot_show_of_an_unknown_name_lists_the_presets(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["robot", "show", "nosuchname"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("stiffmap: error: nosuchname: no such preset or robot file (presets: ")
    assert err.rstrip().endswith(f"{', '.join(presets())})")
    assert list(tmp_path.iterdir()) == []  # nothing drawn
