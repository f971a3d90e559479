"""Text tables: ``results.csv`` and the paper's Table 2 layout in Markdown; spreadsheet-safe
CSV text (:func:`csv_text`) for every CSV stiffmap writes."""

from __future__ import annotations

import re
from collections.abc import Iterator
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from stiffmap.paths.placement import place_points
from stiffmap.status import status_labels

if TYPE_CHECKING:
    from stiffmap.study import Case, StudyResult

__all__ = [
    "FORMULA_START",
    "comparison_markdown",
    "csv_text",
    "paper_table",
    "paper_table_markdown",
    "path_points_csv",
    "path_points_csv_chunks",
    "results_csv",
    "spreadsheet_text",
]

MAX_MARKDOWN_POSITIONS = 1000
"""``table.md`` lists at most this many positions per study (``results.csv`` has them all)."""
POINTS_CSV_ROWS = 100_000
"""Rows of ``points-STUDY.csv`` formatted at a time: memory stays bounded on long paths."""


FORMULA_START = ("=", "+", "-", "@", "\t", "\r")
"""A text cell starting with one of these is read as a formula by spreadsheets (OWASP,
"CSV Injection"): :func:`spreadsheet_text` escapes it."""
_PLAIN_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


def spreadsheet_text(text: str) -> str:
    """``text`` as a safe CSV cell: prefixed with a single quote when it starts with one of
    :data:`FORMULA_START` (as OWASP's CSV-injection guidance recommends), unless it is a
    plain decimal number such as ``-1.5`` (a spreadsheet reads that as the number)."""
    if text.startswith(FORMULA_START) and not _PLAIN_NUMBER.fullmatch(text):
        return "'" + text
    return text


def csv_text(frame: pd.DataFrame, *, header: bool = True) -> str:
    """``frame`` as CSV text (no index, ``\\n`` line ends, empty cells for missing values,
    floats in full precision) with every text cell through :func:`spreadsheet_text`; number
    columns are written as they are."""
    safe = frame.copy(deep=False)
    for column in frame.columns:
        if not pd.api.types.is_numeric_dtype(frame[column].dtype):
            safe[column] = frame[column].map(_safe_cell)
    return safe.to_csv(index=False, header=header, lineterminator="\n", na_rep="")


def _safe_cell(value: object) -> object:
    return spreadsheet_text(value) if isinstance(value, str) else value


def results_csv(table: pd.DataFrame) -> str:
    """The results table as CSV text (:func:`csv_text`); floats in full precision, so reruns
    are byte-identical."""
    return csv_text(table)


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
        text = csv_text(frame, header=lo == 0)
        yield text.encode()
