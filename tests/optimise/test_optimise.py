"""`stiffmap optimise`: the optimum is feasible and never worse than the grid's best, on the
built-in study and on a G-code path; optimum.json and the report; deflection along the path."""

from __future__ import annotations

import json
import math
import re
from dataclasses import replace
from pathlib import Path

import matplotlib.image
import numpy as np
import pandas as pd
import pytest

from stiffmap.cli import main
from stiffmap.engine.evaluate import evaluate_placements
from stiffmap.errors import InputError
from stiffmap.model.rotations import matrix_from_zyx
from stiffmap.optimise import evaluate_placement, optimise_study
from stiffmap.paths.placement import place_points, tcp_poses
from stiffmap.reference import stiffness
from stiffmap.reference.ik import ik_path
from stiffmap.reference.kinematics import fk, jacobian
from stiffmap.study import OptimiserSettings, load_study, paper_study, parse_study, run_study
from stiffmap.study.toolaxis import tool_rotation

GCODE = """; three layers of a 60 x 40 mm rectangle, with an arc corner
G21 G90
G0 X0 Y0 Z0
G1 X60 Y0 F3000
G1 X60 Y30
G3 X50 Y40 I-10 J0
G1 X0 Y40
G1 X0 Y0
G1 Z5
G1 X60 Y0
G1 X60 Y40
G1 X0 Y40
G1 X0 Y0
G1 Z10
G1 X60 Y0
G1 X60 Y40
G1 X0 Y40
G1 X0 Y0
"""

STUDY = """
[robot]
preset = "nachi-sc300f-02"
[evaluation]
index = "{index}"
aggregate = "{aggregate}"
[load]
mass_kg = 100.0
cog = [60.0, 0.0, -100.0]
[tool_axis]
mode = "placement"
range = [-60, 60]
step = 20
[optimise]
maxiter = 25
popsize = 10
[[study]]
name = "part"
angles = [0, 90]
[study.path]
kind = "gcode"
file = "part.gcode"
[study.placements]
kind = "list"
positions = [[0.0, 1500.0, 900.0], [200.0, 1400.0, 1000.0]]
[study.optimise]
x = [-300.0, 300.0]
y = [1200.0, 1700.0]
z = [800.0, 1200.0]
angle = [-90.0, 90.0]
"""


@pytest.fixture(scope="module")
def small_paper():
    study = paper_study()
    study = replace(study, cases=study.cases[:1], optimiser=OptimiserSettings(maxiter=20))
    result = run_study(study)
    return study, result, optimise_study(study, result)


def test_optimum_is_feasible_within_bounds_and_beats_the_grid(small_paper) -> None:
    study, result, (opt,) = small_paper
    case = study.cases[0]
    p, g = opt.optimum, opt.grid_best
    assert p.feasible and p.status == "ok"
    best = result.best().iloc[0]
    assert g.value == best["value"]  # the seed is the grid's best, re-evaluated identically
    assert p.value >= g.value
    b = case.bounds
    assert b.x[0] <= p.x <= b.x[1] and b.y[0] <= p.y <= b.y[1] and b.z[0] <= p.z <= b.z[1]
    assert b.angle[0] <= p.angle_deg <= b.angle[1]
    # The value at the optimum, recomputed by the engine directly.
    direct = evaluate_placements(
        study.robot, case.path.turning_points, np.array([[p.x, p.y, p.z]]),
        np.radians([p.angle_deg]), branch=study.branch,
    )  # fmt: skip
    assert direct.value[0, 0] == p.value
    gain, relative = opt.improvement(True)
    assert gain == pytest.approx(p.value - g.value) and relative == pytest.approx(gain / g.value)
    # The history is the best so far: it never gets worse.
    assert len(opt.history) == opt.generations and np.all(np.diff(opt.history) >= 0)
    assert opt.history[-1] == pytest.approx(p.value)


def test_cli_on_the_built_in_study(tmp_path: Path, capsys) -> None:
    out = tmp_path / "out"
    assert main(["optimise", "--study", "paper-small", "--out", str(out)]) == 0
    assert "paper-small: optimum at" in capsys.readouterr().out
    doc = json.loads((out / "optimum.json").read_text())
    assert doc["index"] == "paper" and doc["larger_is_better"] is True
    (case,) = doc["cases"]
    assert case["study"] == "paper-small" and case["optimum"]["status"] == "ok"
    opt, grid = case["optimum"], case["grid_best"]
    assert opt["value"] >= grid["value"]
    assert case["improvement"]["relative"] == pytest.approx(
        (opt["value"] - grid["value"]) / grid["value"]
    )
    # The part frame: a turn about z only, as KUKA A and as an ABB quaternion.
    frame = opt["part_frame"]
    angle = math.radians(opt["angle_deg"])
    assert frame["a_deg"] == pytest.approx(
        math.degrees(math.atan2(math.sin(angle), math.cos(angle)))
    )
    assert frame["b_deg"] == pytest.approx(0.0, abs=1e-9) and frame["c_deg"] == pytest.approx(
        0.0, abs=1e-9
    )
    w, x, y, z = frame["quaternion_wxyz"]
    assert abs(z) == pytest.approx(abs(math.sin(angle / 2))) and x == y == 0.0 and w >= 0
    # The tool points down: a half turn about x.
    assert opt["tool_orientation_in_base_frame"]["c_deg"] == pytest.approx(180.0)
    assert (out / "convergence.png").stat().st_size > 10_000
    html = (out / "report.html").read_text()
    assert "Placement optimisation" in html and "improvement over the grid" in html


def test_cli_on_a_gcode_path_with_tool_angle(tmp_path: Path) -> None:
    (tmp_path / "part.gcode").write_text(GCODE)
    (tmp_path / "s.toml").write_text(STUDY.format(index="deflection", aggregate="max"))
    out = tmp_path / "out"
    assert main(["optimise", str(tmp_path / "s.toml"), "--out", str(out)]) == 0
    doc = json.loads((out / "optimum.json").read_text())
    assert doc["larger_is_better"] is False and doc["tool_axis"] == "placement"
    (case,) = doc["cases"]
    opt, grid = case["optimum"], case["grid_best"]
    assert opt["status"] == "ok" and opt["value"] <= grid["value"]
    assert -60.0 <= opt["tool_angle_deg"] <= 60.0
    assert -300.0 <= opt["x_mm"] <= 300.0 and 800.0 <= opt["z_mm"] <= 1200.0
    # The tool orientation reported is TOOL_DOWN turned by the tool angle (base frame), and
    # the same seen from the part frame: R_part⁻¹ · R_tool.
    tool = opt["tool_orientation_in_base_frame"]
    in_part = opt["tool_orientation_in_part_frame"]
    R_part = matrix_from_zyx(
        np.radians([opt["part_frame"][k] for k in ("a_deg", "b_deg", "c_deg")])
    )
    R_tool = matrix_from_zyx(np.radians([tool[k] for k in ("a_deg", "b_deg", "c_deg")]))
    R_in_part = matrix_from_zyx(np.radians([in_part[k] for k in ("a_deg", "b_deg", "c_deg")]))
    np.testing.assert_allclose(R_in_part, R_part.T @ R_tool, atol=1e-12)
    study = load_study(tmp_path / "s.toml")
    want = evaluate_placement(study, study.cases[0], np.array([opt["x_mm"], opt["y_mm"],
                              opt["z_mm"]]), opt["angle_deg"], opt["tool_angle_deg"])  # fmt: skip
    assert want.value == opt["value"]
    assert tool["c_deg"] == pytest.approx(180.0) and tool["b_deg"] == pytest.approx(0.0, abs=1e-9)
    assert tool["a_deg"] == pytest.approx(-opt["tool_angle_deg"])  # Rz(γ) after Rx(180°)
    # The points file is the grid's best placement: its per-point values are the deflection,
    # their maximum the best value of results.csv, its points the path placed there.
    table = pd.read_csv(out / "results.csv")
    best = table.loc[table["value"].idxmin()]
    points = pd.read_csv(out / "points-part.csv")
    np.testing.assert_array_equal(points["deflection_mm"], points["value"])
    assert points["value"].max() == pytest.approx(best["value"], rel=1e-12)
    turning = study.cases[0].path.turning_points
    w = (turning[:, 0] + 1j * turning[:, 1]) * np.exp(1j * math.radians(best["angle_deg"]))
    placed = np.column_stack([w.real, w.imag, turning[:, 2]]) + best[["x", "y", "z"]].to_numpy(
        float
    )
    np.testing.assert_allclose(points[["x", "y", "z"]], placed, atol=1e-9)
    image = matplotlib.image.imread(out / "deflection-part.png")
    assert len(np.unique(image[..., :3].reshape(-1, 3), axis=0)) > 10


def test_unknown_study_name(capsys) -> None:
    assert main(["optimise", "--study", "nope", "--out", "/nonexistent/x"]) == 2
    err = capsys.readouterr().err
    assert err.strip() == (
        "stiffmap: error: <built-in paper study>: study: no study named 'nope'; "
        "have ['paper-small', 'paper-large']"
    )


def test_bad_bounds() -> None:
    # Appended, the table belongs to the last [[study]] (paper-large).
    text = paper_study().text + "\n[study.optimise]\nz = [900.0, 800.0]\n"
    with pytest.raises(
        InputError, match=r"study\[1\]\.optimise\.z: expected \[lower, upper\]"
    ) as exc:
        parse_study(text, source="s.toml", base=None)
    assert str(exc.value) == (
        "s.toml: study[1].optimise.z: expected [lower, upper] with lower <= upper, got [900, 800]"
    )


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ("maxiter = 0", "s.toml: optimise.maxiter: expected an integer >= 1, got 0"),
        ("popsize = 100000", "s.toml: optimise.popsize: expected an integer <= 1000, got 100000"),
        ("tol = -1.0", "s.toml: optimise.tol: expected a positive number, got -1"),
        ("budget = 3", "s.toml: optimise.budget: unknown key; expected one of margin, maxiter, "
                       "method, popsize, seed, tol"),
        ("method = 'newton'", "s.toml: optimise.method: expected one of local, "
                              "differential_evolution, got 'newton'"),
    ],
)  # fmt: skip
def test_bad_optimiser_settings(table: str, message: str) -> None:
    with pytest.raises(InputError, match=re.escape(message)) as exc:
        parse_study(paper_study().text + f"\n[optimise]\n{table}\n", source="s.toml", base=None)
    assert str(exc.value) == message


def test_deflection_along_the_path_matches_a_hand_route(tmp_path: Path) -> None:
    """The report's deflection at the best placement, recomputed from IK, J, C = J Kq⁻¹ Jᵀ and
    the load's wrench with the NumPy reference modules."""
    (tmp_path / "part.gcode").write_text(GCODE)
    (tmp_path / "s.toml").write_text(STUDY.format(index="paper", aggregate="sum"))
    study = load_study(tmp_path / "s.toml")
    result = run_study(study)
    case = study.cases[0]
    detail = result.details["part"]
    row = result.table.loc[detail.best_row]
    pts = place_points(case.path.turning_points, row[["x", "y", "z"]].to_numpy(float),
                       math.radians(row["angle_deg"]))  # fmt: skip
    T = tcp_poses(pts, tool_rotation(math.radians(row["tool_angle_deg"])))
    sol = ik_path(study.robot, T, branch=study.branch)
    assert sol.ok.all()
    C = stiffness.compliance(jacobian(study.robot, sol.q), study.robot.joint_stiffness)
    want = stiffness.deflection(C, study.load.wrench(fk(study.robot, sol.q))).translation_norm
    np.testing.assert_allclose(detail.best_deflection, want, rtol=1e-9)
    assert np.all(detail.best_tool_angles == row["tool_angle_deg"])


def test_seed_on_a_bound_and_bounds_without_the_grid_best(tmp_path: Path) -> None:
    """Listed positions span the x bounds exactly (the seed sits on a bound), and a second
    case's bounds leave the grid's best out: both run, within their bounds."""
    (tmp_path / "part.gcode").write_text(GCODE)
    text = STUDY.format(index="paper", aggregate="sum").replace(
        "positions = [[0.0, 1500.0, 900.0], [200.0, 1400.0, 1000.0]]",
        "positions = [[-300.0, 1500.0, 900.0], [300.0, 1400.0, 1000.0]]",
    )
    study = load_study_text(tmp_path, text)
    result = run_study(study)
    (opt,) = optimise_study(study, result)
    assert opt.optimum.feasible and opt.grid_best_in_bounds
    assert opt.optimum.value >= opt.grid_best.value
    narrow = text.replace("x = [-300.0, 300.0]", "x = [-100.0, 100.0]")
    study = load_study_text(tmp_path, narrow)
    (opt,) = optimise_study(study, run_study(study))
    assert not opt.grid_best_in_bounds
    assert -100.0 <= opt.optimum.x <= 100.0


def test_missing_bounds_of_listed_positions_take_the_margin(tmp_path: Path) -> None:
    (tmp_path / "part.gcode").write_text(GCODE)
    text = STUDY.format(index="paper", aggregate="sum").replace(
        "x = [-300.0, 300.0]\ny = [1200.0, 1700.0]\n", ""
    )
    study = load_study_text(tmp_path, text)
    case = study.cases[0]
    assert case.bounds.x is None and case.bounds.z == (800.0, 1200.0)
    from stiffmap.optimise import _bounds

    b = _bounds(study, case)
    margin = study.optimiser.margin
    assert b.x == (0.0 - margin, 200.0 + margin) and b.y == (1400.0 - margin, 1500.0 + margin)


def load_study_text(folder: Path, text: str):
    (folder / "s.toml").write_text(text)
    return load_study(folder / "s.toml")


def test_nothing_feasible_is_said_not_given_a_number(tmp_path: Path, capsys) -> None:
    """A small arm and a part far out of its reach: no grid seed, no feasible optimum, and
    optimum.json says so with nulls rather than numbers."""
    text = paper_study().text.replace('preset = "nachi-sc300f-02"', 'preset = "kuka-kr6-r700-sixx"')
    text = text.replace('branch = "front-up"', "")
    text += "\n[optimise]\nmaxiter = 3\npopsize = 5\n"
    study = load_study_text(tmp_path, text)
    assert study.robot.name == "kuka-kr6-r700-sixx"
    out = tmp_path / "out"
    assert main(["optimise", str(tmp_path / "s.toml"), "--study", "paper-large", "--out",
                 str(out)]) == 0  # fmt: skip
    assert "paper-large: no feasible placement within the bounds" in capsys.readouterr().out
    (case,) = json.loads((out / "optimum.json").read_text())["cases"]
    assert case["grid_best"] is None and case["optimum"]["value"] is None
    assert case["optimum"]["status"] == "unreachable" and case["optimum"]["n_failed"] > 0
    assert case["improvement"] == {"absolute": None, "relative": None}
