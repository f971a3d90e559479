"""Study options end to end, each value against the NumPy reference modules: a CSV path,
``secondary_index = "none"`` (and the default secondary column), ``[load] geometric = true``."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from stiffmap.model.robot import Robot
from stiffmap.paths.placement import TOOL_DOWN
from stiffmap.reference import stiffness
from stiffmap.reference.ik import ik_path
from stiffmap.reference.kinematics import fk, jacobian
from stiffmap.reference.loads import ToolLoad
from stiffmap.study import load_study, run_study

from conftest import zigzag_study

NACHI = Robot.preset("nachi-sc300f-02")


def solved_joints(robot: Robot, points: np.ndarray, at: np.ndarray, angle_deg: float):
    """``(N, 6)`` joints (rad) of the points placed at ``at`` turned by ``angle_deg`` about z
    (complex multiplication), tool pointing down; NumPy IK, front-up."""
    w = (points[:, 0] + 1j * points[:, 1]) * np.exp(1j * math.radians(angle_deg))
    T = np.tile(np.eye(4), (len(points), 1, 1))
    T[:, :3, :3] = TOOL_DOWN
    T[:, :3, 3] = np.column_stack([w.real, w.imag, points[:, 2]]) + at
    sol = ik_path(robot, T, branch="front-up")
    assert sol.ok.all()
    return sol.q


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "s.toml"
    path.write_text(text)
    return path


def test_a_csv_path(tmp_path: Path) -> None:
    """A rectangle with a collinear midpoint: five turning points (the first, three corners,
    the last), moved to the centre of its footprint; values by hand at every placement."""
    (tmp_path / "part.csv").write_text("x,y,z\n0,0,5\n25,0,5\n50,0,5\n50,30,5\n0,30,5\n0,0,5\n")
    text = zigzag_study("csv").replace(
        'kind = "zigzag"\nlength = 100.0\nwidth = 100.0\nheight = 30.0\nlayer = 10.0\n'
        "track_width = 20.0\noverlap = 0.3\n",
        'kind = "csv"\nfile = "part.csv"\n',
    )
    assert 'kind = "csv"' in text
    study = load_study(write(tmp_path, text))
    expected_points = np.array(
        [[-25, -15, 0], [25, -15, 0], [25, 15, 0], [-25, 15, 0], [-25, -15, 0]], dtype=float
    )
    np.testing.assert_allclose(study.cases[0].path.turning_points, expected_points, atol=1e-12)
    table = run_study(study).table
    assert len(table) == 2 * 2 and (table["n_points"] == 5).all()
    for _, row in table.iterrows():
        q = solved_joints(NACHI, expected_points, row[["x", "y", "z"]].to_numpy(float),
                          row["angle_deg"])  # fmt: skip
        K = stiffness.cartesian_stiffness(jacobian(NACHI, q), NACHI.joint_stiffness).K
        assert row["value"] == pytest.approx(stiffness.paper_index(K).sum(), rel=1e-9)


def test_secondary_index_none_drops_its_column_only(tmp_path: Path) -> None:
    default = run_study(load_study(write(tmp_path, zigzag_study()))).table
    none_head = '[robot]\npreset = "nachi-sc300f-02"\n[evaluation]\nsecondary_index = "none"\n'
    none = run_study(load_study(write(tmp_path, zigzag_study(head=none_head)))).table
    column = "displacement_mm_per_N"
    assert len(default) == 2 * 2 and default["reachable"].all()
    assert column in default.columns and column not in none.columns
    assert list(none.columns) == [c for c in default.columns if c != column]
    np.testing.assert_array_equal(none["value"], default["value"])
    # The default secondary: the largest singular value of C_tt at the path's worst point.
    points = load_study(write(tmp_path, zigzag_study())).cases[0].path.turning_points
    for _, row in default.iterrows():
        q = solved_joints(NACHI, points, row[["x", "y", "z"]].to_numpy(float), row["angle_deg"])
        C = stiffness.compliance(jacobian(NACHI, q), NACHI.joint_stiffness)
        sigma = np.linalg.svd(C[:, :3, :3], compute_uv=False)[:, 0]
        assert row[column] == pytest.approx(sigma.max(), rel=1e-9)


GEOMETRIC = """[robot]
preset = "nachi-sc300f-02"
[evaluation]
index = "deflection"
aggregate = "max"
[load]
mass_kg = 150.0
cog = [80.0, 0.0, -150.0]
geometric = {geometric}
"""


def test_geometric_stiffness_through_a_study(tmp_path: Path) -> None:
    """``[load] geometric = true``: the deflection under the tool's weight with
    C = J (Kq − K_g)⁻¹ Jᵀ, K_g = ∂(Jᵀ F)/∂q of the NumPy reference; it differs from the run
    without."""
    with_kg = load_study(write(tmp_path, zigzag_study(head=GEOMETRIC.format(geometric="true"))))
    assert with_kg.geometric
    table = run_study(with_kg).table
    without = run_study(
        load_study(write(tmp_path, zigzag_study(head=GEOMETRIC.format(geometric="false"))))
    ).table
    assert len(table) == 2 * 2 and table["reachable"].all()
    load = ToolLoad(mass_kg=150.0, cog=(80.0, 0.0, -150.0))
    points = with_kg.cases[0].path.turning_points
    for (_, row), plain in zip(table.iterrows(), without["value"], strict=True):
        q = solved_joints(NACHI, points, row[["x", "y", "z"]].to_numpy(float), row["angle_deg"])
        J = jacobian(NACHI, q)
        wrench = load.wrench(fk(NACHI, q))
        Kg = stiffness.geometric_stiffness(NACHI, q, load)
        C = stiffness.compliance(J, NACHI.joint_stiffness, Kg)
        want = stiffness.deflection(C, wrench).translation_norm.max()
        assert row["value"] == pytest.approx(want, rel=1e-9)
        C0 = stiffness.compliance(J, NACHI.joint_stiffness)
        assert plain == pytest.approx(stiffness.deflection(C0, wrench).translation_norm.max())
        assert abs(row["value"] - plain) > 1e-6 * plain  # the option reaches the engine
