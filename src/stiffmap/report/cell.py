"""The cell in 3-D (plotly): the robot drawn from its visual meshes (a URDF robot whose package
ships them) or else from its kinematic chain, its links as solids of the arm's proportions
(prisms along the chain, 4 % of the reach thick), at a path point chosen with a slider; the
placed path coloured by the predicted deflection; the base and part frames with their axes."""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
import plotly.graph_objects as go
from numpy.typing import NDArray

from stiffmap.model.robot import Robot
from stiffmap.reference.kinematics import fk
from stiffmap.report.meshes import BodyMesh, posed_mesh

__all__ = ["MAX_MESH_POSES", "MAX_POSES", "SCENE_EYE", "cell_figure", "frame_traces", "link_solids"]

MAX_POSES = 60
"""Most robot poses the slider offers (evenly spread along the path)."""
MAX_MESH_POSES = 12
"""Most poses when the robot is drawn from its meshes (each pose repeats them)."""
AXIS_COLOURS = ("red", "green", "blue")
SCENE_EYE = {"x": 1.6, "y": 1.6, "z": 1.1}
"""The 3-D scenes' camera: farther out than plotly's (1.25, 1.25, 1.25), so that the scene
(its axes' tick labels too) stays inside its viewport."""


def frame_traces(T: NDArray[np.float64], length: float, name: str) -> list[go.Scatter3d]:
    """Three lines (x red, y green, z blue) of frame ``T (4, 4)``, ``length`` mm long; the
    legend and the hover name them (text in the scene is cut where a line crosses it)."""
    traces = []
    for k, colour in enumerate(AXIS_COLOURS):
        end = T[:3, 3] + length * T[:3, k]
        traces.append(
            go.Scatter3d(
                x=[T[0, 3], end[0]], y=[T[1, 3], end[1]], z=[T[2, 3], end[2]], mode="lines",
                line={"color": colour, "width": 6}, name=f"{name} frame (x red, y green, z blue)",
                legendgroup=name, showlegend=k == 0, hovertext=f"{name} {'xyz'[k]}",
                hoverinfo="text",
            )
        )  # fmt: skip
    return traces


LINK_SIDES = 16
"""Sides of the prism that draws a link."""


def link_solids(
    points: NDArray[np.float64], radius: float
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Closed prisms of ``LINK_SIDES`` sides along the chain ``points (F, 3)`` (mm), one per
    segment of non-zero length, tapering from ``radius`` (mm) at the base to half of it at the
    flange: ``(vertices (V, 3), triangles (T, 3))`` for a plotly ``Mesh3d``."""
    verts: list[NDArray[np.float64]] = []
    faces: list[NDArray[np.int64]] = []
    segments = [(a, b) for a, b in itertools.pairwise(points)
                if np.linalg.norm(b - a) > 1e-6 * radius]  # fmt: skip
    angle = np.linspace(0.0, 2.0 * np.pi, LINK_SIDES, endpoint=False)
    k = np.arange(LINK_SIDES)
    ring = np.stack([k, (k + 1) % LINK_SIDES], axis=1)
    for n, (a, b) in enumerate(segments):
        axis = (b - a) / np.linalg.norm(b - a)
        helper = np.eye(3)[np.argmin(np.abs(axis))]
        u = np.cross(axis, helper)
        u /= np.linalg.norm(u)
        v = np.cross(axis, u)
        r = radius * (1.0 - 0.5 * n / max(len(segments), 1))
        circle = r * (np.cos(angle)[:, None] * u + np.sin(angle)[:, None] * v)
        start = sum(len(x) for x in verts)
        verts.append(np.vstack([a + circle, b + circle, a, b]))
        lo, hi = start + ring, start + LINK_SIDES + ring
        centre_a, centre_b = start + 2 * LINK_SIDES, start + 2 * LINK_SIDES + 1
        faces += [
            np.column_stack([lo[:, 0], lo[:, 1], hi[:, 1]]),
            np.column_stack([lo[:, 0], hi[:, 1], hi[:, 0]]),
            np.column_stack([np.full(LINK_SIDES, centre_a), lo[:, 1], lo[:, 0]]),
            np.column_stack([np.full(LINK_SIDES, centre_b), hi[:, 0], hi[:, 1]]),
        ]
    if not verts:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    return np.vstack(verts), np.vstack(faces).astype(np.int64)


def _axes(points: NDArray[np.float64]) -> dict[str, dict]:
    """The scene's x, y, z axes around ``points (M, 3)`` (mm), a margin of a tenth of the
    largest extent on every side so that no tick sits on the corner where the axes meet, and
    at most five ticks each."""
    points = points[np.all(np.isfinite(points), axis=1)]
    lo, hi = points.min(axis=0), points.max(axis=0)
    pad = 0.1 * max(float(np.max(hi - lo)), 1.0)
    return {
        f"{a}axis": {"title": f"{a} [mm]", "range": [lo[k] - pad, hi[k] + pad], "nticks": 5}
        for k, a in enumerate("xyz")
    }


def cell_figure(
    robot: Robot,
    q: NDArray[np.float64],
    path_base: NDArray[np.float64],
    deflection_mm: NDArray[np.float64],
    T_base_part: NDArray[np.float64],
    title: str = "",
    meshes: Sequence[BodyMesh] = (),
) -> go.Figure:
    """The cell scene.

    Parameters
    ----------
    robot
        The robot.
    q
        ``(N, 6)`` joints along the path, rad (NaN rows: the point has no pose to draw).
    path_base
        ``(N, 3)`` path points in the base frame, mm.
    deflection_mm
        ``(N,)`` predicted TCP deflection, mm (colours the path).
    T_base_part
        ``(4, 4)`` the part (path local) frame in the base frame.
    title
        Figure title.
    meshes
        The robot's visual meshes (:func:`stiffmap.report.meshes.robot_meshes`); without
        them the links are drawn as prisms along the chain (:func:`link_solids`), and with
        them at most :data:`MAX_MESH_POSES` poses are offered.

    Returns
    -------
    go.Figure
        The path, both frames and one robot trace per selectable point; the slider shows one.
    """
    drawable = np.flatnonzero(np.all(np.isfinite(q), axis=1))
    n_poses = MAX_MESH_POSES if meshes else MAX_POSES
    picks = drawable[np.unique(np.linspace(0, len(drawable) - 1, n_poses).round().astype(int))]
    picks = picks if len(drawable) else drawable
    chain = fk(robot, q[picks], frames=True)[..., :3, 3]  # (P, 8, 3)
    reach = float(robot.reach)
    fig = go.Figure()
    fig.add_trace(
        go.Scatter3d(
            x=path_base[:, 0], y=path_base[:, 1], z=path_base[:, 2], mode="lines+markers",
            name="path (colour: deflection, mm)",
            line={"color": deflection_mm, "colorscale": "Viridis", "width": 4},
            marker={"size": 2, "color": deflection_mm, "colorscale": "Viridis",
                    "colorbar": {"title": {"text": "deflection [mm]", "side": "right"},
                                 "x": 1.0, "xanchor": "left", "len": 0.75}},
            text=[f"point {i + 1}: {d:.4g} mm" for i, d in enumerate(deflection_mm)],
            hoverinfo="text",
        )
    )  # fmt: skip
    fixed = [*frame_traces(np.eye(4), 0.25 * reach, "base"),
             *frame_traces(T_base_part, 0.1 * reach, "part")]  # fmt: skip
    for trace in fixed:
        fig.add_trace(trace)
    n_fixed = 1 + len(fixed)
    corners = [np.zeros((0, 3))]  # of the robots drawn, for the axes' ranges
    for j, (i, pts) in enumerate(zip(picks, chain, strict=True)):
        if meshes:  # the meshes, and the tool from the flange to the TCP
            verts, faces = posed_mesh(robot, list(meshes), q[i])
            tool_verts, tool_faces = link_solids(pts[6:], 0.015 * reach)
            faces = np.vstack([faces, tool_faces + len(verts)])
            verts = np.vstack([verts, tool_verts])
        else:
            verts, faces = link_solids(pts, 0.04 * reach)
        corners.append(np.stack([verts.min(axis=0), verts.max(axis=0)]))
        fig.add_trace(
            go.Mesh3d(
                x=verts[:, 0], y=verts[:, 1], z=verts[:, 2],
                i=faces[:, 0], j=faces[:, 1], k=faces[:, 2], color="#f28e2b",
                flatshading=True, name=f"robot at point {i + 1}", showlegend=True,
                hoverinfo="name", visible=j == 0,
            )
        )  # fmt: skip
    steps = []
    for j, i in enumerate(picks):
        visible = [True] * n_fixed + [k == j for k in range(len(picks))]
        steps.append({"method": "restyle", "args": [{"visible": visible}], "label": str(i + 1)})
    # The robot is tall beside the path: the camera stands farther out than for the map.
    scene = {"aspectmode": "data", "camera": {"eye": {k: 1.3 * v for k, v in SCENE_EYE.items()}}}
    scene |= _axes(np.vstack([path_base, chain.reshape(-1, 3), *corners, np.zeros((1, 3)),
                              T_base_part[:3, 3][None]]))  # fmt: skip
    fig.update_layout(
        title=title,
        height=700,
        scene=scene,
        # The legend above the scene, the colour bar right of it: neither covers the other.
        legend={"orientation": "h", "x": 0.0, "y": 1.0, "xanchor": "left", "yanchor": "bottom"},
        margin={"t": 110},
        sliders=[{"active": 0, "currentvalue": {"prefix": "robot at path point "},
                  "steps": steps}],
    )  # fmt: skip
    return fig
