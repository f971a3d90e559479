"""Limits on everything: non-regular and oversized inputs, the run's size and workers, values
that are not finite (the OVERFLOW status) and the study text embedded in report.html."""

from __future__ import annotations

import dataclasses
import os
import re
from pathlib import Path

import numpy as np
import pytest

from stiffmap.cli import main
from stiffmap.engine.evaluate import evaluate_placements, evaluate_poses
from stiffmap.errors import InputError
from stiffmap.limits import MAX_STREAM_BYTES, MAX_TEXT_BYTES, RANGES, range_problem
from stiffmap.model.robot import Robot
from stiffmap.model.urdf import robot_from_urdf
from stiffmap.paths.gcode import read_gcode
from stiffmap.paths.pointcsv import read_points_csv
from stiffmap.paths.processload import read_point_loads
from stiffmap.reference.loads import ToolLoad
from stiffmap.reference.pipeline import evaluate_placements_reference, evaluate_poses_reference
from stiffmap.status import Status, flag_overflow, status_labels
from stiffmap.study import load_study
from urdf_writer import nachi_urdf

BAD = Path(__file__).parents[1] / "data" / "bad"
SEEDS = BAD / "seeds"
PRESET = Path(__file__).parents[2] / "src" / "stiffmap" / "model" / "presets"

DEVICE = "/dev/zero: a character device, not a regular file: expected a"
READERS = {
    "robot": (Robot.from_file, "robot"),
    "study": (load_study, "study"),
    "urdf": (lambda p: robot_from_urdf(p, stiffness=[1e6] * 6), "URDF"),
    "gcode": (read_gcode, "G-code"),
    "csv": (read_points_csv, "points CSV"),
    "loads": (lambda p: read_point_loads(p, 10), "point load CSV"),
}


@pytest.mark.parametrize("kind", list(READERS))
def test_a_fifo_is_refused_without_blocking(kind: str, tmp_path: Path) -> None:
    # Before, open() of a FIFO without a writer blocked forever.
    fifo = tmp_path / "in.fifo"
    os.mkfifo(fifo)
    read, what = READERS[kind]
    message = f"{fifo}: a FIFO (named pipe), not a regular file: expected a {what} file"
    with pytest.raises(InputError, match=f"^{re.escape(message)}$"):
        read(fifo)


@pytest.mark.parametrize("kind", list(READERS))
def test_a_device_is_refused(kind: str) -> None:
    # Before, /dev/zero as a robot or study file grew past 3 GB in seconds.
    read, what = READERS[kind]
    message = f"/dev/zero: a character device, not a regular file: expected a {what} file"
    with pytest.raises(InputError, match=f"^{re.escape(message)}$"):
        read("/dev/zero")


@pytest.mark.parametrize(
    ("kind", "cap"),
    [("robot", MAX_TEXT_BYTES), ("study", MAX_TEXT_BYTES), ("urdf", MAX_TEXT_BYTES),
     ("gcode", MAX_STREAM_BYTES), ("csv", MAX_STREAM_BYTES)],
)  # fmt: skip
def test_a_file_beyond_its_byte_cap_is_refused(kind: str, cap: int, tmp_path: Path) -> None:
    big = tmp_path / "big.file"
    with open(big, "wb") as handle:  # sparse: no disk space is used
        handle.truncate(cap + 1)
    read, what = READERS[kind]
    size = "16 MiB" if cap == MAX_TEXT_BYTES else "1 GiB"
    message = f"{big}: {cap + 1:,} bytes: expected a {what} file of at most {cap:,} bytes ({size})"
    with pytest.raises(InputError, match=f"^{re.escape(message)}$"):
        read(big)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["study", "/dev/zero"], f"{DEVICE} study file"),
        (["robot", "show", "/dev/zero"], f"{DEVICE} robot file"),
    ],
)  # fmt: skip
def test_the_cli_refuses_a_device_in_one_line(
    argv: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    os.chdir(tmp_path)
    assert main(argv) == 2
    assert capsys.readouterr().err == f"stiffmap: error: {message}\n"


def test_workers_beyond_four_per_core_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Before, --workers 1000 started a thousand processes.
    out = tmp_path / "out"
    assert main(["study", "--workers", "1000", "--out", str(out)]) == 2
    cap = 4 * (os.cpu_count() or 1)
    assert capsys.readouterr().err == (
        f"stiffmap: error: argument: --workers: expected at most {cap} (4 per core), got 1000; "
        "pass --yes to start more\n"
    )
    assert not out.exists()  # refused before the folder is made


def _study_text(cube: float, extra: str = "") -> str:
    text = (SEEDS / "study.toml").read_text()
    text = text.replace("angles = [0, 60, 120]", "angles = [0, 60, 120, 180, 240, 300]")
    text = text.replace('file = "robot.toml"', f'file = "{SEEDS / "robot.toml"}"')
    text = text.replace("[evaluation]\n", f"[evaluation]\n{extra}")
    first = text.index("[[study]]")
    second = text.index("[[study]]", first + 1)
    case = text[first:second].replace("cube = 200.0", f"cube = {cube}")
    return text[:first] + case


def test_a_study_beyond_the_evaluation_cap_is_refused_with_its_estimate(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Before, 10^9 placements (about 21 h) started without a word.
    path = tmp_path / "big.toml"
    path.write_text(_study_text(4.0))
    study = load_study(path)
    total = study.n_evaluations
    assert total > 1_000_000_000
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    minutes = total / 630_000 / 60
    assert 2 <= minutes < 120
    shown = f"{minutes:.0f} min"
    assert err == (
        f"stiffmap: error: {path}: {total:,} pose evaluations (about {shown}), more than the "
        "limit of 1,000,000,000: pass --yes or raise [evaluation] max_evaluations to run it\n"
    )
    assert not out.exists()


def test_the_study_file_sets_its_own_evaluation_cap(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "small.toml"
    path.write_text(_study_text(200.0, "max_evaluations = 10\n"))
    study = load_study(path)
    assert study.max_evaluations == 10
    assert main(["study", str(path), "--out", str(tmp_path / "out")]) == 2
    assert "more than the limit of 10: pass --yes" in capsys.readouterr().err
    path.write_text(_study_text(200.0, "max_evaluations = 0\n"))
    with pytest.raises(
        InputError, match=r"evaluation\.max_evaluations: expected an integer >= 1, got 0$"
    ):
        load_study(path)


# ---------------------------------------------------------------------- OVERFLOW
def _stiff(robot: Robot, kq: float) -> Robot:
    return dataclasses.replace(robot, joint_stiffness=np.full(6, kq))


def _path() -> tuple[np.ndarray, np.ndarray]:
    points = np.array([[0.0, 0.0, 0.0], [50.0, 0.0, 0.0], [50.0, 40.0, 0.0], [0.0, 40.0, 10.0]])
    positions = np.array([[0.0, 1500.0, 1000.0], [200.0, 1400.0, 900.0]])
    return points, positions


def test_flag_overflow_marks_values_that_stand_but_are_not_finite() -> None:
    value = np.array([1.0, np.inf, np.nan, np.inf, -np.inf])
    status = np.array([Status.OK, Status.OK, Status.UNREACHABLE, Status.SINGULAR, Status.OK])
    v, s = flag_overflow(value, status)
    np.testing.assert_array_equal(
        s, [Status.OK, Status.OVERFLOW, Status.UNREACHABLE, Status.SINGULAR, Status.OVERFLOW]
    )
    np.testing.assert_array_equal(np.isnan(v), [False, True, True, False, True])
    assert list(status_labels(s)) == ["ok", "overflow", "unreachable", "singular", "overflow"]


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the reference's NumPy overflows
def test_a_value_that_overflows_per_point_is_overflow_in_engine_and_reference(nachi: Robot) -> None:
    # Before, 1e305 N·m/rad gave value inf, status ok, ranked.
    robot = _stiff(nachi, 1e308)
    points, positions = _path()
    angles = np.radians([0.0, 90.0])
    for evaluate in (evaluate_placements, evaluate_placements_reference):
        res = evaluate(robot, points, positions, angles, per_point=True)
        assert np.all(res.status == Status.OVERFLOW), evaluate.__name__
        assert np.all(np.isnan(res.value)) and np.all(np.isnan(res.worst))
        assert np.all(res.point_status == Status.OVERFLOW)
        assert np.all(res.n_failed == len(points)) and np.all(res.first_failed == 0)
    poses = np.tile(np.eye(4), (3, 1, 1))
    poses[:, :3, :3] = np.diag([1.0, -1.0, -1.0])
    poses[:, :3, 3] = positions[0] + points[:3]
    for evaluate in (evaluate_poses, evaluate_poses_reference):
        value, status = evaluate(robot, poses)
        np.testing.assert_array_equal(status, Status.OVERFLOW)
        assert np.all(np.isnan(value))


def test_finite_values_whose_sum_overflows_are_overflow(nachi: Robot) -> None:
    points, positions = _path()
    angles = np.radians([0.0, 90.0])
    unit = evaluate_placements_reference(_stiff(nachi, 1.0), points, positions, angles,
                                         per_point=True)  # fmt: skip
    assert np.all(unit.status == Status.OK)
    # E is linear in kq (no load). With kq so large that every path's sum passes the largest
    # float, each point's value (and 2 E, the largest partial sum formed) stays below it.
    big = np.finfo(float).max
    kq = big / (0.95 * unit.value.min())
    assert 2.0 * unit.point_value.max() * kq < big
    robot = _stiff(nachi, kq)
    for evaluate in (evaluate_placements, evaluate_placements_reference):
        res = evaluate(robot, points, positions, angles, per_point=True)
        assert np.all(np.isfinite(res.point_value)) and np.all(res.point_status == Status.OK)
        np.testing.assert_allclose(res.point_value, unit.point_value * kq, rtol=1e-9)
        np.testing.assert_array_equal(res.status, Status.OVERFLOW)
        assert np.all(np.isnan(res.value)) and np.all(np.isnan(res.worst))
        np.testing.assert_array_equal(res.n_failed, 0)
        mean = evaluate(robot, points, positions, angles, aggregate="max")
        np.testing.assert_array_equal(mean.status, Status.OK)  # the largest value is finite
        np.testing.assert_allclose(mean.value, unit.point_value.max(axis=-1) * kq, rtol=1e-9)


# ---------------------------------------------------------------------- physical ranges
@pytest.mark.parametrize(
    ("kind", "value", "problem"),
    [
        ("stiffness", 0.5, "expected a stiffness within [1, 1e+10] N·m/rad, got 0.5 N·m/rad"),
        ("length", -2e5, "expected a length within [-100000, 100000] mm, got -200000 mm"),
        ("angle", 361.0, "expected an angle within [-360, 360] deg, got 361 deg"),
        ("mass", 1e6, "expected a mass within [0, 100000] kg, got 1e+06 kg"),
        ("stiffness", 1e10, None),
        ("limit", -720.0, None),
    ],
)
def test_range_problem_names_the_range(kind: str, value: float, problem: str | None) -> None:
    assert kind in RANGES
    assert range_problem(kind, value) == problem


def test_a_tool_load_beyond_its_range_is_refused() -> None:
    with pytest.raises(
        InputError,
        match=r"^load: mass_kg: expected a mass within \[0, 100000\] kg, got 1e\+300 kg$",
    ):
        ToolLoad(mass_kg=1e300)
    with pytest.raises(
        InputError,
        match=r"^load: cog: expected a length within \[-100000, 100000\] mm, got 1e\+06 mm$",
    ):
        ToolLoad(cog=(0.0, 1e6, 0.0))


def test_robot_tool_and_base_beyond_their_range_are_refused(tmp_path: Path) -> None:
    text = (PRESET / "nachi-sc300f-02.toml").read_text()
    path = tmp_path / "r.toml"
    path.write_text(text.replace("xyz = [0.0, 0.0, 235.0]", "xyz = [0.0, 0.0, 1e7]"))
    with pytest.raises(
        InputError,
        match=r"tool\.xyz\[2\]: expected a length within \[-100000, 100000\] mm, got 1e\+07 mm$",
    ):
        Robot.from_file(path)
    path.write_text(text + "\n[base]\nzyx = [1e300, 0.0, 0.0]\n")
    with pytest.raises(
        InputError,
        match=r"base\.zyx\[0\]: expected an angle within \[-360, 360\] deg, got 1e\+300 deg$",
    ):
        Robot.from_file(path)


def test_a_urdf_with_duplicate_joint_or_link_names_is_refused(tmp_path: Path) -> None:
    path = nachi_urdf(tmp_path / "arm.urdf")
    text = path.read_text()
    assert robot_from_urdf(path, stiffness=[1e6] * 6).name == "nachi"
    names = re.findall(r'<joint name="([^"]+)"', text)
    path.write_text(text.replace(f'<joint name="{names[1]}"', f'<joint name="{names[0]}"'))
    with pytest.raises(
        InputError,
        match=f"^{path}: joint: two <joint> elements named '{names[0]}': expected unique names$",
    ):
        robot_from_urdf(path, stiffness=[1e6] * 6)
    dup = text.replace("</robot>", '  <link name="link_0"/>\n</robot>')
    path.write_text(dup)
    with pytest.raises(
        InputError,
        match=f"^{path}: link: two <link> elements named 'link_0': expected unique names$",
    ):
        robot_from_urdf(path, stiffness=[1e6] * 6)
