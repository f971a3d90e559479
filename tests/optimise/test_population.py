"""The population-at-once search: a generation's costs and violations equal one-placement
evaluations (the early screening rejects only infeasible placements), the screen's points,
and the same seed giving the same search."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from stiffmap.engine.evaluate import evaluate_placements
from stiffmap.optimise import SCREEN_POINTS, _costs, _screen, evaluate_placement, optimise_study
from stiffmap.study import OptimiserSettings, paper_study, run_study
from stiffmap.study.run import engine_options


def _generation(n: int, seed: int) -> np.ndarray:
    """Placements (x, y, z mm, angle deg) inside and beyond the Nachi's reach."""
    rng = np.random.default_rng(seed)
    return np.c_[
        rng.uniform(-900, 900, n),
        rng.uniform(1000, 2600, n),
        rng.uniform(300, 1700, n),
        rng.uniform(-180, 180, n),
    ]


def test_generation_costs_equal_one_placement_evaluations() -> None:
    study = paper_study()
    for case in study.cases:
        X = _generation(40, seed=11)
        got = _costs(study, case, X, larger=True)
        kinds = set()
        for x, (cost, violation) in zip(X, got, strict=True):
            one = evaluate_placement(study, case, x[:3], x[3])
            if one.feasible:
                assert violation == 0.0 and cost == -one.value
                kinds.add("feasible")
            else:
                # Rejected on the screen (failures scaled to the path) or evaluated whole.
                assert violation > 0.0 and np.isnan(cost)
                kinds.add("infeasible")
        assert kinds == {"feasible", "infeasible"}


def test_violation_of_placements_evaluated_whole_is_the_failed_count() -> None:
    study = paper_study()
    case = study.cases[1]  # 5848 points: screened on 8, then evaluated whole
    X = _generation(60, seed=12)
    got = _costs(study, case, X, larger=True)
    screen = case.path.turning_points[_screen(study, case.path.n_turning)]
    whole = 0
    for x, (_, violation) in zip(X, got, strict=True):
        one = evaluate_placement(study, case, x[:3], x[3])
        fails_screen = _fails(study, screen, x)
        if not fails_screen:
            assert violation == one.n_failed
            whole += one.n_failed > 0
        else:
            assert one.n_failed > 0  # a point of the screen failed: the whole path fails
    assert whole > 0  # some passed the screen and failed elsewhere


def _fails(study, screen, x) -> bool:
    """Some point of ``screen`` fails, evaluated as a path of its own."""
    options = engine_options(study, study.index, study.aggregate)
    res = evaluate_placements(study.robot, screen, x[None, :3], np.radians(x[3:4]), **options)
    return bool(res.n_failed[0, 0] > 0)


def test_screen_points() -> None:
    study = paper_study()
    spread = _screen(study, 48)
    assert len(spread) == SCREEN_POINTS and spread[0] == 0 and spread[-1] == 47
    assert np.all(np.diff(spread) > 0)
    assert np.array_equal(_screen(study, 5), np.arange(5))
    # Without the shortcut a point's status depends on the ones before: the path's first points.
    free = replace(study, branch=None)
    assert np.array_equal(_screen(free, 48), np.arange(SCREEN_POINTS))


def test_same_seed_same_search_other_seed_other_search() -> None:
    study = paper_study()
    de = OptimiserSettings(maxiter=6, method="differential_evolution")
    study = replace(study, cases=study.cases[:1], optimiser=de)
    result = run_study(study)
    (a,) = optimise_study(study, result)
    (b,) = optimise_study(study, result)
    assert a.optimum == b.optimum and np.array_equal(a.history, b.history)
    assert a.evaluations == b.evaluations and a.generations == b.generations
    other = replace(study, optimiser=replace(de, seed=1))
    (c,) = optimise_study(other, run_study(other))  # the search reads the result's study
    assert (c.optimum.x, c.optimum.y, c.optimum.z) != (a.optimum.x, a.optimum.y, a.optimum.z)
    for opt in (a, c):
        assert opt.optimum.feasible and opt.optimum.value >= opt.grid_best.value
