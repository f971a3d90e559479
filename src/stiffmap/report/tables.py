"""Text tables: ``results.csv`` and the paper's Table 2 layout in Markdown."""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from stiffmap.paths.placement import place_points
from stiffmap.status import status_labels

if TYPE_CHECKING:
    from stiffmap.study import Case, StudyResult

__all__ = [
    "comparison_markdown",
    "paper_table",
    "paper_table_markdown",
    "path_points_csv",
    "path_points_csv_chunks",
    "results_csv",
]

MAX_MARKDOWN_POSITIONS = 1000
"""``table.md`` lists at most this many positions per study (``results.csv`` has them all)."""
POINTS_CSV_ROWS = 100_000
"""Rows of ``points-STUDY.csv`` formatted at a time: memory stays bounded on long paths."""


def results_csv(table: pd.DataFrame) -> str:
    """The results table as CSV text; floats in full precision, so reruns are byte-identical."""
    return table.to_csv(index=False, lineterminator="\n", na_rep="")


def paper_table(table: pd.DataFrame, study: str) -> pd.DataFrame:
    """One study in the paper's Table 2 layout: positions as rows, a Value/Rank pair per angle.

    Unreachable placements show their status instead of a value.
    """
    rows = table[table["study"] == study]
    shown = rows.assign(
        Value=[
            f"{v:.1f}" if ok else status
            for v, ok, status in zip(rows["value"], rows["reachable"], rows["status"], strict=True)
        ],
        Rank=[str(r) if r is not pd.NA else "" for r in rows["rank"]],
    )
    wide = shown.pivot(index="position", columns="angle_deg", values=["Value", "Rank"])
    wide = wide.swaplevel(0, 1, axis=1).sort_index(axis=1, level=0, sort_remaining=False)
    angles = list(dict.fromkeys(rows["angle_deg"]))
    return wide.reindex(columns=pd.MultiIndex.from_product([angles, ["Value", "Rank"]]))


def paper_table_markdown(result: StudyResult) -> str:
    """``table.md``: every study of the result in the paper's Table 2 layout."""
    info = result.study.info
    lines = [
        "# Trajectory stiffness evaluation values",
        "",
        f"Index: {info.label} [{info.unit}], {result.study.aggregate} over the turning points; "
        f"{'larger' if info.larger_is_better else 'smaller'} is stiffer. "
        "Rank 0 is the lowest value within each angle group.",
        "",
    ]
    for case in result.study.cases:
        wide = paper_table(result.table, case.name)
        angles = list(dict.fromkeys(c[0] for c in wide.columns))
        header = ["Position"] + [f"{_fmt(a)}° {k}" for a in angles for k in ("Value", "Rank")]
        lines += [f"## {case.name} ({case.path.n_turning} turning points)", ""]
        if len(wide) > MAX_MARKDOWN_POSITIONS:
            lines += [f"The first {MAX_MARKDOWN_POSITIONS} of {len(wide)} positions; "
                      "results.csv has them all.", ""]  # fmt: skip
            wide = wide.iloc[:MAX_MARKDOWN_POSITIONS]
        lines.append("| " + " | ".join(header) + " |")
        lines.append("|" + "|".join(["---:"] * len(header)) + "|")
        for position, row in wide.iterrows():
            lines.append("| " + " | ".join([str(position), *map(str, row.tolist())]) + " |")
        lines.append("")
    return "\n".join(lines)


def _fmt(angle: float) -> str:
    return f"{angle:g}"


def comparison_markdown(result: StudyResult) -> str:
    """``comparison.md``: the best placement of each study per robot."""
    info = result.study.info
    table = result.comparison()
    lines = [
        "# Robot comparison",
        "",
        f"Index: {info.label} [{info.unit}], {result.study.aggregate} over the turning points; "
        f"{'larger' if info.larger_is_better else 'smaller'} is stiffer. `relative` compares "
        "each robot's best placement with the best robot's (1 is the best).",
        "",
        "| study | robot | position | x | y | z | angle | value | relative | reachable |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for _, r in table.iterrows():
        if pd.isna(r["value"]):
            cells = ["", "", "", "", "", "unreachable", ""]
        else:
            cells = [
                f"{int(r['position'])}",
                *(f"{r[k]:g}" for k in ("x", "y", "z")),
                f"{r['angle_deg']:g}°",
                f"{r['value']:.6g}",
                f"{r['relative']:.3f}",
            ]
        cells = [r["study"], r["robot"], *cells, f"{r['reachable_share']:.0%}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def path_points_csv(result: StudyResult, case: Case) -> str:
    """Per turning point of the best placement: base-frame position, the tool angle chosen
    there, the value and status, and the TCP deflection when the study has a load."""
    return b"".join(path_points_csv_chunks(result, case)).decode()


def path_points_csv_chunks(result: StudyResult, case: Case) -> Iterator[bytes]:
    """:func:`path_points_csv` as UTF-8 pieces of :data:`POINTS_CSV_ROWS` rows (the header
    first), so that a path of millions of turning points is written in bounded memory."""
    detail = result.details[case.name]
    row = result.table.loc[detail.best_row]
    position = np.array([row["x"], row["y"], row["z"]])
    angle = np.radians(row["angle_deg"])
    for lo in range(0, case.path.n_turning, POINTS_CSV_ROWS):
        part = slice(lo, lo + POINTS_CSV_ROWS)
        xyz = place_points(case.path.turning_points[part], position, angle)
        frame = pd.DataFrame(
            {
                "point": np.arange(lo + 1, lo + len(xyz) + 1),
                "x": xyz[:, 0],
                "y": xyz[:, 1],
                "z": xyz[:, 2],
                "tool_angle_deg": detail.best_tool_angles[part],
                "value": detail.best_values[part],
                "status": status_labels(detail.best_status[part]),
            }
        )
        if detail.best_deflection is not None:
            frame["deflection_mm"] = detail.best_deflection[part]
        text = frame.to_csv(index=False, header=lo == 0, lineterminator="\n", na_rep="")
        yield text.encode()
