"""The cell drawn from a URDF robot's visual meshes: KUKA's own KR 10 R1100 sixx description
(tests/data/vendor, no meshes committed) given STL meshes written by the test, placed on the
chain and checked against yourdfpy's own scene graph; decimated to the budget; a missing or
outside mesh left out with a note and the links drawn as solids instead."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yourdfpy
from test_report_browser import CHROMIUM, render

from stiffmap.compensate import compensate
from stiffmap.model.urdf import robot_from_urdf
from stiffmap.paths.placement import Placement
from stiffmap.paths.toolpath import zigzag
from stiffmap.report.compensation import compensation_page, compensation_section
from stiffmap.report.meshes import FACE_BUDGET, posed_mesh, robot_meshes

VENDOR = Path(__file__).parents[1] / "data" / "vendor"
PACKAGE = "kuka_kr10_support"
XACRO = f"{PACKAGE}/urdf/kr10r1100sixx.xacro"
LINKS = ["base_link", *(f"link_{i}" for i in range(1, 7))]
K = [1e6, 1e6, 5e5, 1e5, 1e5, 5e4]

# A tetrahedron in metres with its first corner at the link frame's origin.
TETRA = np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.0, 0.05, 0.0], [0.0, 0.0, 0.05]])


def _package(tmp_path: Path, mesh_for) -> Path:
    """A copy of the KUKA package with ``mesh_for(link)`` written as each visual STL (found
    before the committed copy: the search path is ``[ws, VENDOR]``)."""
    root = tmp_path / "ws"
    shutil.copytree(VENDOR / PACKAGE, root / PACKAGE)
    visual = root / PACKAGE / "meshes" / "kr10r1100sixx" / "visual"
    visual.mkdir(parents=True)
    for link in LINKS:
        mesh = mesh_for(link)
        if mesh is not None:
            mesh.export(visual / f"{link}.stl")
    return root


def _tetra(link: str) -> trimesh.Trimesh:
    return trimesh.Trimesh(TETRA, [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], process=False)


def test_meshes_ride_on_the_links_as_yourdfpy_places_them(tmp_path: Path) -> None:
    ws = _package(tmp_path, _tetra)
    robot = robot_from_urdf(ws / XACRO, packages=[ws, VENDOR], stiffness=K)
    assert [v.link for v in robot.visuals] == LINKS
    assert all(v.kind == "mesh" and v.path is not None and not v.problem for v in robot.visuals)
    meshes, notes = robot_meshes(robot)
    assert notes == [] and sum(len(m.faces) for m in meshes) == 4 * len(LINKS)
    # yourdfpy's own forward kinematics of the expected URDF (the xacro package's output).
    urdf = yourdfpy.URDF.load(str(VENDOR / PACKAGE / "urdf" / "kr10r1100sixx.expected.urdf"),
                              load_meshes=False, build_collision_scene_graph=False)  # fmt: skip
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = rng.uniform(*np.clip(robot.joint_limits.T, -np.pi, np.pi))
        u = robot.controller_from_joints_rad(q)  # the URDF joint values
        urdf.update_cfg(dict(zip(urdf.actuated_joint_names, u, strict=True)))
        verts, faces = posed_mesh(robot, meshes, q)
        assert faces.max() < len(verts)
        # One tetrahedron per link (one link per chain frame), in order.
        corners = np.split(verts, np.cumsum([len(m.vertices) for m in meshes])[:-1])
        for link, tetra in zip(LINKS, corners, strict=True):
            T = urdf.get_transform(link, urdf.base_link)
            want = (TETRA @ T[:3, :3].T + T[:3, 3]) * 1000.0
            gap = np.linalg.norm(tetra[:, None, :] - want[None], axis=2)  # (V, 4) mm
            assert gap.min(axis=1).max() < 1e-3  # float32 of metres, in mm
            assert set(gap.argmin(axis=1)) == {0, 1, 2, 3}


def test_fine_meshes_are_decimated_to_the_budget_and_the_report_stays_small(
    tmp_path: Path,
) -> None:
    def fine(link: str) -> trimesh.Trimesh:  # 20,480 triangles per link
        return trimesh.creation.icosphere(subdivisions=5, radius=0.08)

    ws = _package(tmp_path, fine)
    robot = robot_from_urdf(ws / XACRO, packages=[ws, VENDOR], stiffness=K)
    meshes, notes = robot_meshes(robot)
    faces = sum(len(m.faces) for m in meshes)
    assert notes == [] and 0.5 * FACE_BUDGET < faces <= FACE_BUDGET
    path = zigzag(100.0, 100.0, 30.0, 10.0, 20.0, 0.3)
    comp = compensate(robot, path, Placement(np.array([700.0, 0.0, 300.0]), 0.0))
    assert comp.usable.all()
    page = compensation_page(compensation_section(comp, robot, "kr10"), "kr10")
    assert "drawn from its visual meshes" in page
    assert len(page.encode()) < 10 << 20
    if CHROMIUM is not None:  # the scene renders: WebGL canvas, no console error
        (tmp_path / "cell.html").write_text(page)
        dom, errors = render(tmp_path / "cell.html", tmp_path / "profile")
        assert errors == [] and 'class="gl-container"' in dom


def test_a_missing_or_outside_mesh_is_named_and_the_links_are_solids(tmp_path: Path) -> None:
    ws = _package(tmp_path, lambda link: None if link == "link_3" else _tetra(link))
    macro = ws / PACKAGE / "urdf" / "kr10r1100sixx_macro.xacro"
    outside = tmp_path / "elsewhere.stl"
    _tetra("x").export(outside)
    text = macro.read_text()
    link_5 = f"package://{PACKAGE}/meshes/kr10r1100sixx/visual/link_5.stl"
    macro.write_text(text.replace(link_5, str(outside), 1))
    robot = robot_from_urdf(ws / XACRO, packages=[ws, VENDOR], stiffness=K)
    problems = {v.link: v.problem for v in robot.visuals if v.problem}
    assert set(problems) == {"link_3", "link_5"}
    assert "no such mesh file" in problems["link_3"]
    assert "outside the robot file's folder and the packages" in problems["link_5"]
    meshes, notes = robot_meshes(robot)
    assert len(notes) == 2 and len(meshes) == 5
    bare = robot_from_urdf(VENDOR / XACRO, packages=[VENDOR], stiffness=K)
    meshes, notes = robot_meshes(bare)
    assert meshes == [] and len(notes) == len(LINKS)
    path = zigzag(100.0, 100.0, 30.0, 10.0, 20.0, 0.3)
    comp = compensate(bare, path, Placement(np.array([700.0, 0.0, 300.0]), 0.0))
    html = "\n".join(compensation_section(comp, bare, "kr10"))
    assert "drawn from its kinematic chain (links as solids); 7 visual shape(s) left out" in html


@pytest.mark.parametrize("kind", ["box", "cylinder", "sphere"])
def test_primitive_shapes_are_drawn_at_their_size(tmp_path: Path, kind: str) -> None:
    """A URDF primitive on the flange link (written by the test), in mm."""
    ws = _package(tmp_path, _tetra)
    macro = ws / PACKAGE / "urdf" / "kr10r1100sixx_macro.xacro"
    geometry = {"box": '<box size="0.1 0.2 0.3"/>', "cylinder": '<cylinder radius="0.05" '
                'length="0.2"/>', "sphere": '<sphere radius="0.05"/>'}[kind]  # fmt: skip
    text = macro.read_text()
    old = f'<mesh filename="package://{PACKAGE}/meshes/kr10r1100sixx/visual/link_6.stl" />'
    assert old in text
    macro.write_text(text.replace(old, geometry, 1))
    robot = robot_from_urdf(ws / XACRO, packages=[ws, VENDOR], stiffness=K)
    (shape,) = [v for v in robot.visuals if v.link == "link_6"]
    assert shape.kind == kind
    meshes, _ = robot_meshes(robot)
    (flange,) = [m for m in meshes if m.body == 6]
    local = (flange.vertices - shape.T_body_shape[:3, 3]) @ shape.T_body_shape[:3, :3]
    extent = local.max(axis=0) - local.min(axis=0)
    want = {"box": [100, 200, 300], "cylinder": [100, 100, 200], "sphere": [100, 100, 100]}
    np.testing.assert_allclose(extent, want[kind], rtol=0.02)
