"""Outputs of ``stiffmap compensate``: the compensated path, the joint trajectory, the
per-point table, the before/after figure and the report section with the cell scene."""

from __future__ import annotations

import html
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from matplotlib.figure import Figure
from plotly.offline import get_plotlyjs

from stiffmap.compensate import Compensation
from stiffmap.model.robot import Robot
from stiffmap.model.rotations import rotvec_from_matrix
from stiffmap.paths.gcode_rewrite import rewrite_gcode
from stiffmap.paths.partframe import PartExtent
from stiffmap.report.cell import cell_figure
from stiffmap.report.figures import png_bytes
from stiffmap.report.files import slug
from stiffmap.report.meshes import robot_meshes
from stiffmap.report.tables import csv_text
from stiffmap.report.writer import Content, OutputFolder
from stiffmap.status import status_labels

__all__ = [
    "compensated_csv",
    "compensation_chart",
    "compensation_csv",
    "compensation_page",
    "compensation_section",
    "joints_csv",
    "summary",
    "write_compensation",
]


def _norms(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Translation (mm) and rotation (mrad) lengths of ``(N, 6)`` mm/rad vectors."""
    return np.linalg.norm(d[:, :3], axis=1), 1e3 * np.linalg.norm(d[:, 3:], axis=1)


def compensated_csv(comp: Compensation) -> str:
    """``point, x, y, z, i, j, k, status``: the commanded TCP and tool axis, part frame, mm."""
    p, a = comp.in_part(comp.commanded)
    frame = pd.DataFrame({"point": np.arange(1, len(p) + 1)})
    for k, name in enumerate("xyz"):
        frame[name] = p[:, k]
    for k, name in enumerate("ijk"):
        frame[name] = a[:, k]
    frame["status"] = status_labels(comp.status)
    return csv_text(frame)


def joints_csv(comp: Compensation, robot: Robot) -> str:
    """``point, j1_deg … j6_deg, status``: the commanded joints in controller degrees, written
    with every digit (they reproduce the commanded poses through FK to rounding)."""
    ctrl = robot.controller_from_joints(comp.q)
    frame = pd.DataFrame({"point": np.arange(1, len(ctrl) + 1)})
    for j in range(6):
        frame[f"j{j + 1}_deg"] = ctrl[:, j]
    frame["status"] = status_labels(comp.status)
    return csv_text(frame)


def compensation_csv(comp: Compensation) -> str:
    """One row per path point, base frame: nominal pose (position mm, rotation vector rad),
    predicted deflection (mm, mrad), commanded pose, the residual after compensation under the
    joint-spring model and under the first-order model (mm, mrad), status."""
    nominal = comp.nominal
    rv_nom = rotvec_from_matrix(nominal[:, :3, :3])
    rv_cmd = rotvec_from_matrix(comp.commanded[:, :3, :3])
    frame = pd.DataFrame({"point": np.arange(1, len(nominal) + 1)})
    for k, a in enumerate("xyz"):
        frame[f"{a}_mm"] = nominal[:, k, 3]
    for k, a in enumerate("xyz"):
        frame[f"r{a}_rad"] = rv_nom[:, k]
    for prefix, d in (("deflection", comp.deflection), ("residual", comp.residual),
                      ("linear", comp.linear)):  # fmt: skip
        for k, a in enumerate("xyz"):
            frame[f"{prefix}_{a}_mm"] = d[:, k]
        for k, a in enumerate("xyz"):
            frame[f"{prefix}_r{a}_mrad"] = 1e3 * d[:, 3 + k]
        t, r = _norms(d)
        frame[f"{prefix}_mm"] = t
        frame[f"{prefix}_mrad"] = r
    for k, a in enumerate("xyz"):
        frame[f"commanded_{a}_mm"] = comp.commanded[:, k, 3]
    for k, a in enumerate("xyz"):
        frame[f"commanded_r{a}_rad"] = rv_cmd[:, k]
    frame["status"] = status_labels(comp.status)
    return csv_text(frame)


def summary(comp: Compensation) -> dict[str, float | int]:
    """Max and RMS deflection before (mm), max residual after under the joint-spring model
    and under the first-order model (mm), and the number of points not compensable."""
    before, _ = _norms(comp.deflection)
    after, _ = _norms(comp.residual)
    linear, _ = _norms(comp.linear)
    ok = comp.usable
    return {
        "points": len(before),
        "max_before_mm": float(np.max(before[ok])) if ok.any() else np.nan,
        "rms_before_mm": float(np.sqrt(np.mean(before[ok] ** 2))) if ok.any() else np.nan,
        "max_after_mm": float(np.max(after[ok])) if ok.any() else np.nan,
        "max_linear_mm": float(np.max(linear[ok])) if ok.any() else np.nan,
        "not_compensable": int(np.sum(~ok)),
        "iterations": comp.iterations,
    }


def compensation_chart(comp: Compensation, name: str) -> Figure:
    """Deflection along the path before compensation and the model residual after (mm)."""
    before, _ = _norms(comp.deflection)
    after, _ = _norms(comp.residual)
    n = np.arange(1, len(before) + 1)
    fig = Figure(figsize=(8.0, 4.5))
    ax = fig.add_subplot()
    ax.plot(n, before, "-", color="tab:red", label="deflection before (predicted)")
    ax.plot(n, after, "-", color="tab:green", label="residual after (joint-spring model)")
    ax.set_yscale("symlog", linthresh=1e-6)
    ax.set_xlabel("path point")
    ax.set_ylabel("TCP translation error [mm]")
    ax.set_title(f"{name}: deflection before and after compensation")
    ax.legend()
    return fig


def compensation_section(comp: Compensation, robot: Robot, name: str, note: str = "") -> list[str]:
    """The report section: summary, before/after chart and the cell scene (HTML pieces)."""
    s = summary(comp)
    before, _ = _norms(comp.deflection)
    after, _ = _norms(comp.residual)
    n = np.arange(1, len(before) + 1)
    chart = go.Figure([go.Scatter(x=n, y=before, name="deflection before [mm]"),
                       go.Scatter(x=n, y=after, name="residual after [mm]")])  # fmt: skip
    chart.update_layout(title=f"{name}: TCP deflection before and residual after compensation",
                        xaxis_title="path point", yaxis_title="mm", yaxis_type="log",
                        height=380)  # fmt: skip
    path_base = comp.nominal[:, :3, 3]
    meshes, missing = robot_meshes(robot)
    cell = cell_figure(robot, comp.q, path_base, before, comp.placement.T_base_path,
                       title=f"{name}: the cell at the placement", meshes=meshes)  # fmt: skip
    drawn = (f"The robot is drawn from its visual meshes ({sum(len(m.faces) for m in meshes):,} "
             "triangles after decimation)" if meshes else
             "The robot is drawn from its kinematic chain (links as solids)")  # fmt: skip
    if missing:
        shown = "; ".join(missing[:3]) + (f"; and {len(missing) - 3} more" if len(missing) > 3
                                          else "")  # fmt: skip
        drawn += f"; {len(missing)} visual shape(s) left out: {shown}"
    p = comp.placement
    return [
        f"<h2>Compensation: {html.escape(name)}</h2>",
        f"<p>Placement ({p.position[0]:g}, {p.position[1]:g}, {p.position[2]:g}) mm, angle "
        f"{np.degrees(p.angle):g}°. {s['points']} path points: deflection before up to "
        f"{s['max_before_mm']:.4g} mm (RMS {s['rms_before_mm']:.4g} mm); residual after "
        f"{s['max_after_mm']:.2g} mm under the joint-spring model (the commanded joints' "
        f"equilibrium under the load), {s['max_linear_mm']:.2g} mm by the first-order "
        f"prediction; {s['not_compensable']} points not compensable. "
        f"{html.escape(note)}</p>",
        f"<p class='cell-note'>{html.escape(drawn)}.</p>",
        chart.to_html(full_html=False, include_plotlyjs=False),
        cell.to_html(full_html=False, include_plotlyjs=False),
    ]


def compensation_page(sections: list[str], title: str) -> str:
    """A self-contained page (plotly.js inlined) of report sections."""
    return "\n".join([
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        f"<title>{html.escape(title)}</title>",
        "<style>body{font-family:sans-serif;margin:1.5em;max-width:1200px}</style>",
        f"<script>{get_plotlyjs()}</script></head><body>",
        *sections,
        "</body></html>",
    ])  # fmt: skip


def write_compensation(
    comp: Compensation,
    robot: Robot,
    name: str,
    out: OutputFolder,
    gcode: Path | None = None,
    on_written: Callable[[Path], None] | None = None,
    extent: PartExtent | None = None,
) -> tuple[list[Path], float | None]:
    """Write ``compensated-NAME.gcode`` (for a G-code path), ``compensated-NAME.csv``,
    ``joints-NAME.csv``, ``compensation-NAME.csv`` and ``compensation-NAME.png`` into ``out``,
    a folder held by :func:`stiffmap.report.writer.output_folder` for ``compensate``;
    ``NAME`` is a slug of the study's name (:func:`stiffmap.report.files.slug`).

    The path is in the part frame ``extent`` (the study's ``origin``, ``rotate``, ``scale``;
    None: the file's own coordinates); the G-code is written back in the file's coordinates.
    Returns the paths and, for G-code, the largest correction mismatch along an arc (mm).
    """
    tag = slug(name)
    plan: list[tuple[str, Callable[[], Content]]] = []
    arc = None
    if gcode is not None:
        points, _ = comp.in_part(comp.commanded)
        rewritten = rewrite_gcode(gcode, comp.toolpath, points, extent)
        arc = rewritten.arc_mismatch_mm
        plan.append((f"compensated-{tag}.gcode", lambda: rewritten.text))
    plan += [
        (f"compensated-{tag}.csv", lambda: compensated_csv(comp)),
        (f"joints-{tag}.csv", lambda: joints_csv(comp, robot)),
        (f"compensation-{tag}.csv", lambda: compensation_csv(comp)),
        (f"compensation-{tag}.png", lambda: png_bytes(compensation_chart(comp, name))),
    ]
    return out.write_all(plan, on_written), arc
