"""Joint-stiffness identification (issue 18): estimates, intervals, coverage, experiment plans,
degenerate data, the measurement CSV round trip and the command line end to end.

The truth is always the input of a simulation (the stiffness below), never an earlier output.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import stiffmap
from stiffmap.cli import main
from stiffmap.identification import (
    IdentifiabilityWarning,
    Measurements,
    identified_robot,
    identify,
    plan_experiment,
    read_measurements,
    simulate_measurements,
    write_measurements,
)
from stiffmap.model.robot import Robot
from stiffmap.model.urdf import robot_from_urdf
from stiffmap.reference.kinematics import fk, jacobian
from stiffmap.report import output_folder
from stiffmap.report.identification import write_identification
from urdf_writer import nachi_urdf

TRUE_K = np.array([3.2e6, 2.5e6, 1.6e6, 4.0e5, 3.5e5, 2.0e5]) * 1000.0  # N·mm/rad
NOISE_MM = 0.005
NOISE_RAD = 2e-5
FORCE_N = 2000.0


@pytest.fixture(scope="module")
def nachi() -> Robot:
    return Robot.preset("nachi-sc300f-02")


@pytest.fixture(scope="module")
def truth(nachi: Robot) -> Robot:
    return replace(nachi, joint_stiffness=TRUE_K, stiffness_source="simulation truth")


@pytest.fixture(scope="module")
def plan(truth: Robot):
    """60 tests, 2000 N forces at the TCP, translations measured (the issue's scenario)."""
    with pytest.warns(IdentifiabilityWarning, match="no candidate test identifies k6"):
        return plan_experiment(truth, 60, FORCE_N, NOISE_MM, seed=1)


@pytest.fixture(scope="module")
def plan_lever(truth: Robot):
    """The same with a 300 mm lever and rotations measured: every joint identifiable."""
    return plan_experiment(truth, 60, FORCE_N, NOISE_MM, noise_rad=NOISE_RAD, lever_mm=300.0)


def quiet_identify(robot: Robot, data: Measurements, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentifiabilityWarning)
        return identify(robot, data, **kw)


def inside(result) -> np.ndarray:
    return (result.ci95[:, 0] <= TRUE_K) & (TRUE_K <= result.ci95[:, 1])


# ---------------------------------------------------------------------------- the model
def test_linear_model_matches_finite_differences_of_fk(truth: Robot, plan_lever) -> None:
    """δ = J Kq⁻¹ Jᵀ w against FK(q + Kq⁻¹ Jᵀ w) − FK(q) for a tiny load (second route)."""
    tests = replace(plan_lever.tests, wrench=plan_lever.tests.wrench * 1e-3)
    sim = simulate_measurements(truth, tests, 0.0, noise_rad=0.0)
    q = truth.joints_from_controller(tests.joints_deg)
    dq = np.einsum("nri,nr->ni", jacobian(truth, q), tests.wrench) / TRUE_K
    T0, T1 = fk(truth, q), fk(truth, q + dq)
    dp = T1[:, :3, 3] - T0[:, :3, 3]
    np.testing.assert_allclose(
        sim.displacement[:, :3], dp, atol=2e-5 * np.abs(dp).max()
    )  # 2nd order
    skew = T1[:, :3, :3] @ np.swapaxes(T0[:, :3, :3], 1, 2)
    w = 0.5 * np.stack([skew[:, 2, 1] - skew[:, 1, 2], skew[:, 0, 2] - skew[:, 2, 0],
                        skew[:, 1, 0] - skew[:, 0, 1]], axis=1)  # fmt: skip
    np.testing.assert_allclose(sim.displacement[:, 3:], w, atol=2e-5 * np.abs(w).max())


def test_noise_free_data_give_the_truth(nachi: Robot, truth: Robot, plan_lever) -> None:
    sim = simulate_measurements(truth, plan_lever.tests, 0.0, noise_rad=0.0)
    sim = replace(sim, sigma_mm=None, sigma_rad=None)
    result = quiet_identify(nachi, sim)
    np.testing.assert_allclose(result.stiffness, TRUE_K, rtol=1e-7)
    assert result.identifiable.all()


# ---------------------------------------------------------------------------- the scenario
def test_issue_scenario_within_intervals_and_5_percent(nachi: Robot, truth: Robot, plan) -> None:
    sim = simulate_measurements(truth, plan.tests, NOISE_MM, seed=0)
    with pytest.warns(IdentifiabilityWarning, match=r"not identifiable from these tests: k6\."):
        result = identify(nachi, replace(sim, sigma_mm=None))
    assert result.identifiable.tolist() == [True] * 5 + [False]
    assert inside(result)[:5].all()
    assert np.all(np.abs(result.stiffness[:3] / TRUE_K[:3] - 1) < 0.05)
    assert result.sigma_mm == pytest.approx(NOISE_MM, rel=0.15)
    assert result.loo_rms_mm == pytest.approx(NOISE_MM, rel=0.25)
    assert result.outliers == ()


def test_coverage_over_200_seeds(nachi: Robot, truth: Robot, plan) -> None:
    """95 % intervals cover the truth for 93–97 % of the identifiable joints' estimates, and the
    spread of the estimates matches the plan's predicted standard errors."""
    hits, estimates = [], []
    for seed in range(200):
        sim = simulate_measurements(truth, plan.tests, NOISE_MM, seed=seed)
        result = quiet_identify(nachi, replace(sim, sigma_mm=None))
        assert result.identifiable.tolist() == [True] * 5 + [False]
        hits.append(inside(result)[:5])
        estimates.append(result.stiffness[:5])
    assert 0.93 <= np.mean(hits) <= 0.97
    spread = np.std(estimates, axis=0, ddof=1)
    np.testing.assert_allclose(spread, plan.predicted_std_error[:5], rtol=0.15)


def test_rotations_and_a_lever_identify_k6(nachi: Robot, truth: Robot, plan_lever) -> None:
    sim = simulate_measurements(truth, plan_lever.tests, NOISE_MM, noise_rad=NOISE_RAD, seed=2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no warning at all
        result = identify(nachi, replace(sim, sigma_mm=None, sigma_rad=None))
    assert result.identifiable.all() and inside(result).all()
    # Translations and rotations have their own noise levels, estimated separately.
    assert result.sigma_mm == pytest.approx(NOISE_MM, rel=0.15)
    assert result.sigma_rad == pytest.approx(NOISE_RAD, rel=0.15)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_plan_halves_the_worst_error_of_random_poses(truth: Robot, seed: int) -> None:
    with pytest.warns(IdentifiabilityWarning, match="k6"):
        p = plan_experiment(truth, 60, FORCE_N, NOISE_MM, seed=seed)
    planned, rand = p.predicted_std_error[:5] / TRUE_K[:5], p.random_std_error[:5] / TRUE_K[:5]
    assert np.isinf(p.predicted_std_error[5])
    assert planned.max() <= 0.5 * rand.max()
    # The planned tests are reachable and away from the joint limits (10°).
    q = truth.joints_from_controller(p.tests.joints_deg)
    assert np.all(q >= truth.joint_limits[:, 0] + np.radians(10) - 1e-12)
    assert np.all(q <= truth.joint_limits[:, 1] - np.radians(10) + 1e-12)
    assert np.all(fk(truth, q)[:, 2, 3] >= 0)
    assert np.allclose(np.linalg.norm(p.tests.wrench[:, :3], axis=1), FORCE_N)


def test_geometric_term_reduces_the_error_on_nonlinear_data(nachi: Robot, plan) -> None:
    soft = replace(nachi, joint_stiffness=TRUE_K / 20)
    sim = simulate_measurements(soft, plan.tests, 0.0, nonlinear=True)
    plain = quiet_identify(nachi, sim)
    geometric = quiet_identify(nachi, sim, geometric=True)
    err = lambda r: np.abs(r.stiffness[:5] * 20 / TRUE_K[:5] - 1).max()  # noqa: E731
    assert err(geometric) < 0.5 * err(plain)


def test_an_outlier_is_reported_with_its_line(nachi: Robot, truth: Robot, plan, tmp_path) -> None:
    sim = simulate_measurements(truth, plan.tests, NOISE_MM, seed=4)
    write_measurements(tmp_path / "m.csv", sim)
    lines = (tmp_path / "m.csv").read_text().splitlines()
    cells = lines[10].split(",")
    column = lines[0].split(",").index("dy_mm")
    cells[column] = repr(float(cells[column]) + 0.2)  # 40 σ
    lines[10] = ",".join(cells)
    (tmp_path / "m.csv").write_text("\n".join(lines) + "\n")
    with pytest.warns(IdentifiabilityWarning, match=r"line 11: outlier residual dy"):
        result = identify(nachi, read_measurements(tmp_path / "m.csv"))
    assert [(ln, ax) for ln, ax, _ in result.outliers] == [(11, "dy")]


# ---------------------------------------------------------------------------- degenerate data
def _tests(joints_deg, forces) -> Measurements:
    forces = np.asarray(forces, dtype=float)
    joints = np.broadcast_to(np.asarray(joints_deg, dtype=float), (len(forces), 6))
    return Measurements(joints_deg=joints.copy(), wrench=np.hstack([forces, 0 * forces]))


AXIS_FORCES = np.tile(np.vstack([np.eye(3), -np.eye(3)]) * FORCE_N, (10, 1))


def test_one_pose_at_home_flags_k4_and_k6(nachi: Robot, truth: Robot) -> None:
    """At home (joint 5 at 0, the wrist singular) joints 4 and 6 turn about the same axis
    through the TCP: no force there loads them. The 60 rows are one pose under three load
    directions (±x, ±y, ±z), so each other joint rests on one of them alone (k1 on the y
    forces, k5 on the z forces): the leverage test flags them too."""
    sim = simulate_measurements(truth, _tests([0, 90, 0, 0, 0, 0], AXIS_FORCES), NOISE_MM)
    with pytest.warns(IdentifiabilityWarning, match=r"not identifiable from these tests: k1, k2"):
        result = identify(nachi, sim)
    assert not result.identifiable.any()
    for i in (3, 5):
        assert result.reasons[i].startswith(f"k{i + 1}: no test loads joint {i + 1}")
    for i in (0, 1, 2, 4):
        assert "rests on the tests at one pose and load direction" in result.reasons[i]
    assert "3 distinct pose and load direction pair(s) in 60 rows" in result.reasons[0]
    assert "singular" in " ".join(result.warnings)


def test_one_pose_one_load_flags_the_joints_it_cannot_separate(nachi: Robot, truth: Robot):
    forces = np.tile([[0.0, 0.0, -FORCE_N]], (30, 1))
    sim = simulate_measurements(truth, _tests([10, 80, -20, 30, 40, 10], forces), NOISE_MM)
    result = quiet_identify(nachi, sim)
    # Three measured numbers, repeated: at most three compliances can be told apart.
    assert (~result.identifiable).sum() >= 3
    assert not result.identifiable[0]  # a vertical force never loads the vertical joint 1


def test_forces_along_one_axis_flag_k1(nachi: Robot, truth: Robot, plan) -> None:
    forces = np.tile([[0.0, 0.0, -FORCE_N]], (plan.tests.n_tests, 1))
    tests = replace(plan.tests, wrench=np.hstack([forces, 0 * forces]))
    sim = simulate_measurements(truth, tests, NOISE_MM, seed=5)
    with pytest.warns(IdentifiabilityWarning, match=r"k1, k6\. k1: no test loads joint 1"):
        result = identify(nachi, sim)
    assert result.identifiable.tolist() == [False, True, True, True, True, False]


def test_tcp_on_the_joint6_axis_flags_k6(nachi: Robot, truth: Robot, plan) -> None:
    """The built-in Nachi's TCP lies on the joint-6 axis: forces at the TCP never load it."""
    assert np.allclose(nachi.tool[:2, 3], 0.0)
    sim = simulate_measurements(truth, plan.tests, NOISE_MM, seed=6)
    result = quiet_identify(nachi, sim)
    assert not result.identifiable[5] and np.isnan(result.stiffness[5])
    assert "moments" in result.reasons[5]
    # A moment about the tool axis without rotation measurements: loaded, but invisible.
    wrench = plan.tests.wrench.copy()
    q = nachi.joints_from_controller(plan.tests.joints_deg)
    wrench[:, 3:] = fk(nachi, q)[:, :3, 2] * 3e5  # 300 N·m about the tool z axis
    moments = replace(plan.tests, wrench=wrench, has_moments=True)
    sim = simulate_measurements(truth, moments, NOISE_MM, seed=6)
    result = quiet_identify(nachi, sim)
    assert not result.identifiable[5]
    assert "measure rotations" in result.reasons[5]


def test_identified_robot_keeps_unidentified_joints(nachi: Robot, truth: Robot, plan) -> None:
    sim = simulate_measurements(truth, plan.tests, NOISE_MM, seed=0)
    result = quiet_identify(nachi, sim)
    robot = identified_robot(nachi, result)
    np.testing.assert_array_equal(robot.joint_stiffness[:5], result.stiffness[:5])
    assert robot.joint_stiffness[5] == nachi.joint_stiffness[5]
    assert "k6 not identifiable, kept from: placeholder" in robot.stiffness_source
    assert "60 tests" in robot.stiffness_source and not robot.stiffness_is_placeholder


# ---------------------------------------------------------------------------- files and CLI
def test_measurements_round_trip(truth: Robot, plan_lever, tmp_path: Path) -> None:
    sim = simulate_measurements(truth, plan_lever.tests, NOISE_MM, noise_rad=NOISE_RAD)
    write_measurements(tmp_path / "m.csv", sim)
    back = read_measurements(tmp_path / "m.csv")
    for name in ("joints_deg", "wrench", "displacement", "sigma_mm", "sigma_rad"):
        np.testing.assert_array_equal(getattr(back, name), getattr(sim, name))
    assert back.has_moments and back.has_rotations
    assert back.lines.tolist() == list(range(2, 62))


def test_the_example_in_docs_reads_and_identifies(nachi: Robot) -> None:
    """Through the package's top-level API; the example was simulated with TRUE_K."""
    data = stiffmap.read_measurements(Path(__file__).parents[2] / "docs" / "identify-example.csv")
    result = stiffmap.identify(nachi, data)
    assert data.n_tests == 12 and result.identifiable.all()
    # Within four standard errors (a 95 % interval may miss one joint in six by chance).
    assert np.all(np.abs(result.stiffness - TRUE_K) < 4 * result.std_error)
    assert stiffmap.plan_experiment is plan_experiment
    assert stiffmap.read_measurements is read_measurements


def test_cli_plan_simulate_identify_study(truth: Robot, tmp_path: Path, capsys) -> None:
    truth.to_file(tmp_path / "truth.toml")
    assert main(["identify", "--plan", "nachi-sc300f-02", "--tests", "40", "--force-N", "2000",
                 "--noise-mm", "0.005", "--out", str(tmp_path / "plan")]) == 0  # fmt: skip
    out = capsys.readouterr()
    assert "random poses" in out.out and "k6" in out.err
    assert main(["identify", "--simulate", str(tmp_path / "truth.toml"),
                 str(tmp_path / "plan" / "plan.csv"), "--noise-mm", "0.005", "--seed", "3",
                 "--out", str(tmp_path / "sim")]) == 0  # fmt: skip
    measured = tmp_path / "sim" / "measurements.csv"
    assert main(["identify", "nachi-sc300f-02", str(measured), "--out",
                 str(tmp_path / "id")]) == 0  # fmt: skip
    out = capsys.readouterr()
    assert "not identifiable from these tests: k6" in out.err
    doc = json.loads((tmp_path / "id" / "identification.json").read_text())
    for key in (
        "stiffness_Nm_per_rad",
        "std_error_Nm_per_rad",
        "ci95_Nm_per_rad",
        "identifiable",
        "rms_residual_mm",
        "loo_rms_mm",
        "n_tests",
        "condition_number",
    ):
        assert key in doc  # fmt: skip
    assert doc["identifiable"] == [True] * 5 + [False] and doc["n_tests"] == 40
    assert doc["stiffness_Nm_per_rad"][5] is None and doc["condition_number"] is None
    k = np.array(doc["stiffness_Nm_per_rad"][:3]) * 1000
    assert np.all(np.abs(k / TRUE_K[:3] - 1) < 0.05)
    robot = Robot.from_file(tmp_path / "id" / "robot.toml")
    np.testing.assert_allclose(robot.joint_stiffness[:5] / 1000, doc["stiffness_Nm_per_rad"][:5])
    assert f"identified from {measured}" in robot.stiffness_source
    assert (tmp_path / "id" / "identification.png").read_bytes()[:4] == b"\x89PNG"
    assert "k6: no test loads joint 6" in (tmp_path / "id" / "identification.html").read_text()

    # The identified robot runs in a study unchanged; the deflection outputs name its source.
    study = tmp_path / "study.toml"
    study.write_text(
        '[robot]\nfile = "id/robot.toml"\nbranch = "front-up"\n\n[evaluation]\n'
        'index = "paper"\naggregate = "sum"\n\n[load]\nmass_kg = 100.0\n\n'
        '[[study]]\nname = "s"\nangles = [0]\n\n[study.path]\nkind = "zigzag"\n'
        "length = 100.0\nwidth = 100.0\nheight = 20.0\nlayer = 10.0\ntrack_width = 20.0\n"
        'overlap = 0.3\n\n[study.placements]\nkind = "grid"\nx = [-100.0, 100.0]\n'
        "y = [1400.0, 1600.0]\nz = [1000.0, 1200.0]\ncube = 200.0\n"
    )
    assert main(["study", str(study), "--out", str(tmp_path / "study-out")]) == 0
    report = (tmp_path / "study-out" / "report.html").read_text()
    assert "Deflection with the joint stiffness of identified from" in report


def test_cli_bad_measurement_file_is_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text("j1_deg,j2_deg,j3_deg,j4_deg,j5_deg,j6_deg,fx_N,fy_N,fz_N,dx_mm,dy_mm,dz_mm\n"
                   "0,90,0,0,30,0,0,0,-2000,0.1,abc,0.3\n")  # fmt: skip
    run = subprocess.run(
        [sys.executable, "-m", "stiffmap.cli", "identify", "nachi-sc300f-02", str(bad), "--out",
         str(tmp_path / "o")], capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert run.returncode == 2
    assert run.stderr.strip().splitlines() == [
        f"stiffmap: error: {bad}: line 2, column dy_mm: expected a finite number, got 'abc'"
    ]


def test_urdf_robot_gets_a_stiffness_side_file(truth: Robot, plan, tmp_path: Path) -> None:
    urdf = nachi_urdf(tmp_path / "r.urdf")
    robot = robot_from_urdf(urdf, stiffness=[1e6] * 6)
    sim = simulate_measurements(replace(robot, joint_stiffness=TRUE_K), plan.tests, NOISE_MM)
    result = quiet_identify(robot, sim)
    with output_folder(tmp_path / "out", force=False, command="identify") as out:
        written = write_identification(result, robot, out)
    assert written[0].name == "stiffness.toml"
    side = tomllib.loads((out / "stiffness.toml").read_text())
    again = robot_from_urdf(urdf, stiffness_file=out / "stiffness.toml")
    np.testing.assert_allclose(again.joint_stiffness[:5], result.stiffness[:5])
    assert side["source"].startswith("identified from")
