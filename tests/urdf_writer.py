"""URDF files written by the tests: joint origins as xyz/rpy, never as DH.

``nachi_urdf`` writes the Nachi SC300F-02 preset as a URDF whose link frames are turned away
from the DH frames (each by a seeded random rotation), with a fixed mounting joint before
joint 1, a fixed flange-to-tool joint after joint 6, and the axes of joints 3 and 5 reversed;
``FLIP`` says which, so that the URDF joint values are ``FLIP · q`` of the preset's ``q``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from stiffmap.model.chain import KinematicChain
from stiffmap.model.robot import Robot
from stiffmap.model.rotations import matrix_from_axis_angle, rpy_from_matrix

#: URDF joint value = FLIP · preset q (the axes of joints 3 and 5 point the other way).
FLIP = np.array([1.0, 1.0, -1.0, 1.0, -1.0, 1.0])


def _xyz_rpy(T: np.ndarray) -> str:
    xyz = " ".join(repr(float(v) / 1000.0) for v in T[:3, 3])
    rpy = " ".join(repr(float(v)) for v in rpy_from_matrix(T[:3, :3]))
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>'


def write_urdf(path: Path, joints: list[dict], name: str = "arm") -> Path:
    """A chain ``link_0 → link_1 → …``; each joint a dict with ``name``, ``type``,
    ``origin`` (4×4, mm), and optionally ``axis`` (3,) and ``limit`` (lower, upper) rad."""
    out = [f'<robot name="{name}">', '  <link name="link_0"/>']
    for k, j in enumerate(joints):
        out.append(f'  <link name="link_{k + 1}"/>')
        out.append(f'  <joint name="{j["name"]}" type="{j["type"]}">')
        out.append(f'    <parent link="link_{k}"/><child link="link_{k + 1}"/>')
        out.append(f"    {_xyz_rpy(j['origin'])}")
        if j.get("axis") is not None:
            out.append(f'    <axis xyz="{" ".join(repr(float(v)) for v in j["axis"])}"/>')
        if j.get("limit") is not None:
            lo, hi = (float(v) for v in j["limit"])
            out.append(f'    <limit lower="{lo!r}" upper="{hi!r}" effort="1" velocity="1"/>')
        out.append("  </joint>")
    out.append("</robot>")
    path.write_text("\n".join(out) + "\n")
    return path


def _turn(R: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    return T


def dh_joints(robot: Robot, flip: np.ndarray, seed: int = 1, wrist_offset: float = 0.0) -> list:
    """The joints of ``robot``'s DH model (base identity) as URDF joints: DH frame ``i − 1``
    turned by θ-offset, then by a random rotation ``R_i`` (the axis becomes ``R_iᵀ z``, reversed
    where ``flip`` is −1), a fixed mount before and a fixed tool joint after. ``wrist_offset``
    (mm) shifts joint 6 sideways, along DH x5, so the wrist is no longer spherical."""
    rng = np.random.default_rng(seed)
    chain = KinematicChain.from_dh(robot.d, robot.a, robot.alpha, robot.theta_offset)
    turns = []
    for _ in range(6):
        v = rng.normal(size=3)
        turns.append(
            _turn(matrix_from_axis_angle(v / np.linalg.norm(v), rng.uniform(-np.pi, np.pi)))
        )
    mount = np.eye(4)
    mount[:3, :3] = matrix_from_axis_angle([0.0, 0.0, 1.0], 0.7)
    mount[:3, 3] = [12.0, -30.0, 150.0]
    joints = [{"name": "mount", "type": "fixed", "origin": mount}]
    prev = mount
    for i in range(6):
        origin = chain.origins[i].copy()
        if i == 5:
            origin[:3, 3] += wrist_offset * origin[:3, 0]
        origin = np.linalg.inv(prev) @ origin @ turns[i]
        axis = flip[i] * (turns[i][:3, :3].T @ [0.0, 0.0, 1.0])
        lim = robot.joint_limits[i]
        joints.append(
            {"name": f"joint_a{i + 1}", "type": "revolute", "origin": origin, "axis": axis,
             "limit": (min(flip[i] * lim), max(flip[i] * lim))}
        )  # fmt: skip
        prev = turns[i]
    chain_tool = chain.tool @ robot.tool  # DH frame 6 -> TCP, after joint 6's frame
    joints.append(
        {"name": "tool_joint", "type": "fixed", "origin": np.linalg.inv(prev) @ chain_tool}
    )
    return joints


def nachi_urdf(path: Path, wrist_offset: float = 0.0) -> Path:
    """The Nachi SC300F-02 as a URDF (see the module docstring); its chain runs from
    ``link_0`` to ``link_8``."""
    return write_urdf(
        path, dh_joints(Robot.preset("nachi-sc300f-02"), FLIP, wrist_offset=wrist_offset), "nachi"
    )
