"""The optimiser's seed: two runs with the same ``[optimise] seed`` find the same optimum."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from stiffmap.optimise import optimise_study
from stiffmap.study import load_study, run_study

from conftest import zigzag_study

HEAD = (
    '[robot]\npreset = "nachi-sc300f-02"\n[optimise]\nmethod = "differential_evolution"\n'
    "maxiter = 4\npopsize = 6\nseed = {seed}\n"
)


def optimum(tmp_path: Path, seed: int):
    path = tmp_path / f"seed{seed}.toml"
    path.write_text(zigzag_study(head=HEAD.format(seed=seed)))
    study = load_study(path)
    assert study.optimiser.seed == seed
    (opt,) = optimise_study(study, run_study(study))
    return opt


def test_same_seed_same_optimum(tmp_path: Path) -> None:
    first, again = optimum(tmp_path, 7), optimum(tmp_path, 7)
    a, b = first.optimum, again.optimum
    assert (a.x, a.y, a.z, a.angle_deg, a.value) == (b.x, b.y, b.z, b.angle_deg, b.value)
    np.testing.assert_array_equal(first.history, again.history)
    other = optimum(tmp_path, 8)
    # A different seed searches differently: another optimum or another path to it.
    o = other.optimum
    assert (o.x, o.y, o.z, o.angle_deg) != (a.x, a.y, a.z, a.angle_deg) or not np.array_equal(
        other.history, first.history
    )


def test_the_local_search_does_not_depend_on_the_seed(tmp_path: Path) -> None:
    # The default method is deterministic: seeds 7 and 8 give the same optimum and history.
    runs = []
    for seed in (7, 8):
        path = tmp_path / f"local{seed}.toml"
        head = f'[robot]\npreset = "nachi-sc300f-02"\n[optimise]\nmaxiter = 4\nseed = {seed}\n'
        path.write_text(zigzag_study(head=head))
        study = load_study(path)
        assert study.optimiser.method == "local"
        (opt,) = optimise_study(study, run_study(study))
        runs.append(opt)
    a, b = runs[0].optimum, runs[1].optimum
    assert (a.x, a.y, a.z, a.angle_deg, a.value) == (b.x, b.y, b.z, b.angle_deg, b.value)
    np.testing.assert_array_equal(runs[0].history, runs[1].history)
