"""Tool-axis freedom: candidates, the dynamic programme against brute force, and the study:
freedom never makes a placement worse than the fixed orientation."""

from __future__ import annotations

import itertools
import re
import warnings
from dataclasses import replace

import numpy as np
import pytest

from stiffmap.engine.evaluate import evaluate_placements
from stiffmap.errors import InputError
from stiffmap.paths.placement import TOOL_DOWN
from stiffmap.status import Status
from stiffmap.study import paper_study, parse_study, run_study
from stiffmap.study.toolaxis import (
    ToolAxis,
    choose_per_placement,
    choose_per_point,
    fold_points,
    tool_rotation,
)


# ---------------------------------------------------------------------------- candidates
def test_candidates() -> None:
    full = ToolAxis(mode="placement").angles_deg
    assert len(full) == 36 and full[0] == -180.0 and full[-1] == 170.0  # 180 is -180
    assert ToolAxis(mode="placement", lower=-90, upper=90, step=30).angles_deg.tolist() == [
        -90, -60, -30, 0, 30, 60, 90
    ]  # fmt: skip
    assert ToolAxis().angles_deg.tolist() == [0.0]  # mode "none": the fixed orientation
    assert ToolAxis(mode="point", step=10, max_change=25).max_steps == 2
    assert ToolAxis(mode="point", lower=0, upper=360, step=90).full_turn
    # Candidates are multiples of the step, so 0 is one whenever the range holds it.
    sevens = ToolAxis(mode="placement", lower=-30, upper=30, step=7).angles_deg
    assert sevens.tolist() == [-28, -21, -14, -7, 0, 7, 14, 21, 28]
    assert ToolAxis(mode="placement", lower=5, upper=95, step=10).angles_deg[0] == 10.0
    # 360 is no multiple of 7: no wrap-round between the ends.
    assert not ToolAxis(mode="point", step=7).full_turn


def test_angles_unwrap_across_the_half_turn() -> None:
    axis = ToolAxis(mode="point", step=10)  # -180 … 170, 36 candidates, circular
    assert axis.chosen_deg(np.array([35, 0, 1])).tolist() == [170.0, 180.0, 190.0]
    assert axis.chosen_deg(np.array([[1, 0, 35]])).tolist() == [[-170.0, -180.0, -190.0]]


@pytest.mark.parametrize(
    ("kwargs", "location"),
    [
        ({"mode": "sometimes"}, "mode"),
        ({"lower": 10.0, "upper": 0.0}, "range"),
        ({"lower": 0.0, "upper": 400.0}, "range"),
        ({"step": 0.0}, "step"),
        ({"step": 1e-3}, "step"),
        ({"max_change": -1.0}, "max_change"),
        ({"mode": "placement", "lower": 1.0, "upper": 2.0}, "step"),  # no multiple of 10
    ],
)
def test_bad_tool_axis(kwargs: dict, location: str) -> None:
    with pytest.raises(InputError, match=f"^argument: {location}: ") as exc:
        ToolAxis(**kwargs)
    assert exc.value.location == location


def test_tool_rotation_turns_about_the_tool_axis() -> None:
    g = np.radians([0.0, 30.0, -120.0])
    R = tool_rotation(g)
    assert R.shape == (3, 3, 3)
    np.testing.assert_allclose(
        np.einsum("nki,nkj->nij", R, R), np.broadcast_to(np.eye(3), R.shape), atol=1e-15
    )
    # The tool's z axis (the nozzle) stays; its x axis turns by γ about it.
    np.testing.assert_allclose(R[:, :, 2], np.broadcast_to(TOOL_DOWN[:, 2], (3, 3)), atol=1e-15)
    cos = np.einsum("ni,i->n", R[:, :, 0], TOOL_DOWN[:, 0])
    np.testing.assert_allclose(cos, np.cos(g), atol=1e-15)
    np.testing.assert_allclose(R[0], TOOL_DOWN, atol=1e-15)


# ---------------------------------------------------------------------------- selection
def brute_force(value, status, aggregate, larger, max_steps, circular):
    """The best (failures, aggregate cost) over every sequence of candidates, by enumerating
    all ``G**N`` of them."""
    N, G = value.shape
    seqs = np.array(list(itertools.product(range(G), repeat=N)))
    steps = np.abs(np.diff(seqs, axis=1))
    if circular:
        steps = np.minimum(steps, G - steps)
    seqs = seqs[np.all(steps <= max_steps, axis=1)]
    v = value[np.arange(N), seqs]
    ok = status[np.arange(N), seqs] == Status.OK
    fails = (~ok).sum(axis=1)
    masked = np.where(ok, v, np.nan)
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN rows: no OK point
        fold = {"sum": np.nansum, "mean": np.nansum, "min": np.nanmin, "max": np.nanmax}
        agg = np.nan_to_num(fold[aggregate](masked, axis=1), nan=0.0)
    cost = -agg if larger else agg
    k = np.lexsort((cost, fails))[0]
    return fails[k], cost[k]


@pytest.mark.parametrize("aggregate", ["sum", "mean", "min", "max"])
@pytest.mark.parametrize("larger", [True, False])
@pytest.mark.parametrize(("max_steps", "circular"), [(0, False), (1, False), (1, True), (2, True)])
def test_dynamic_programme_matches_brute_force(aggregate, larger, max_steps, circular) -> None:
    # A fixed integer per case (hash() of a str changes with PYTHONHASHSEED).
    case = ["sum", "mean", "min", "max"].index(aggregate) * 16 + larger * 8 + max_steps * 2
    rng = np.random.default_rng(case + circular)
    M, N, G = 10, 5, 5
    value = rng.uniform(1.0, 10.0, (M, N, G))
    status = np.where(rng.random((M, N, G)) < 0.2, Status.UNREACHABLE, Status.OK).astype(np.int8)
    value[status != Status.OK] = np.nan
    choice = choose_per_point(
        value, status, aggregate=aggregate, larger_is_better=larger,
        max_steps=max_steps, circular=circular,
    )  # fmt: skip
    assert choice.shape == (M, N)
    for m in range(M):
        seq = choice[m]
        steps = np.abs(np.diff(seq))
        if circular:
            steps = np.minimum(steps, G - steps)
        assert np.all(steps <= max_steps)
        v, s = value[m, np.arange(N), seq], status[m, np.arange(N), seq]
        ok = s == Status.OK
        fails = int((~ok).sum())
        want = brute_force(value[m], status[m], aggregate, larger, max_steps, circular)
        assert fails == want[0]
        if ok.any():
            fold = {"sum": np.sum, "mean": np.sum, "min": np.min, "max": np.max}[aggregate]
            got = fold(v[ok])
            assert (-got if larger else got) == pytest.approx(want[1], rel=1e-12)


def test_no_step_allowed_is_one_angle_per_placement() -> None:
    rng = np.random.default_rng(3)
    value = rng.uniform(1.0, 2.0, (30, 8, 6))
    status = np.zeros(value.shape, dtype=np.int8)
    choice = choose_per_point(value, status, aggregate="sum", larger_is_better=True,
                              max_steps=0, circular=True)  # fmt: skip
    assert np.all(choice == choice[:, :1])
    pick = choose_per_placement(value.sum(axis=1).T, np.zeros((6, 30), np.int32), True)
    np.testing.assert_array_equal(choice[:, 0], pick)


def test_per_placement_prefers_fewer_failures() -> None:
    value = np.array([[5.0, np.nan], [1.0, 3.0]])  # (G, P): candidate 0 fails at placement 1
    n_failed = np.array([[0, 2], [0, 0]], dtype=np.int32)
    assert choose_per_placement(value, n_failed, True).tolist() == [0, 1]
    assert choose_per_placement(value, n_failed, False).tolist() == [1, 1]


# ---------------------------------------------------------------------------- in a study
def small_study(mode: str, tool_offset: float = 150.0, **tool_axis):
    """The paper's small path on 8 cubes, two angles, a tool load; a tool-axis mode. The
    tool is moved ``tool_offset`` mm off the flange axis (an angled nozzle or a side spindle):
    on the axis, turning the tool only turns joint 6 and changes no stiffness."""
    study = paper_study()
    tool = study.robot.tool.copy()
    tool[0, 3] += tool_offset
    robot = replace(study.robot, tool=tool)
    case = study.cases[0]
    case = replace(case, positions=case.positions[::6][:8], angles_deg=np.array([0.0, 120.0]))
    axis = ToolAxis(mode=mode, **({"lower": -90, "upper": 90, "step": 30} | tool_axis))
    return replace(study, robot=robot, cases=(case,), tool_axis=axis)


@pytest.fixture(scope="module")
def three_modes():
    return {
        mode: run_study(small_study(mode, max_change=30)) for mode in ("none", "placement", "point")
    }


def test_on_the_flange_axis_the_tool_angle_changes_nothing() -> None:
    """With the TCP on joint 6's axis a turn about the tool axis moves joint 6 only: the
    Jacobian, hence K and every index, stays (to rounding); a second, physical check."""
    fixed = run_study(small_study("none", tool_offset=0.0)).table
    free = run_study(small_study("placement", tool_offset=0.0)).table
    np.testing.assert_allclose(free["value"], fixed["value"], rtol=1e-9)


def test_freedom_never_worse_than_the_fixed_orientation(three_modes) -> None:
    fixed, per_placement, per_point = (three_modes[m].table for m in ("none", "placement", "point"))
    assert fixed["reachable"].all()  # the comparison covers every placement
    for table in (per_placement, per_point):
        assert table["reachable"].all()
    v0, v1, v2 = fixed["value"], per_placement["value"], per_point["value"]
    assert np.all(v1 >= v0 * (1 - 1e-12))
    assert np.all(v2 >= v1 * (1 - 1e-12))  # constant sequences are among the point mode's
    assert np.any(v1 > v0 * (1 + 1e-6))  # and the freedom does something here
    # The secondary index is reported at the chosen angles, so it may move either way.
    assert "displacement_mm_per_N" in per_point.columns


def test_chosen_angles_are_reported_and_reproduce_the_value(three_modes) -> None:
    res = three_modes["placement"]
    study = res.study
    case = study.cases[0]
    table = res.table
    assert set(table["tool_angle_deg"]) <= set(study.tool_axis.angles_deg)
    assert table["tool_angle_deg"].nunique() > 1  # several candidates picked
    for _, row in table.iloc[[0, 5, 11, 14]].iterrows():
        direct = evaluate_placements(
            study.robot, case.path.turning_points, np.array([[row.x, row.y, row.z]]),
            np.radians([row.angle_deg]), branch=study.branch,
            rotation=tool_rotation(np.radians(row.tool_angle_deg)),
        )  # fmt: skip
        assert direct.value[0, 0] == row["value"]
        # The secondary index is evaluated at the same tool angle.
        second = evaluate_placements(
            study.robot, case.path.turning_points, np.array([[row.x, row.y, row.z]]),
            np.radians([row.angle_deg]), branch=study.branch, index="displacement",
            aggregate="max", rotation=tool_rotation(np.radians(row.tool_angle_deg)),
        )  # fmt: skip
        assert second.value[0, 0] == row["displacement_mm_per_N"]


def test_per_point_angles_are_smooth_and_fold_to_the_value(three_modes) -> None:
    res = three_modes["point"]
    study = res.study
    case = study.cases[0]
    detail = res.details[case.name]
    angles = detail.best_tool_angles
    assert angles.shape == (case.path.n_turning,)
    assert np.all(np.abs(np.diff(angles)) <= study.tool_axis.max_change + 1e-9)
    row = res.table.loc[detail.best_row]
    assert angles.min() == row["tool_angle_min_deg"] and angles.max() == row["tool_angle_max_deg"]
    assert np.sum(detail.best_values) == pytest.approx(row["value"], rel=1e-12)
    # Each point's value is the fixed-angle evaluation at that point's angle.
    for k in (0, 17, len(angles) - 1):
        direct = evaluate_placements(
            study.robot, case.path.turning_points, np.array([[row.x, row.y, row.z]]),
            np.radians([row.angle_deg]), branch=study.branch, per_point=True,
            rotation=tool_rotation(np.radians(angles[k])),
        )  # fmt: skip
        assert direct.point_value[0, 0, k] == detail.best_values[k]
    # The secondary index (the worst point's displacement) at the same per-point angles.
    per_angle = {
        g: evaluate_placements(
            study.robot, case.path.turning_points, np.array([[row.x, row.y, row.z]]),
            np.radians([row.angle_deg]), branch=study.branch, per_point=True,
            index="displacement", rotation=tool_rotation(np.radians(g)),
        ).point_value[0, 0]
        for g in set(angles.tolist())
    }  # fmt: skip
    worst = max(per_angle[g][k] for k, g in enumerate(angles))
    assert worst == row["displacement_mm_per_N"]


def test_study_file_tool_axis_table() -> None:
    text = paper_study().text
    study = parse_study(
        text + '\n[tool_axis]\nmode = "point"\nrange = [-45, 45]\nstep = 15\nmax_change = 15\n',
        source="s.toml", base=None,
    )  # fmt: skip
    assert study.tool_axis == ToolAxis("point", -45.0, 45.0, 15.0, 15.0)
    assert study.n_evaluations == (45 * 6 * 48 + 6 * 5800) * 7
    for extra, message in [
        ('mode = "always"', "s.toml: tool_axis.mode: expected one of none, placement, point, "
                            "got 'always'"),
        ("range = [90, -90]", "s.toml: tool_axis.range: expected [lower, upper] with lower <= "
                              "upper <= lower + 360, got [90, -90]"),
        ("step = 0", "s.toml: tool_axis.step: expected a positive number, got 0"),
        ("spin = 1", "s.toml: tool_axis.spin: unknown key; expected one of max_change, mode, "
                     "range, step"),
    ]:  # fmt: skip
        with pytest.raises(InputError, match=re.escape(message)) as exc:
            parse_study(text + f"\n[tool_axis]\n{extra}\n", source="s.toml", base=None)
        assert str(exc.value).startswith(message), str(exc.value)


@pytest.mark.parametrize("aggregate", ["sum", "mean", "min", "max"])
def test_fold_points_folds_as_the_engine(aggregate: str) -> None:
    """Per-point results folded in NumPy equal the compiled engine's own fold, failed
    placements included (the grid reaches beyond the arm)."""
    study = paper_study()
    case = study.cases[0]
    positions = np.array([[0.0, 1500.0, 900.0], [0.0, 2600.0, 900.0], [300.0, 1300.0, 1300.0]])
    res = evaluate_placements(
        study.robot, case.path.turning_points, positions, np.radians([0.0, 90.0]),
        branch=study.branch, aggregate=aggregate, per_point=True,
    )  # fmt: skip
    folded = fold_points(res.point_value, res.point_status, aggregate, True)
    assert (res.n_failed > 0).any() and (res.n_failed == 0).any()
    for name in ("value", "worst"):
        np.testing.assert_allclose(folded[name], getattr(res, name), rtol=1e-12)
    for name in ("status", "n_failed", "first_failed"):
        np.testing.assert_array_equal(folded[name], getattr(res, name))
