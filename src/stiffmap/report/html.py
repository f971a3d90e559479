"""``report.html``: one self-contained page (plotly.js inlined, no network) with the 3-D map,
the orientation chart, the Table-2 layout and the study's settings."""

from __future__ import annotations

import html
from typing import TYPE_CHECKING

import numpy as np
import plotly.graph_objects as go
from plotly.offline import get_plotlyjs

from stiffmap.paths.frames import CONVENTION, placement_frame
from stiffmap.report.figures import MAX_POINTS_DRAWN, along_path, every_kth, position_spacing
from stiffmap.report.files import slug
from stiffmap.report.tables import paper_table
from stiffmap.version import __version__

if TYPE_CHECKING:
    from collections.abc import Sequence

    import pandas as pd

    from stiffmap.study import Case, StudyResult

__all__ = [
    "comparison_figure",
    "cube_map_figure",
    "deflection_figure",
    "orientation_figure",
    "report_html",
]

# Corner offsets and the 12 triangles of a unit cube, for Mesh3d.
_CORNERS = (
    np.array(
        [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]],
        dtype=float,
    )
    - 0.5
)
_FACES = np.array(
    [
        [0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
        [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7],
    ]
)  # fmt: skip
MAX_MESH_CUBES = 5000
"""Above this many positions per angle the map draws markers instead of cubes."""
MAX_TABLE_POSITIONS = 100
"""Above this many positions the page shows the best placements instead of the full table."""
MAX_EMBEDDED_CHARS = 100_000
"""Longest study file text shown whole in the page; a longer one is cut, and the page says so."""


def _cube_mesh(centres: np.ndarray, edge: float) -> tuple[np.ndarray, np.ndarray]:
    verts = (centres[:, None, :] + edge * _CORNERS[None]).reshape(-1, 3)
    faces = (_FACES[None] + 8 * np.arange(len(centres))[:, None, None]).reshape(-1, 3)
    return verts, faces


def cube_map_figure(result: StudyResult, case: Case, rows: pd.DataFrame) -> go.Figure:
    """An interactive 3-D map of one study: a cube per position coloured by normalised value,
    a button per angle; hover shows position, value and rank."""
    edge = 0.9 * (case.cube or position_spacing(case.positions))
    angles = list(dict.fromkeys(rows["angle_deg"]))
    info = result.study.info
    finite = rows["normalized"].to_numpy(dtype=float)
    finite = finite[np.isfinite(finite)]
    cmin = float(finite.min()) if finite.size else 0.0
    fig = go.Figure()
    traces_per_angle = []
    for k, angle in enumerate(angles):
        sub, _ = every_kth(rows[rows["angle_deg"] == angle], MAX_POINTS_DRAWN)
        ok = sub["reachable"].to_numpy()
        texts = [
            f"position {p}<br>({x:g}, {y:g}, {z:g}) mm<br>angle {angle:g}°<br>"
            + (f"value {v:.6g}<br>rank {r}<br>normalised {n:.4f}" if good else f"status: {s}")
            for p, x, y, z, v, r, n, s, good in zip(
                sub["position"], sub["x"], sub["y"], sub["z"], sub["value"], sub["rank"],
                sub["normalized"], sub["status"], ok, strict=True,
            )
        ]  # fmt: skip
        centres = sub[["x", "y", "z"]].to_numpy()
        n_traces = 0
        for mask, reachable in ((ok, True), (~ok, False)):
            if not mask.any():
                continue
            sel = np.flatnonzero(mask)
            if len(sel) <= MAX_MESH_CUBES:
                verts, faces = _cube_mesh(centres[sel], edge)
                colour = np.repeat(sub["normalized"].to_numpy()[sel], 8)
                trace = go.Mesh3d(
                    x=verts[:, 0], y=verts[:, 1], z=verts[:, 2],
                    i=faces[:, 0], j=faces[:, 1], k=faces[:, 2],
                    hovertext=np.repeat(np.array(texts, dtype=object)[sel], 8),
                    hoverinfo="text", flatshading=True, visible=k == 0,
                    name=f"{angle:g}°" + ("" if reachable else " not reachable"),
                )  # fmt: skip
                if reachable:
                    trace.update(intensity=colour, colorscale="Viridis", cmin=cmin, cmax=1.0,
                                 colorbar={"title": "normalised"})  # fmt: skip
                else:
                    trace.update(color="lightgrey", opacity=0.35)
            else:
                trace = go.Scatter3d(
                    x=centres[sel, 0], y=centres[sel, 1], z=centres[sel, 2], mode="markers",
                    marker={"size": 3, "color": sub["normalized"].to_numpy()[sel] if reachable
                            else "lightgrey", "colorscale": "Viridis", "symbol": "square"},
                    hovertext=np.array(texts, dtype=object)[sel], hoverinfo="text",
                    visible=k == 0,
                )  # fmt: skip
            fig.add_trace(trace)
            n_traces += 1
        traces_per_angle.append(n_traces)
    buttons = []
    offsets = np.cumsum([0, *traces_per_angle])
    for k, angle in enumerate(angles):
        visible = [False] * int(offsets[-1])
        for t in range(int(offsets[k]), int(offsets[k + 1])):
            visible[t] = True
        buttons.append({"label": f"{angle:g}°", "method": "update", "args": [{"visible": visible}]})
    fig.update_layout(
        title=f"{case.name}: {info.label} (normalised; grey = not reachable)"
        + (f", {MAX_POINTS_DRAWN} of {len(case.positions)} positions shown"
           if len(case.positions) > MAX_POINTS_DRAWN else ""),
        scene={"xaxis_title": "x [mm]", "yaxis_title": "y [mm]", "zaxis_title": "z [mm]",
               "aspectmode": "data"},
        updatemenus=[{"buttons": buttons, "direction": "right", "x": 0.0, "y": 1.0,
                      "xanchor": "left", "yanchor": "bottom", "type": "buttons"}],
        margin={"l": 0, "r": 0, "t": 100, "b": 0}, height=600,
    )  # fmt: skip
    return fig


MAX_LINES = 12
"""Above this many positions the orientation chart shows the spread over positions instead."""


def orientation_figure(result: StudyResult, case: Case, rows: pd.DataFrame) -> go.Figure:
    """Value against rotation angle, one line per position (the paper's Fig. 11); for many
    positions, the largest, median and smallest value over the positions at each angle."""
    info = result.study.info
    fig = go.Figure()
    if len(case.positions) <= MAX_LINES:
        groups = [(f"position {pos}", sub) for pos, sub in rows.groupby("position", sort=False)]
    else:
        by_angle = rows.groupby("angle_deg", sort=False)["value"]
        groups = [
            (f"{name} over {len(case.positions)} positions",
             getattr(by_angle, name)().rename("value").reset_index())
            for name in ("max", "median", "min")
        ]  # fmt: skip
    for label, sub in groups:
        fig.add_trace(
            go.Scatter(
                x=sub["angle_deg"], y=sub["value"], mode="lines+markers", name=label,
                hovertemplate="%{x}°: %{y:.6g}<extra>" + label + "</extra>",
            )
        )  # fmt: skip
    fig.update_layout(
        title=f"{case.name}: value by orientation",
        xaxis_title="rotation about the vertical axis [deg]",
        yaxis_title=f"{info.label} [{info.unit}]",
        height=420,
    )  # fmt: skip
    return fig


def report_html(result: StudyResult, extra: Sequence[str] = ()) -> str:
    """The whole report page as a string; ``extra`` HTML sections go before the settings."""
    study = result.study
    info = study.info
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        f"<title>stiffmap report: {html.escape(', '.join(c.name for c in study.cases))}</title>",
        "<style>body{font-family:sans-serif;margin:1.5em;max-width:1200px}"
        "table{border-collapse:collapse;font-size:12px}td,th{border:1px solid #ccc;"
        "padding:2px 6px;text-align:right}pre{background:#f6f6f6;padding:1em;overflow:auto}"
        ".warn{background:#fff4d6;padding:.6em;border-left:4px solid #e0a800}</style>",
        f"<script>{get_plotlyjs()}</script></head><body>",
        "<h1>Trajectory stiffness map</h1>",
        f"<p>Robot <b>{html.escape(study.robot.name)}</b>: {html.escape(study.robot.description)}."
        f" Index: <b>{html.escape(info.label)}</b> [{html.escape(info.unit)}], "
        f"{study.aggregate} over the turning points; "
        f"{'larger' if info.larger_is_better else 'smaller'} is stiffer. "
        f"IK branch: {html.escape(str(study.branch))}. Evaluated in {result.seconds:.2f} s.</p>",
    ]
    if study.robot.notes:
        parts.append(f"<p class='warn'><b>Placeholders:</b> {html.escape(study.robot.notes)}</p>")
    parts.append("<h2>Best placement of each study</h2>")
    parts.append(result.best().to_html(index=False, na_rep="", float_format=lambda v: f"{v:.6g}"))
    for case in study.cases:
        rows = result.table[result.table["study"] == case.name]
        parts.append(f"<h2>{html.escape(case.name)}</h2>")
        parts.append(
            f"<p>{case.path.n_turning} turning points, {len(case.positions)} positions × "
            f"{len(case.angles_deg)} angles; path from {html.escape(case.path.source)}.</p>"
        )
        for line in result.warnings(case):
            parts.append(f"<p class='warn'><b>Warning:</b> {html.escape(line)}.</p>")
        if len(case.positions) > 1:
            parts.append(_div(cube_map_figure(result, case, rows)))
        parts.append(_div(orientation_figure(result, case, rows)))
        if len(case.positions) <= MAX_TABLE_POSITIONS:
            parts.append(paper_table(result.table, case.name).to_html(na_rep=""))
        else:
            order = not info.larger_is_better
            top = rows.sort_values("value", ascending=order).head(MAX_TABLE_POSITIONS)
            parts.append(f"<p>The {MAX_TABLE_POSITIONS} best of {len(rows)} placements "
                         "(results.csv has them all):</p>")  # fmt: skip
            parts.append(top.to_html(index=False, na_rep="", float_format=lambda v: f"{v:.6g}"))
        detail = result.details.get(case.name)
        if detail is not None and detail.best_deflection is not None:
            parts.append(_div(deflection_figure(result, case)))
            parts.append(f"<p>Deflection with the joint stiffness of "
                         f"{html.escape(study.robot.stiffness_source or 'unstated origin')}"
                         ".</p>")  # fmt: skip
        if detail is not None and study.tool_axis.mode != "none":
            angles = detail.best_tool_angles
            parts.append(
                f"<p>Tool angle about the tool axis at the best placement: "
                f"{angles.min():g}° … {angles.max():g}° (mode {study.tool_axis.mode!r}; "
                f"points-{html.escape(slug(case.name))}.csv lists it per point).</p>"
            )
    if result.others:
        parts.append("<h2>Robot comparison</h2>")
        parts.append(
            result.comparison().to_html(index=False, na_rep="", float_format=lambda v: f"{v:.6g}")
        )
        parts.append(_div(comparison_figure(result)))
        for other in result.others:
            if other.study.robot.notes:
                parts.append(
                    f"<p class='warn'><b>{html.escape(other.study.robot.name)}, placeholders:"
                    f"</b> {html.escape(other.study.robot.notes)}</p>"
                )
    if result.optima:
        parts += _optimisation_section(result)
    parts += list(extra)
    parts += [
        "<h2>Settings</h2>",
        f"<p>Study source: {html.escape(study.source)}. Robot source: "
        f"{html.escape(study.robot.source)}</p>",
        *_study_text(study.text),
        f"<p>stiffmap {html.escape(__version__)}</p>",
        "</body></html>",
    ]
    return "\n".join(parts)


def _study_text(text: str) -> list[str]:
    """The study file's text as ``<pre>`` (cut at :data:`MAX_EMBEDDED_CHARS`, with a note)."""
    if len(text) <= MAX_EMBEDDED_CHARS:
        return [f"<pre>{html.escape(text)}</pre>"]
    return [
        f"<p class='warn'>The study file has {len(text):,} characters; the first "
        f"{MAX_EMBEDDED_CHARS:,} are shown.</p>",
        f"<pre>{html.escape(text[:MAX_EMBEDDED_CHARS])}</pre>",
    ]


def deflection_figure(result: StudyResult, case: Case) -> go.Figure:
    """The TCP deflection along the path at the best placement, the worst point marked."""
    detail = result.details[case.name]
    d = detail.best_deflection
    n, drawn, step = along_path(d)
    fig = go.Figure(go.Scatter(x=n, y=drawn, mode="lines+markers", name="deflection",
                               marker={"size": 3}))  # fmt: skip
    if np.isfinite(d).any():
        k = int(np.nanargmax(d))
        fig.add_trace(
            go.Scatter(
                x=[k + 1], y=[d[k]], mode="markers+text", name="worst point",
                text=[f"point {k + 1}: {d[k]:.4g} mm"], textposition="top center",
                marker={"size": 12, "symbol": "triangle-down", "color": "black"},
            )
        )  # fmt: skip
    fig.update_layout(
        title=f"{case.name}: TCP deflection under the load at the best placement",
        xaxis_title="turning point (path order)"
        + (f"; one point in {step} drawn" if step > 1 else ""),
        yaxis_title="TCP deflection [mm]",
        height=380,
    )
    return fig


def comparison_figure(result: StudyResult) -> go.Figure:
    """Best value of each study per robot, relative to the best robot."""
    table = result.comparison()
    fig = go.Figure()
    for robot, rows in table.groupby("robot", sort=False):
        fig.add_trace(go.Bar(x=rows["study"], y=rows["relative"], name=str(robot)))
    fig.update_layout(
        barmode="group",
        title="Best placement per robot, relative to the best robot",
        yaxis_title="relative",
        height=380,
    )
    return fig


def _optimisation_section(result: StudyResult) -> list[str]:
    """Convergence, optimum against the grid's best, and the frames to enter."""
    info = result.study.info
    fig = go.Figure()
    rows = []
    several = len({opt.robot for opt in result.optima}) > 1
    for opt in result.optima:
        gen = np.arange(1, len(opt.history) + 1)
        name = f"{opt.case} ({opt.robot})" if several else opt.case
        fig.add_trace(go.Scatter(x=gen, y=opt.history, mode="lines", name=name))
        gain, relative = opt.improvement(info.larger_is_better)
        for label, p in (("optimum", opt.optimum), ("grid's best", opt.grid_best)):
            if p is None:
                continue
            part = placement_frame((p.x, p.y, p.z), p.angle_deg)
            rows.append(
                f"<tr><td>{html.escape(name)}</td><td>{label}</td>"
                f"<td>{p.x:.2f}</td><td>{p.y:.2f}</td><td>{p.z:.2f}</td>"
                f"<td>{p.angle_deg:.3f}</td><td>{p.tool_angle_deg:.3f}</td>"
                f"<td>{p.value:.6g}</td><td>{part.a:.3f}, {part.b:.3f}, {part.c:.3f}</td><td>"
                + ", ".join(f"{q:.6f}" for q in part.quaternion)
                + "</td></tr>"
            )
        rows.append(
            f"<tr><td colspan='10'>{html.escape(name)}: improvement over the grid "
            f"{gain:.6g} ({relative:.2%}), {opt.generations} generations, "
            f"{opt.evaluations} evaluations</td></tr>"
        )
    fig.update_layout(
        title="Placement optimisation: best value per generation",
        xaxis_title="generation",
        yaxis_title=f"{info.label} [{info.unit}]",
        height=380,
    )

    return [
        "<h2>Placement optimisation</h2>",
        "<p>A compass search from the grid's best placements within the bounds; "
        if result.study.optimiser.method == "local"
        else "<p>SciPy's differential evolution within the bounds, seeded with the grid's best; ",
        "placements with a failed point are infeasible. optimum.json has the details.</p>",
        _div(fig),
        "<table><tr><th>study</th><th></th><th>x</th><th>y</th><th>z</th><th>angle °</th>"
        "<th>tool angle °</th><th>value</th><th>A, B, C °</th><th>q1, q2, q3, q4</th></tr>",
        *rows,
        "</table>",
        f"<p>Frames: {html.escape(CONVENTION)}.</p>",
    ]


def _div(fig: go.Figure) -> str:
    return fig.to_html(full_html=False, include_plotlyjs=False, config={"responsive": True})
