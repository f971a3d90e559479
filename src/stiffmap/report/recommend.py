"""The decision a study supports, in words: where the part goes, by which index, how much
better than the median and the worst placement, and — after ``stiffmap optimise`` — the optimum
first.

Everything here reads the results (:class:`~stiffmap.study.results.StudyResult`: its table,
the per-point details of the best placement, the optima); a percentage of two of its numbers
is the only arithmetic. ``report.html`` shows the sentences at its top and the command's
summary prints them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from stiffmap.paths.placement import place_points
from stiffmap.report.tables import plural, quantity, sig

if TYPE_CHECKING:
    import pandas as pd

    from stiffmap.model.robot import Robot
    from stiffmap.optimise import Optimum
    from stiffmap.study import Case, StudyResult

__all__ = ["Recommendation", "placeholder_warning", "recommendations", "summary_lines"]

PERCENT_DIGITS = 3
"""Significant digits of a percentage in the sentences."""


@dataclass(frozen=True)
class Recommendation:
    """What to do with one study (case) of a result: its name and one to three sentences,
    plain text (the optimum's first, when optimised)."""

    study: str
    sentences: tuple[str, ...]

    @property
    def text(self) -> str:
        """The sentences as one paragraph."""
        return " ".join(self.sentences)


def _num(value: float, decimals: int) -> str:
    """``value`` rounded to ``decimals`` places, trailing zeros dropped: ``-27.37``, ``900``."""
    text = f"{value:.{decimals}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _where(x: float, y: float, z: float) -> str:
    return f"({_num(x, 1)}, {_num(y, 1)}, {_num(z, 1)}) mm"


def _percent(best: float, other: float) -> float:
    """How far ``best`` is from ``other``, in percent of ``other`` (never negative for the
    best of a study)."""
    return abs(best - other) / abs(other) * 100.0


def _share(best: float, other: float, larger_is_better: bool, what: str) -> str:
    side = "above" if larger_is_better else "below"
    return f"{sig(_percent(best, other), PERCENT_DIGITS)} % {side} {what} ({sig(other)})"


def placeholder_warning(robot: Robot) -> str | None:
    """The warning that goes beside the recommendation when the robot's joint stiffness is a
    placeholder (``None`` when it is not)."""
    if not robot.stiffness_is_placeholder:
        return None
    return (
        f"{robot.name}: the joint stiffness is a placeholder ({robot.stiffness_source}). The "
        "ranking of placements and the percentages hold as long as the real joint "
        "stiffnesses keep the placeholder's proportions; the absolute values, and the mm of "
        "deflection, do not (they scale with the real stiffness)."
    )


def recommendations(result: StudyResult) -> list[Recommendation]:
    """One :class:`Recommendation` per study (case) of ``result``, for its main robot."""
    best = result.best()
    out = []
    for case in result.study.cases:
        rows = result.table[result.table["study"] == case.name]
        row = best[best["study"] == case.name]
        optimum = next(
            (
                o
                for o in result.optima
                if o.case == case.name and o.robot == result.study.robot.name
            ),
            None,
        )
        sentences = [] if optimum is None else [_optimum_sentence(result, case, optimum)]
        if row.empty:
            counts = rows["status"].value_counts()
            sentences.append(
                f"{case.name}: no placement of the grid is reachable (all "
                f"{plural(len(rows), 'placement')} fail; most often: {counts.index[0]})."
            )
        else:
            sentences += _grid_sentences(result, case, rows, row.iloc[0], optimum is not None)
        out.append(Recommendation(case.name, tuple(sentences)))
    return out


def _optimum_sentence(result: StudyResult, case: Case, opt: Optimum) -> str:
    study = result.study
    p = opt.optimum
    if not p.feasible:
        return (
            f"{case.name}: the optimiser found no feasible placement within the bounds (the "
            f"least bad has {p.n_failed} of {plural(len(p.tool_angles_deg), 'point')} "
            f"{p.status})."
        )
    tool = (
        f", the tool turned {_num(p.tool_angle_deg, 2)}° about its axis"
        if study.tool_axis.mode == "placement"
        else ""
    )
    text = (
        f"{case.name}: put the part's origin at {_where(p.x, p.y, p.z)} in the robot's base "
        f"frame, turned {_num(p.angle_deg, 2)}° about the vertical{tool} (the optimum found "
        f"by stiffmap optimise): {study.info.label} {quantity(p.value, study.info.unit)}"
    )
    relative = opt.improvement(study.info.larger_is_better)[1]
    if opt.grid_best is not None and np.isfinite(relative):
        word = "better" if relative >= 0 else "worse"
        text += (
            f", {sig(abs(relative) * 100.0, PERCENT_DIGITS)} % {word} than the grid's best "
            f"({sig(opt.grid_best.value)})"
        )
        if not opt.grid_best_in_bounds:
            text += ", which lies outside the optimiser's bounds"
    return text + "."


def _grid_sentences(
    result: StudyResult, case: Case, rows: pd.DataFrame, best: pd.Series, optimised: bool
) -> list[str]:
    study = result.study
    info = study.info
    ok = rows[rows["reachable"]]
    values = ok["value"].to_numpy(dtype=float)
    worst = float(values.min() if info.larger_is_better else values.max())
    median = float(np.median(values))
    tool = ""
    if "tool_angle_deg" in rows.columns:
        tool = f", the tool turned {_num(best['tool_angle_deg'], 2)}° about its axis"
    where = (
        f"position {best['position']} of {len(case.positions)}, at "
        f"{_where(best['x'], best['y'], best['z'])}, turned {_num(best['angle_deg'], 2)}°{tool}"
    )
    head = (
        f"On the grid, the best placement is {where}"
        if optimised
        else f"{case.name}: put the part's origin at {_where(best['x'], best['y'], best['z'])} "
        f"in the robot's base frame, turned {_num(best['angle_deg'], 2)}° about the "
        f"vertical{tool} (position {best['position']} of {len(case.positions)})"
    )
    first = (
        f"{head}: by {info.label}, {study.aggregate} over "
        f"{plural(case.path.n_turning, 'turning point')}, it scores "
        f"{quantity(best['value'], info.unit)}, "
        f"{_share(best['value'], median, info.larger_is_better, 'the median placement')} "
        f"and {_share(best['value'], worst, info.larger_is_better, 'the worst')}; "
        f"{len(ok):,} of {plural(len(rows), 'placement')} {'is' if len(ok) == 1 else 'are'} "
        "reachable."
    )
    if study.tool_axis.mode == "point":
        first = first[:-1] + " (the tool angle changes along the path: see the points file)."
    sentences = [first]
    detail = result.details.get(case.name)
    d = None if detail is None else detail.best_deflection
    if d is not None and np.isfinite(d).any():
        k = int(np.nanargmax(d))
        point = place_points(
            case.path.turning_points[k : k + 1],
            np.array([best["x"], best["y"], best["z"]], dtype=float),
            np.radians(float(best["angle_deg"])),
        )[0]
        sentences.append(
            f"Under the load, the predicted TCP deflection at this placement is at most "
            f"{sig(d[k])} mm, at turning point {k + 1:,} of {case.path.n_turning:,} "
            f"({_where(*point)} in the base frame)."
        )
    return sentences


def summary_lines(result: StudyResult) -> list[str]:
    """The recommendations and the placeholder warning as lines for the command's summary."""
    lines = ["recommendation:"]
    lines += [f"  {r.text}" for r in recommendations(result)]
    warning = placeholder_warning(result.study.robot)
    if warning is not None:
        lines.append(f"  note: {warning}")
    return lines
