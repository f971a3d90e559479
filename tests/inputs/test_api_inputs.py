"""The Python API refuses what is not a real number (issue 26, item 5) and the identification
commands check their counts before any work (item 2): one InputError line each, no NumPy
warning on the way.
"""

from __future__ import annotations

import subprocess
import sys
import time
import warnings
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

import stiffmap
from stiffmap.errors import InputError
from stiffmap.identification import plan_experiment, simulate_measurements
from stiffmap.reference import kinematics as ref_kin
from stiffmap.reference import stiffness as ref_stiff
from stiffmap.reference.ik import ik as ref_ik
from stiffmap.study.toolaxis import tool_rotation
from urdf_writer import write_urdf


@pytest.fixture(scope="module")
def nachi() -> stiffmap.Robot:
    return stiffmap.Robot.preset("nachi-sc300f-02")


NOT_REAL = [
    ([0.1j, 0, 0, 0, 0, 0], "complex numbers (the imaginary part would be dropped)"),
    (np.zeros(6, dtype=complex), "complex numbers (the imaginary part would be dropped)"),
    ([None, 0, 0, 0, 0, 0], "Python objects (None or values that are not numbers among them)"),
    ([Fraction(1, 2)] * 6, "Python objects (None or values that are not numbers among them)"),
    (["0"] * 6, "strings"),
    ([True] * 6, "booleans"),
]


@pytest.mark.parametrize(("q", "got"), NOT_REAL)
@pytest.mark.parametrize(
    "call",
    [stiffmap.fk, stiffmap.jacobian, ref_kin.fk, ref_kin.jacobian,
     lambda robot, q: robot.controller_from_joints(q)],
    ids=["fk", "jacobian", "reference.fk", "reference.jacobian", "controller_from_joints"],
)  # fmt: skip
def test_joint_values_that_are_not_real_are_refused(nachi, call, q, got) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a ComplexWarning or RuntimeWarning fails the test
        with pytest.raises(InputError) as info:
            call(nachi, q)
    assert str(info.value) == f"argument: q: expected real numbers, got {got}"


@pytest.mark.parametrize("call", [stiffmap.fk, stiffmap.jacobian, ref_kin.fk, stiffmap.ik])
@pytest.mark.parametrize("robot", [None, "nachi-sc300f-02", 3])
def test_a_robot_that_is_not_a_robot_is_refused(call, robot) -> None:
    arg = np.eye(4) if call is stiffmap.ik else np.zeros(6)
    with pytest.raises(InputError, match=r"^argument: robot: expected a Robot \(Robot.preset"):
        call(robot, arg)


def test_none_and_ragged_inputs(nachi) -> None:
    with pytest.raises(InputError, match=r"^argument: q: expected real numbers, got None$"):
        stiffmap.fk(nachi, None)
    with pytest.raises(InputError, match=r"^argument: q: expected an array of real numbers"):
        stiffmap.fk(nachi, [[0, 0, 0, 0, 0, 0], [0, 0]])
    with pytest.raises(InputError, match=r"^argument: T: expected real numbers, got complex"):
        stiffmap.ik(nachi, np.eye(4) * (1 + 0j))
    with pytest.raises(InputError, match=r"^argument: T: expected real numbers, got complex"):
        ref_ik(nachi, np.eye(4) * (1 + 0j))
    with pytest.raises(InputError, match=r"^argument: study: expected a Study .*, got None$"):
        stiffmap.run_study(None)


def test_stiffness_functions_refuse_complex_and_none() -> None:
    J = np.eye(6)
    with pytest.raises(InputError, match=r"^argument: J: expected real numbers, got complex"):
        ref_stiff.cartesian_stiffness(J * (1 + 1j), np.ones(6))
    with pytest.raises(InputError, match=r"^argument: kq: expected real numbers, got Python obj"):
        ref_stiff.compliance(J, [1, 2, 3, 4, 5, None])
    # Real input of any integer or float type still works, and the same as float64.
    np.testing.assert_allclose(
        ref_stiff.compliance(J.astype(np.float32), np.arange(1, 7)),
        ref_stiff.compliance(J, np.arange(1.0, 7.0)),
    )


def test_robot_constructor_refuses_complex_and_none(nachi) -> None:
    from dataclasses import replace

    with pytest.raises(InputError, match=r"^argument: d: expected real numbers, got complex"):
        replace(nachi, d=nachi.d * (1 + 0j))
    with pytest.raises(InputError, match=r"^argument: tool: expected real numbers, got None$"):
        replace(nachi, tool=None)
    with pytest.raises(InputError, match=r"^argument: home: expected shape \(6,\), got \(5,\)$"):
        replace(nachi, home=np.zeros(5))


@pytest.mark.parametrize("angle", [np.inf, -np.inf, np.nan])
def test_a_tool_angle_that_is_not_finite_is_refused_without_a_warning(angle) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        with pytest.raises(InputError, match=r"^argument: tool angle: expected a finite angle"):
            tool_rotation(angle)


def test_plan_tests_are_checked_against_the_candidates_before_any_work(nachi) -> None:
    start = time.perf_counter()
    with pytest.raises(InputError) as info:
        plan_experiment(nachi, 1_000_000_000, 2000.0, 0.005)
    assert str(info.value) == (
        "argument: tests: expected at most 3,600 tests (the 300 candidate poses × 12 loads to "
        "choose from), got 1,000,000,000"
    )
    with pytest.raises(InputError, match=r"at most 14,400 tests \(the 300 candidate poses × 48"):
        plan_experiment(nachi, 14_401, 2000.0, 0.005, lever_mm=300.0)
    assert time.perf_counter() - start < 1.0  # no candidate was made (before: 60 s)


@pytest.mark.parametrize(("seed", "got"), [(-1, "-1"), (1.5, "1.5"), (True, "True")])
def test_a_seed_that_is_not_a_natural_number_is_refused(nachi, seed, got) -> None:
    with pytest.raises(InputError, match=rf"^argument: seed: expected an integer ≥ 0, got {got}$"):
        plan_experiment(nachi, 6, 2000.0, 0.005, seed=seed)
    plan = stiffmap.identification.Measurements(np.zeros((1, 6)), np.zeros((1, 6)))
    with pytest.raises(InputError, match=rf"^argument: seed: expected an integer ≥ 0, got {got}$"):
        simulate_measurements(nachi, plan, 0.005, seed=seed)


def cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", "import sys; from stiffmap.cli import main; sys.exit(main())",
         *args], capture_output=True, text=True, timeout=300,
    )  # fmt: skip


@pytest.mark.parametrize(
    ("option", "message"),
    [(("--seed", "-1"), "stiffmap: error: argument: seed: expected an integer ≥ 0, got -1"),
     (("--tests", "1000000000"), "stiffmap: error: argument: tests: expected at most 3,600 "
      "tests (the 300 candidate poses × 12 loads to choose from), got 1,000,000,000")],
)  # fmt: skip
def test_identify_plan_counts_are_one_line(tmp_path: Path, option, message) -> None:
    done = cli("identify", "--plan", "nachi-sc300f-02", "--noise-mm", "0.005",
               "--out", str(tmp_path / "out"), *option)  # fmt: skip
    assert done.returncode == 2
    assert done.stderr.strip() == message


def test_a_chain_of_10006_revolute_joints_is_refused_in_a_short_line(tmp_path: Path) -> None:
    joints = [
        {"name": f"j{k}", "type": "revolute", "origin": np.eye(4), "axis": [0.0, 0.0, 1.0],
         "limit": (-1.0, 1.0)}
        for k in range(1, 10_007)
    ]  # fmt: skip
    path = write_urdf(tmp_path / "long.urdf", joints)
    with pytest.raises(InputError) as info:
        stiffmap.robot_from_urdf(path, stiffness=[1e6] * 6)
    message = str(info.value)
    assert message == (
        f"{path}: chain 'link_0' -> 'link_10006': has 10006 revolute joints (j1, j2, j3, j4, "
        "j5, j6, j7, j8 and 9,998 more), expected 6"
    )
