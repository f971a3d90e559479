"""Mirror compensation closed by independent computations: IK, deflected joints, FK."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

from stiffmap.cli import main
from stiffmap.compensate import compensate
from stiffmap.errors import InputError
from stiffmap.model.robot import Robot
from stiffmap.paths import read_gcode
from stiffmap.paths.partframe import part_frame
from stiffmap.paths.placement import Placement
from stiffmap.paths.processload import PathLoad, feed_directions, read_point_loads
from stiffmap.paths.toolpath import zigzag
from stiffmap.reference.ik import ik
from stiffmap.reference.kinematics import fk, jacobian
from stiffmap.reference.loads import ToolLoad
from stiffmap.report.compensation import joints_csv
from stiffmap.status import Status

DATA = Path(__file__).parents[1] / "data" / "paths"
CORPUS = Path(__file__).parents[1] / "data" / "gcode"
G = 9.80665


@pytest.fixture(scope="module")
def robot() -> Robot:
    return Robot.preset("nachi-sc300f-02")


@pytest.fixture(scope="module")
def path():
    return zigzag(100.0, 100.0, 30.0, 10.0, 20.0, 0.3)


PLACE = Placement(np.array([0.0, 1500.0, 1000.0]), np.radians(30.0))
LOAD = ToolLoad(mass_kg=226.8, cog=(10.0, 0.0, -150.0))


def _wrench_by_hand(T: np.ndarray) -> np.ndarray:
    """Weight at the centre of gravity moved to the TCP, written out in the test."""
    w = np.array([0.0, 0.0, -226.8 * G])
    r = T[:, :3, :3] @ np.array([10.0, 0.0, -150.0])
    return np.concatenate([np.broadcast_to(w, r.shape), np.cross(r, w)], axis=1)


def _loaded_joints(robot: Robot, q_c: np.ndarray, w: np.ndarray) -> np.ndarray:
    """The joint springs' equilibrium under ``w``, by plain fixed-point iteration written out
    in the test: ``q_l = q_c + Kq⁻¹ J(q_l)ᵀ w``."""
    q = q_c.copy()
    for _ in range(100):
        q = q_c + np.einsum("nji,nj->ni", jacobian(robot, q), w) / robot.joint_stiffness
    return q


def test_closed_loop_ik_deflect_fk(robot, path) -> None:
    comp = compensate(robot, path, PLACE, LOAD, branch="front-up")
    assert np.all(comp.status == 0)
    q = ik(robot, comp.commanded, branch="front-up").q  # independent IK of the commanded poses
    np.testing.assert_allclose(q, comp.q, atol=1e-9)
    w = _wrench_by_hand(comp.nominal)
    T_loaded = fk(robot, _loaded_joints(robot, q, w))
    # Exact within the joint-spring model: the loaded TCP is the nominal pose.
    assert np.max(np.linalg.norm(T_loaded[:, :3, 3] - comp.nominal[:, :3, 3], axis=1)) < 1e-6
    rot = Rotation.from_matrix(T_loaded[:, :3, :3] @ np.swapaxes(comp.nominal[:, :3, :3], 1, 2))
    assert np.max(rot.magnitude()) < 1e-9
    assert np.max(np.linalg.norm(comp.residual[:, :3], axis=1)) <= 1e-6
    # The loaded joints are the nominal pose's IK solution.
    np.testing.assert_allclose(comp.q_loaded, ik(robot, comp.nominal, branch="front-up").q,
                               atol=1e-9)  # fmt: skip
    # Before compensation the nominal pose is off by the full deflection.
    assert np.min(np.linalg.norm(comp.deflection[:, :3], axis=1)) > 0.5
    # The first-order prediction at the commanded joints, written out: it misses by what the
    # linearisation leaves, reported per point.
    J = jacobian(robot, q)
    d = np.einsum("nij,nj->ni", J, np.einsum("nji,nj->ni", J, w) / robot.joint_stiffness)
    p_linear = fk(robot, q)[:, :3, 3] + d[:, :3]
    linear = np.linalg.norm(comp.nominal[:, :3, 3] - p_linear, axis=1)
    np.testing.assert_allclose(np.linalg.norm(comp.linear[:, :3], axis=1), linear, atol=1e-9)
    assert 1e-5 < linear.max() < 0.1


def test_the_built_in_compensation_is_exact_under_the_joint_springs(tmp_path, capsys) -> None:
    """``stiffmap compensate`` on the built-in study: the controller joints it writes, deflected
    to their equilibrium under the tool's weight (fixed point in the test), put the TCP on the
    nominal path within 1e-6 mm; a first-order compensation would miss it by about 0.03 mm."""
    assert main(["compensate", "--out", str(tmp_path / "o")]) == 0
    printed = capsys.readouterr().out
    robot = Robot.preset("nachi-sc300f-02")
    joints = pd.read_csv(tmp_path / "o" / "joints-paper-small.csv")
    table = pd.read_csv(tmp_path / "o" / "compensation-paper-small.csv")
    q_c = robot.joints_from_controller(joints[[f"j{i}_deg" for i in range(1, 7)]].to_numpy())
    n = len(q_c)
    weight = np.tile([0.0, 0.0, -226.8 * G, 0.0, 0.0, 0.0], (n, 1))  # [load]: cog at the TCP
    T_loaded = fk(robot, _loaded_joints(robot, q_c, weight))
    nominal = table[["x_mm", "y_mm", "z_mm"]].to_numpy()
    miss = np.linalg.norm(T_loaded[:, :3, 3] - nominal, axis=1)
    assert n == 48 and miss.max() < 1e-6
    R_nominal = Rotation.from_rotvec(table[["rx_rad", "ry_rad", "rz_rad"]].to_numpy())
    turn = R_nominal * Rotation.from_matrix(T_loaded[:, :3, :3]).inv()
    assert turn.magnitude().max() < 1e-9
    assert (table["residual_mm"] < 1e-6).all()
    assert 0.01 < table["linear_mm"].max() < 0.05
    assert re.search(r"residual after: max \S+ mm \(joint-spring model\), 0\.0\d+ mm", printed)


def test_feed_force_flips_with_the_pass_direction(robot, path) -> None:
    comp = compensate(robot, path, PLACE, None, path_load=PathLoad(force=(-500.0, 0.0, 0.0)))
    feed_x = PLACE.T_base_path[:3, 0]  # the passes run along the part's x
    along = comp.deflection[:, :3] @ feed_x
    # Pass ends: point 1 ends the first pass (+x), point 3 the second (-x).
    dirs = feed_directions(path)
    assert dirs[1, 0] == pytest.approx(1.0) and dirs[3, 0] == pytest.approx(-1.0)
    assert along[1] < 0 < along[3]  # a resisting force pushes back against the feed


def test_joints_csv_reproduces_the_commanded_path(robot, path, tmp_path) -> None:
    comp = compensate(robot, path, PLACE, LOAD, branch="front-up")
    (tmp_path / "j.csv").write_text(joints_csv(comp, robot))
    table = pd.read_csv(tmp_path / "j.csv")
    assert list(table.columns) == ["point", *(f"j{i}_deg" for i in range(1, 7)), "status"]
    q = robot.joints_from_controller(table[[f"j{i}_deg" for i in range(1, 7)]].to_numpy())
    err = np.linalg.norm(fk(robot, q)[:, :3, 3] - comp.commanded[:, :3, 3], axis=1)
    assert err.max() < 1e-9


def test_unreachable_points_keep_their_rows(robot, path) -> None:
    far = Placement(np.array([0.0, 2600.0, 1000.0]), 0.0)
    comp = compensate(robot, path, far, LOAD, branch="front-up")
    assert len(comp.status) == len(path.points)
    assert np.any(comp.status == Status.UNREACHABLE)
    assert np.all(np.isnan(comp.commanded[comp.status == Status.UNREACHABLE]))


def test_point_loads_file(tmp_path, path) -> None:
    n = len(path.points)
    rows = "\n".join(f"{i},1,2,3" for i in range(1, n + 1))
    (tmp_path / "l.csv").write_text(f"# frame = path\npoint,fx_N,fy_N,fz_N\n{rows}\n")
    loads = read_point_loads(tmp_path / "l.csv", n)
    assert loads.frame == "path" and loads.wrench.shape == (n, 6)
    (tmp_path / "bad.csv").write_text("point,fx_N,fy_N,fz_N,frame\n1,1,2,x,base\n")
    with pytest.raises(InputError, match=r"bad.csv: line 2: fz_N: expected a number"):
        read_point_loads(tmp_path / "bad.csv", n)
    (tmp_path / "few.csv").write_text("point,fx_N,fy_N,fz_N,frame\n1,1,2,3,base\n")
    with pytest.raises(InputError, match=rf"47 of {n} path points have no row"):
        read_point_loads(tmp_path / "few.csv", n)


def test_cli_writes_every_output(tmp_path, capsys) -> None:
    assert main(["compensate", "--out", str(tmp_path / "o")]) == 0
    text = capsys.readouterr().out
    assert "deflection before: max" in text and "points not compensable: 0" in text
    names = sorted(p.name for p in (tmp_path / "o").iterdir() if not p.name.startswith("."))
    assert names == [
        "compensated-paper-small.csv", "compensation-paper-small.csv",
        "compensation-paper-small.png", "joints-paper-small.csv", "report.html",
    ]  # fmt: skip
    table = pd.read_csv(tmp_path / "o" / "compensation-paper-small.csv")
    assert len(table) == 48 and (table["residual_mm"] <= 1e-4).all()
    html = (tmp_path / "o" / "report.html").read_text()
    assert "Compensation: paper-small" in html and "robot at path point" in html


@pytest.mark.parametrize("sliced", ["disc-20mm-prusaslicer.gcode", "plate-20mm-cura.gcode"])
def test_cli_sliced_gcode_reads_back_as_the_commanded_path(tmp_path, sliced) -> None:
    """A sliced file under feed = "auto" in a centred, turned and scaled part frame: the
    compensated G-code differs only in coordinates, and read back and put in the same part
    frame it gives the commanded path of compensated-g.csv (part frame), line by line."""
    src = CORPUS / sliced
    study = tmp_path / "s.toml"
    study.write_text(
        f'[robot]\npreset = "nachi-sc300f-02"\nbranch = "front-up"\n'
        f"[load]\nmass_kg = 100.0\n"
        f'[[study]]\nname = "g"\n[study.path]\nkind = "gcode"\nfile = "{src}"\n'
        f'origin = "centre"\nrotate = 30.0\nscale = 1.5\n'
        f"[study.process]\nforce = [-100.0, 0.0, 0.0]\n"
        f'[study.placements]\nkind = "list"\npositions = [[0.0, 1500.0, 1000.0]]\n'
    )
    assert main(["compensate", str(study), "--out", str(tmp_path / "o"), "--at", "0", "1500",
                 "1000", "--angle", "0"]) == 0  # fmt: skip
    tp, extent = part_frame(read_gcode(src), "centre", 30.0, 1.5)
    out = (tmp_path / "o" / "compensated-g.gcode").read_text()
    before, after = src.read_text().split("\n"), out.split("\n")
    assert len(before) == len(after)
    words = re.compile(r"[XYZ]-?[0-9.]+")
    for a, b in zip(before, after, strict=True):
        if a != b:
            assert words.sub("", a).split() == [t for t in words.sub("", b).split()], (a, b)
    back, _ = part_frame(read_gcode(tmp_path / "o" / "compensated-g.gcode"),
                         extent.origin_file, 30.0, 1.5)  # fmt: skip
    table = pd.read_csv(tmp_path / "o" / "compensated-g.csv")
    want = table[["x", "y", "z"]].to_numpy()
    assert len(want) == len(tp.points) and (table["status"] == "ok").all()
    np.testing.assert_array_equal(back.lines, tp.lines)
    # 4 decimals in the file's mm, times the scale, turned about z.
    np.testing.assert_allclose(back.points, want, atol=1.5 * 0.5e-4 * np.sqrt(2) + 1e-9)
    assert np.max(np.abs(want - tp.points)) > 1e-3  # the path did move
