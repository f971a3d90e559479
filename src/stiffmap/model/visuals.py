"""What a robot looks like: the visual shapes of a URDF's links, placed on the kinematic chain.

A :class:`LinkVisual` is data only (a mesh file's path or a primitive's size, and where it sits
on the chain); the report reads and draws it (:mod:`stiffmap.report.meshes`). A shape rides on
chain frame ``F_body`` of :class:`~stiffmap.model.chain.KinematicChain` (``F_0`` the world,
``F_i`` the frame after joint ``i``), at ``T_body_shape``. Mesh files are looked for as ROS
does: ``package://pkg/…`` in the packages search path, ``file://`` and plain paths from the
robot file's folder; like xacro's includes, a file outside the robot file's folder and the
packages is not read (the shape is kept, with the reason, so the report can say so).
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from stiffmap.validate import display_name

__all__ = ["LinkVisual", "link_visuals", "resolve_mesh"]

_PACKAGE = re.compile(r"^package://([^/]+)/(.*)$")
_M_TO_MM = 1000.0


@dataclass(frozen=True, eq=False)
class LinkVisual:
    """One visual shape of a link.

    Attributes
    ----------
    link
        The URDF link's name.
    body
        Chain frame it rides on: 0 the world (base side), ``i`` the frame after joint ``i``.
    T_body_shape
        ``(4, 4)`` the shape's frame in that chain frame, mm.
    kind
        ``"mesh"``, ``"box"``, ``"cylinder"`` or ``"sphere"``.
    size
        ``(3,)``: a mesh's scale (the file's units, metres in ROS, are scaled by it and then
        to mm); a box's edges, mm; a cylinder's radius and length, mm (and 0); a sphere's
        radius, mm (and 0, 0).
    path
        The mesh file, resolved; ``None`` for a primitive or a mesh that cannot be read.
    problem
        Why a mesh is not drawn (empty when it can be).
    """

    link: str
    body: int
    T_body_shape: NDArray[np.float64]
    kind: str
    size: NDArray[np.float64]
    path: Path | None = None
    problem: str = ""


def resolve_mesh(
    filename: str, folder: Path, packages: Mapping[str, Path]
) -> tuple[Path | None, str]:
    """``(path, "")`` of a URDF mesh ``filename`` seen from the robot file's ``folder``, or
    ``(None, reason)``: an unknown package, a file outside ``folder`` and the packages, or
    no such regular file."""
    match = _PACKAGE.match(filename)
    if match:
        root = packages.get(match[1])
        if root is None:
            return None, f"package {match[1]!r} is not in the packages search path"
        given = root / match[2]
    else:
        name = filename.removeprefix("file://")
        given = Path(name) if os.path.isabs(name) else folder / name
    path = Path(os.path.realpath(given))
    roots = [Path(os.path.realpath(p)) for p in (folder, *packages.values())]
    if not any(path.is_relative_to(root) for root in roots):
        return None, (
            f"{display_name(filename)!r} lies outside the robot file's folder and the packages "
            "search path"
        )
    if not path.is_file():
        return None, f"no such mesh file {display_name(path)!r}"
    return path, ""


def _transform(origin: Any) -> NDArray[np.float64]:
    T = np.eye(4) if origin is None else np.array(origin, dtype=float)
    T[:3, 3] *= _M_TO_MM
    return T


def link_visuals(
    link: Any, body: int, T_body_link: NDArray[np.float64], folder: Path,
    packages: Mapping[str, Path],
) -> Sequence[LinkVisual]:  # fmt: skip
    """The visual shapes of a yourdfpy ``link`` riding on chain frame ``body`` at
    ``T_body_link (4, 4)`` (mm); unreadable numbers or unknown geometry are left out."""
    shapes: list[LinkVisual] = []
    for visual in getattr(link, "visuals", None) or ():
        geometry = visual.geometry
        T = T_body_link @ _transform(visual.origin)
        if not np.all(np.isfinite(T)):
            continue
        if geometry.mesh is not None:
            scale = np.ones(3) if geometry.mesh.scale is None else np.array(geometry.mesh.scale)
            scale = np.broadcast_to(np.asarray(scale, float).ravel(), (3,)).copy()
            path, problem = resolve_mesh(str(geometry.mesh.filename), folder, packages)
            shapes.append(LinkVisual(link.name, body, T, "mesh", scale, path, problem))
        elif geometry.box is not None:
            size = np.asarray(geometry.box.size, float).ravel() * _M_TO_MM
            shapes.append(LinkVisual(link.name, body, T, "box", size))
        elif geometry.cylinder is not None:
            c = geometry.cylinder
            size = np.array([c.radius * _M_TO_MM, c.length * _M_TO_MM, 0.0])
            shapes.append(LinkVisual(link.name, body, T, "cylinder", size))
        elif geometry.sphere is not None:
            size = np.array([geometry.sphere.radius * _M_TO_MM, 0.0, 0.0])
            shapes.append(LinkVisual(link.name, body, T, "sphere", size))
    return [s for s in shapes if np.all(np.isfinite(s.size))]
