"""The robot's visual meshes for the cell view: read with trimesh, decimated to a budget of
triangles, placed on the chain's frames at a pose.

A URDF robot's :attr:`~stiffmap.model.robot.Robot.visuals` name STL, OBJ or DAE files (or
boxes, cylinders and spheres); each is read once (a regular file of at most
:data:`~stiffmap.limits.MAX_MESH_BYTES`), scaled to mm, moved into its chain frame and
decimated by quadric error (trimesh's ``simplify_quadric_decimation``) so that the whole robot
has at most :data:`FACE_BUDGET` triangles, which keeps a report with a dozen poses to a few MB.
A shape that cannot be read is left out and named in the notes.
"""

from __future__ import annotations

import io
from dataclasses import dataclass

import numpy as np
import trimesh
from numpy.typing import NDArray

from stiffmap.errors import InputError
from stiffmap.limits import MAX_MESH_BYTES, read_regular
from stiffmap.model.robot import Robot
from stiffmap.model.visuals import LinkVisual
from stiffmap.validate import display_name

__all__ = ["FACE_BUDGET", "BodyMesh", "posed_mesh", "robot_meshes"]

FACE_BUDGET = 8000
"""Most triangles of the whole robot in the cell view (all links together)."""
_M_TO_MM = 1000.0


@dataclass(frozen=True, eq=False)
class BodyMesh:
    """The triangles riding on one chain frame: ``vertices (V, 3)`` mm in frame ``F_body``
    (0 the world, ``i`` the frame after joint ``i``), ``faces (T, 3)`` vertex indices."""

    body: int
    vertices: NDArray[np.float64]
    faces: NDArray[np.int64]


def _shape(visual: LinkVisual) -> trimesh.Trimesh:
    """The shape in its own frame, mm."""
    if visual.kind == "box":
        return trimesh.creation.box(extents=visual.size)
    if visual.kind == "cylinder":
        return trimesh.creation.cylinder(radius=visual.size[0], height=visual.size[1], sections=16)
    if visual.kind == "sphere":
        return trimesh.creation.icosphere(subdivisions=2, radius=visual.size[0])
    assert visual.path is not None
    raw = read_regular(visual.path, display_name(visual.path), "mesh", MAX_MESH_BYTES)
    loaded = trimesh.load(io.BytesIO(raw), file_type=visual.path.suffix.lstrip(".").lower(),
                          force="mesh", process=False)  # fmt: skip
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise ValueError("no triangles")
    loaded.vertices = loaded.vertices * (visual.size * _M_TO_MM)
    return loaded


def robot_meshes(robot: Robot, face_budget: int = FACE_BUDGET) -> tuple[list[BodyMesh], list[str]]:
    """The robot's visual shapes as one mesh per chain frame, decimated to ``face_budget``
    triangles in all, and notes on the shapes left out (empty lists for a robot without
    visuals)."""
    shapes: dict[int, list[trimesh.Trimesh]] = {}
    notes: list[str] = []
    for visual in robot.visuals:
        if visual.problem:
            notes.append(f"{visual.link}: {visual.problem}")
            continue
        try:
            mesh = _shape(visual)
        except (InputError, ValueError, KeyError, IndexError, TypeError, OSError) as exc:
            name = display_name(visual.path) if visual.path else visual.kind
            notes.append(f"{visual.link}: {name} could not be read ({exc})")
            continue
        mesh.apply_transform(visual.T_body_shape)
        shapes.setdefault(visual.body, []).append(mesh)
    if not shapes:
        return [], notes
    joined = {body: trimesh.util.concatenate(parts) for body, parts in sorted(shapes.items())}
    for mesh in joined.values():
        mesh.merge_vertices()  # STL stores corners per triangle: share them, then decimate
    budget = face_budget
    for _ in range(3):  # the decimation lands near its target, not on it: aim lower if over
        total = sum(len(m.faces) for m in joined.values())
        if total <= face_budget:
            break
        for body, mesh in joined.items():
            target = max(12, int(budget * len(mesh.faces) / total))
            if len(mesh.faces) > target:
                joined[body] = mesh.simplify_quadric_decimation(face_count=target)
        budget = int(budget * 0.9)
    out = [BodyMesh(body, np.asarray(m.vertices, float), np.asarray(m.faces))
           for body, m in joined.items()]  # fmt: skip
    return out, notes


def posed_mesh(
    robot: Robot, meshes: list[BodyMesh], q: NDArray[np.float64]
) -> tuple[NDArray[np.float32], NDArray[np.int32]]:
    """The whole robot at joints ``q (6,)`` rad: ``(vertices (V, 3) mm in the world frame,
    faces (T, 3))``, float32 and int32 for a compact report."""
    assert robot.chain is not None
    frames = robot.chain.fk(robot.controller_from_joints_rad(q), frames=True)  # (8, 4, 4)
    verts, faces, start = [], [], 0
    for m in meshes:
        F = frames[m.body]
        verts.append(m.vertices @ F[:3, :3].T + F[:3, 3])
        faces.append(m.faces + start)
        start += len(m.vertices)
    return np.vstack(verts).astype(np.float32), np.vstack(faces).astype(np.int32)
