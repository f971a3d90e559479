"""Robot comparison: ``robots = [...]`` runs the same study over several robots; the
comparison table agrees with single-robot runs."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from stiffmap.errors import InputError
from stiffmap.report import save_study, tables
from stiffmap.study import parse_study, run_study

from conftest import zigzag_study

BODY = zigzag_study(
    "small", x=(-200.0, 200.0), y=(900.0, 1300.0), z=(0.0, 400.0), cube=200.0,
    head='[evaluation]\nindex = "displacement"\naggregate = "max"\n',
)  # fmt: skip
ROBOTS = 'robots = ["nachi-sc300f-02", { preset = "abb-irb2400", branch = "front-up" }]\n'


@pytest.fixture(scope="module")
def compared():
    return run_study(parse_study(ROBOTS + BODY, source="c.toml", base=None))


def test_comparison_agrees_with_single_robot_runs(compared) -> None:
    assert [r.study.robot.name for r in compared.all] == ["nachi-sc300f-02", "abb-irb2400"]
    table = compared.comparison()
    for name, res in zip(["nachi-sc300f-02", "abb-irb2400"], compared.all, strict=True):
        single = run_study(
            parse_study(f'[robot]\npreset = "{name}"\n' + BODY, source="s", base=None)
        )
        pd.testing.assert_frame_equal(res.table, single.table)
        row = table[table["robot"] == name].iloc[0]
        best = single.best().iloc[0]
        assert row["value"] == best["value"] and row["position"] == best["position"]
        assert row["reachable_share"] == single.table["reachable"].mean()
        assert tables.results_csv(res.table) == tables.results_csv(single.table)
    # Smaller is stiffer here: relative = best robot's value / this robot's, 1 for the best.
    best_value = table["value"].min()
    np.testing.assert_allclose(table["relative"], best_value / table["value"])
    assert table["relative"].max() == 1.0


def test_comparison_outputs(compared, tmp_path: Path) -> None:
    written = {p.name for p in save_study(compared, tmp_path / "out")}
    assert {
        "comparison.csv",
        "comparison.md",
        "comparison.png",
        "results-abb-irb2400.csv",
    } <= written
    md = (tmp_path / "out" / "comparison.md").read_text()
    assert "| small | abb-irb2400 |" in md and "| small | nachi-sc300f-02 |" in md
    html = (tmp_path / "out" / "report.html").read_text()
    assert "Robot comparison" in html


@pytest.mark.parametrize(
    ("head", "message"),
    [
        ("robots = []\n",
         "c.toml: robots: expected a non-empty list of preset names or robot tables"),
        ('robots = ["nachi-sc300f-02"]\n[robot]\npreset = "abb-irb2400"\n',
         "c.toml: robot: expected exactly one of a [robot] table or a 'robots' list"),
        ('robots = ["abb-irb2400", "abb-irb2400"]\n',
         "c.toml: robots: robot names must be unique, got ['abb-irb2400', 'abb-irb2400']"),
        ('robots = ["no-such-robot"]\n',
         "c.toml: robots[0].preset: unknown preset 'no-such-robot'"),
        ("robots = [3]\n", "c.toml: robots[0]: expected a preset name or a robot table, got a "
                           "number (3)"),
    ],
)  # fmt: skip
def test_bad_robot_lists(head: str, message: str) -> None:
    with pytest.raises(InputError, match=re.escape(message)) as exc:
        parse_study(head + BODY, source="c.toml", base=None)
    assert str(exc.value) == message


def test_optimise_every_robot_of_a_comparison(compared) -> None:
    from dataclasses import replace

    from stiffmap.optimise import optimise_study
    from stiffmap.study import OptimiserSettings

    study = replace(compared.study, optimiser=OptimiserSettings(maxiter=5, popsize=6))
    result = replace(compared, study=study)
    labels: set[str] = set()
    optima = optimise_study(study, result, on_generation=lambda name, g, v: labels.add(name))
    assert [o.robot for o in optima] == ["nachi-sc300f-02", "abb-irb2400"]
    assert labels == {"small (nachi-sc300f-02)", "small (abb-irb2400)"}
    for opt, res in zip(optima, result.all, strict=True):
        # Each robot is seeded with its own grid's best; smaller is stiffer here.
        assert opt.grid_best.value == res.best().iloc[0]["value"]
        assert opt.optimum.feasible and opt.optimum.value <= opt.grid_best.value
