"""The figures README.md quotes for the paper's reproduction, recomputed from the built-in study.

The numbers are read from the README itself, so the two cannot drift apart. Each figure is
asserted to the precision the README prints it with (half a unit of its last digit).
"""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from stiffmap.optimise import optimise_study
from stiffmap.study import paper_study, run_study

README = (Path(__file__).parents[2] / "README.md").read_text(encoding="utf-8")


def quoted(pattern: str) -> tuple[str, ...]:
    """The groups of the one README passage that matches ``pattern`` (line breaks in the
    README count as spaces)."""
    found = re.findall(pattern, " ".join(README.split()))
    assert len(found) == 1, (pattern, found)
    return found[0] if isinstance(found[0], tuple) else (found[0],)


def half_unit(text: str) -> float:
    """Half a unit of the last digit of a printed number: '0.14' -> 0.005, '34' -> 0.5."""
    decimals = len(text.split(".")[1]) if "." in text else 0
    return 0.5 * 10.0**-decimals


@pytest.fixture(scope="module")
def table():
    return run_study(paper_study()).table


def spread_percent(values: np.ndarray, axis: int) -> np.ndarray:
    """``(max - min) / min`` along ``axis``, in percent."""
    return (values.max(axis=axis) - values.min(axis=axis)) / values.min(axis=axis) * 100.0


def test_small_path_spread_across_angles(table) -> None:
    median, most, at, p31, pos31 = quoted(
        r"median ([\d.]+) %, at most ([\d.]+) % \(position (\d+)\); ([\d.]+) % at position (\d+)"
    )
    small = table[table["study"] == "paper-small"]
    wide = small.pivot(index="position", columns="angle_deg", values="value")
    assert wide.shape == (45, 6)
    across = spread_percent(wide.to_numpy(), axis=1)
    assert abs(np.median(across) - float(median)) <= half_unit(median)
    assert abs(across.max() - float(most)) <= half_unit(most)
    assert wide.index[int(np.argmax(across))] == int(at)
    assert abs(across[list(wide.index).index(int(pos31))] - float(p31)) <= half_unit(p31)


def test_small_path_spread_across_positions(table) -> None:
    low, high = quoted(r"(\d+)–(\d+) % within each angle group")
    small = table[table["study"] == "paper-small"]
    wide = small.pivot(index="position", columns="angle_deg", values="value")
    across = spread_percent(wide.to_numpy(), axis=0)  # one per angle
    assert abs(across.min() - float(low)) <= half_unit(low)
    assert abs(across.max() - float(high)) <= half_unit(high)


def test_large_path_spread_and_best_angles(table) -> None:
    spread, first, second = quoted(r"\| ([\d.]+) %, best at (\d+)° and (\d+)°")
    large = table[table["study"] == "paper-large"].sort_values("angle_deg")
    values = large["value"].to_numpy()
    assert len(values) == 6
    assert abs(spread_percent(values, axis=0) - float(spread)) <= half_unit(spread)
    # E: larger is stiffer; the two best angles are the ones the README names.
    best_two = set(large["angle_deg"].to_numpy()[np.argsort(values)[-2:]])
    assert best_two == {float(first), float(second)}


def test_optimum_gain_over_the_best_cube() -> None:
    (gain,) = quoted(r"the optimum E is about (\d+) % above the best cube's")
    study = paper_study()
    study = replace(study, cases=study.cases[:1])  # the small study, default optimiser
    result = run_study(study)
    (opt,) = optimise_study(study, result)
    best_cube = result.table["value"].max()
    assert opt.grid_best.value == best_cube
    assert opt.optimum.feasible
    relative = (opt.optimum.value - best_cube) / best_cube * 100.0
    assert abs(relative - float(gain)) <= half_unit(gain)
