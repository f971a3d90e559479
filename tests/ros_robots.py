"""Twelve real arms written as ROS-Industrial-style URDF and xacro files by the tests.

Every file is written here from the manufacturer's published link lengths (the dimension
drawings of the product specifications, as the ortho-parallel parameters ``a1 a2 b c1 c2 c3
c4`` of Brandstötter et al. 2014, mm) or, for Universal Robots, from the DH table Universal
Robots publishes ("DH parameters for calculations of kinematics and dynamics"). Nothing is
copied from ROS-Industrial: only its layout is followed — ``base_link`` on the floor, a
``base`` frame (the controller's, a child of ``base_link``; on Fanuc at joint-2 height),
``link_1 … link_6``, ``flange`` and ``tool0`` (``flange`` turned by pitch 90°, so its z axis
leaves the flange), joint axes along the vendor's conventions, all ``rpy`` zero but the tool.

Joint limits are the datasheets' axis ranges (degrees), written in radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: (axis, sign) of each joint's URDF axis, per vendor style.
_AXES = {
    "abb": ("z", "y", "y", "x", "y", "x"),
    "kuka": ("-z", "y", "y", "-x", "y", "-x"),
    "fanuc": ("z", "y", "-y", "-x", "-y", "-x"),
    "yaskawa": ("z", "y", "-y", "-x", "-y", "-x"),
}
_NAMES = {
    "abb": tuple(f"joint_{i}" for i in range(1, 7)),
    "kuka": tuple(f"joint_a{i}" for i in range(1, 7)),
    "fanuc": tuple(f"joint_{i}" for i in range(1, 7)),
    "yaskawa": ("joint_1_s", "joint_2_l", "joint_3_u", "joint_4_r", "joint_5_b", "joint_6_t"),
    "ur": (
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    ),
}
_UNIT = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}


@dataclass(frozen=True)
class RosRobot:
    """One arm: its style, published dimensions (mm) and datasheet axis ranges (degrees).

    ``opw`` is ``(a1, a2, b, c1, c2, c3, c4)`` for the ortho-parallel arms; ``dh`` is
    ``(d1, a2, a3, d4, d5, d6)`` for the Universal Robots arms (alpha 90, 0, 0, 90, -90, 0°).
    """

    key: str
    style: str
    limits_deg: tuple[tuple[float, float], ...]
    source: str
    opw: tuple[float, ...] | None = None
    dh: tuple[float, ...] | None = None

    @property
    def joint_names(self) -> tuple[str, ...]:
        return _NAMES[self.style]

    @property
    def reach(self) -> float:
        """Largest distance of the flange from the joint-2 axis, mm."""
        if self.dh is not None:
            _, a2, a3, d4, d5, d6 = self.dh
            return abs(a2) + abs(a3) + math.hypot(d4, d5 + d6)
        _, a2, _, _, c2, c3, c4 = self.opw
        return c2 + math.hypot(a2, c3) + c4


ROBOTS = (
    RosRobot("abb_irb2400", "abb", ((-180, 180), (-100, 110), (-60, 65), (-200, 200),
             (-120, 120), (-400, 400)), "ABB IRB 2400 product specification",
             opw=(100, -135, 0, 615, 705, 755, 85)),
    RosRobot("abb_irb4600_60_205", "abb", ((-180, 180), (-90, 150), (-180, 75), (-400, 400),
             (-125, 120), (-400, 400)), "ABB IRB 4600-60/2.05 product specification",
             opw=(175, -175, 0, 495, 900, 960, 135)),
    RosRobot("abb_irb6640_185_280", "abb", ((-170, 170), (-65, 85), (-180, 70), (-300, 300),
             (-120, 120), (-360, 360)), "ABB IRB 6640-185/2.8 product specification",
             opw=(320, -200, 0, 780, 1075, 1392, 200)),
    RosRobot("kuka_kr6r700sixx", "kuka", ((-170, 170), (-190, 45), (-120, 156), (-185, 185),
             (-120, 120), (-350, 350)), "KUKA KR 6 R700 sixx specification",
             opw=(25, -35, 0, 400, 315, 365, 80)),
    RosRobot("kuka_kr16_2", "kuka", ((-185, 185), (-155, 35), (-130, 154), (-350, 350),
             (-130, 130), (-350, 350)), "KUKA KR 16-2 specification",
             opw=(260, -35, 0, 675, 680, 670, 158)),
    RosRobot("kuka_kr210l150", "kuka", ((-185, 185), (-140, -5), (-120, 155), (-350, 350),
             (-122.5, 122.5), (-350, 350)), "KUKA KR 210 L150 specification",
             opw=(350, -55, 0, 675, 1250, 1500, 215)),
    RosRobot("fanuc_m10ia", "fanuc", ((-170, 170), (-90, 160), (-180, 265), (-190, 190),
             (-190, 190), (-360, 360)), "FANUC M-10iA data sheet",
             opw=(150, -200, 0, 450, 600, 640, 100)),
    RosRobot("fanuc_m20ia", "fanuc", ((-170, 170), (-100, 160), (-185, 273), (-200, 200),
             (-180, 180), (-450, 450)), "FANUC M-20iA data sheet",
             opw=(150, -250, 0, 525, 790, 835, 100)),
    RosRobot("motoman_gp25", "yaskawa", ((-180, 180), (-105, 155), (-86, 160), (-200, 200),
             (-150, 150), (-455, 455)), "Yaskawa MOTOMAN-GP25 data sheet",
             opw=(150, -200, 0, 505, 760, 795, 100)),
    RosRobot("motoman_mh12", "yaskawa", ((-170, 170), (-90, 155), (-85, 150), (-200, 200),
             (-150, 150), (-455, 455)), "Yaskawa MOTOMAN-MH12 data sheet",
             opw=(155, -200, 0, 450, 614, 640, 100)),
    RosRobot("ur5", "ur", ((-360, 360),) * 6, "Universal Robots UR5 DH parameters",
             dh=(89.159, -425.0, -392.25, 109.15, 94.65, 82.3)),
    RosRobot("ur10", "ur", ((-360, 360),) * 6, "Universal Robots UR10 DH parameters",
             dh=(127.3, -612.0, -572.3, 163.941, 115.7, 92.2)),
)  # fmt: skip
BY_KEY = {r.key: r for r in ROBOTS}


# ----------------------------------------------------------------------------- joints
def _vec(v) -> str:
    return " ".join(repr(round(float(x) / 1000.0, 12) + 0.0) for x in v)


def _axis(spec: str) -> tuple[float, float, float]:
    sign = -1.0 if spec.startswith("-") else 1.0
    return tuple(sign * c for c in _UNIT[spec[-1]])


def _opw_joints(r: RosRobot) -> list[tuple[tuple, tuple, tuple]]:
    """(xyz mm, rpy rad, axis) of each joint of an ortho-parallel arm at URDF zero:
    ABB/Fanuc/Yaskawa upper arm up and forearm forward; KUKA both forward."""
    a1, a2, _, c1, c2, c3, c4 = r.opw
    axes = [_axis(s) for s in _AXES[r.style]]
    z1 = {"abb": 0.0, "kuka": c1, "fanuc": c1, "yaskawa": 0.3 * c1}[r.style]
    j2 = (a1, 0.0, c1 - z1)
    j3 = (c2, 0.0, 0.0) if r.style == "kuka" else (0.0, 0.0, c2)
    j4 = (0.4 * c3, 0.0, -a2)
    j5 = (0.6 * c3, 0.0, 0.0)
    j6 = (0.7 * c4, 0.0, 0.0)
    xyz = [(0.0, 0.0, z1), j2, j3, j4, j5, j6]
    out = [(p, (0.0, 0.0, 0.0), ax) for p, ax in zip(xyz, axes, strict=True)]
    return [*out, ((0.3 * c4, 0.0, 0.0), (0.0, 0.0, 0.0), None)]  # link_6 -> flange


def _ur_joints(r: RosRobot) -> list[tuple[tuple, tuple, tuple]]:
    """UR DH rows as joint origins: joint ``i`` at ``Tx(a_{i-1}) Rx(alpha_{i-1}) Tz(d_i)``."""
    d1, a2, a3, d4, d5, d6 = r.dh
    d = (d1, 0.0, 0.0, d4, d5, d6)
    a = (0.0, a2, a3, 0.0, 0.0, 0.0)
    alpha = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)
    out = []
    for i in range(6):
        a_prev, al_prev = (0.0, 0.0) if i == 0 else (a[i - 1], alpha[i - 1])
        # Tx(a) Rx(al) Tz(d): translation (a, -sin(al) d, cos(al) d), roll al.
        xyz = (a_prev, -math.sin(al_prev) * d[i], math.cos(al_prev) * d[i])
        out.append((xyz, (al_prev, 0.0, 0.0), (0.0, 0.0, 1.0)))
    # The DH frames live in ``base``, half a turn about z from base_link, as on the UR.
    out[0] = (out[0][0], (0.0, 0.0, math.pi), out[0][2])
    # DH frame 6 (a6 = 0, alpha6 = 0) is tool0; ROS-I's flange has x out of the flange.
    return [*out, ((0.0, 0.0, 0.0), (0.0, -math.pi / 2, 0.0), None)]


def urdf_body(r: RosRobot, prefix: str = "", lengths: str | None = None) -> str:
    """The links and joints of ``r`` (``prefix`` before every name). With ``lengths`` (a
    xacro expression), every translation is written as ``${lengths * value}``."""
    joints = _ur_joints(r) if r.style == "ur" else _opw_joints(r)

    def xyz(p) -> str:
        text = _vec(p)
        if lengths is None:
            return text
        return " ".join(f"${{{lengths} * {v}}}" for v in text.split())

    names = [*r.joint_names, "joint_6-flange"]
    links = ["base_link", *(f"link_{i}" for i in range(1, 7)), "flange"]
    out = [f'  <link name="{prefix}{n}"/>' for n in [*links, "base", "tool0"]]
    # The controller's base frame: on Fanuc at joint-2 height, on UR turned half a turn.
    c1 = r.opw[3] if r.opw else 0.0
    base_xyz = (0.0, 0.0, c1) if r.style == "fanuc" else (0.0, 0.0, 0.0)
    base_rpy = "0 0 3.141592653589793" if r.style == "ur" else "0 0 0"
    out.append(
        f'  <joint name="{prefix}base_link-base" type="fixed"><parent link="{prefix}base_link"/>'
        f'<child link="{prefix}base"/><origin xyz="{xyz(base_xyz)}" rpy="{base_rpy}"/></joint>'
    )
    for k, (p, rpy, axis) in enumerate(joints):
        kind = "fixed" if axis is None else "revolute"
        out.append(f'  <joint name="{prefix}{names[k]}" type="{kind}">')
        out.append(f'    <parent link="{prefix}{links[k]}"/><child link="{prefix}{links[k + 1]}"/>')
        rpy_text = " ".join(repr(float(v)) for v in rpy)
        out.append(f'    <origin xyz="{xyz(p)}" rpy="{rpy_text}"/>')
        if axis is not None:
            lo, hi = (math.radians(v) for v in r.limits_deg[k])
            out.append(f'    <axis xyz="{" ".join(repr(float(v)) for v in axis)}"/>')
            out.append(f'    <limit lower="{lo!r}" upper="{hi!r}" effort="0" velocity="2.0"/>')
        out.append("  </joint>")
    out.append(
        f'  <joint name="{prefix}flange-tool0" type="fixed"><parent link="{prefix}flange"/>'
        f'<child link="{prefix}tool0"/><origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>'
        "</joint>"
    )
    return "\n".join(out)


def write_urdf(r: RosRobot, path: Path) -> Path:
    """``r`` as a plain URDF file."""
    path.write_text(f'<?xml version="1.0"?>\n<robot name="{r.key}">\n{urdf_body(r)}\n</robot>\n')
    return path


def write_xacro_package(r: RosRobot, workspace: Path) -> Path:
    """``r`` as a ROS-Industrial-style support package below ``workspace``: a macro file
    ``urdf/<key>_macro.xacro`` (``xacro:macro`` with a ``prefix`` and a ``scale`` parameter)
    and a top-level ``urdf/<key>.xacro`` that includes the macro by ``$(find ...)`` and
    takes ``prefix`` as ``xacro:arg`` and ``$(arg scale)`` without a default: 1.0 must be
    given. Returns the top-level file."""
    pkg = f"{r.key}_support"
    folder = workspace / "src" / pkg
    (folder / "urdf").mkdir(parents=True, exist_ok=True)
    (folder / "package.xml").write_text(
        f'<?xml version="1.0"?>\n<package format="2"><name>{pkg}</name></package>\n'
    )
    ns = 'xmlns:xacro="http://www.ros.org/wiki/xacro"'
    macro = (
        f'<?xml version="1.0"?>\n<robot {ns}>\n'
        f'  <xacro:macro name="{r.key}" params="prefix scale">\n'
        f"{urdf_body(r, prefix='${prefix}', lengths='scale')}\n"
        "  </xacro:macro>\n</robot>\n"
    )
    (folder / "urdf" / f"{r.key}_macro.xacro").write_text(macro)
    top = (
        f'<?xml version="1.0"?>\n<robot name="{r.key}" {ns}>\n'
        '  <xacro:arg name="prefix" default=""/>\n'
        f'  <xacro:include filename="$(find {pkg})/urdf/{r.key}_macro.xacro"/>\n'
        f'  <xacro:{r.key} prefix="$(arg prefix)" scale="$(arg scale)"/>\n'
        "</robot>\n"
    )
    path = folder / "urdf" / f"{r.key}.xacro"
    path.write_text(top)
    return path


# ----------------------------------------------------------------------------- reference FK
def _rot(axis: str, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    R = np.eye(3)
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def opw_fk(r: RosRobot, u: np.ndarray) -> np.ndarray:
    """``T_base_link_tool0`` (mm) of the URDF joint values ``u`` (rad), by the ortho-parallel
    formulas (Brandstötter et al. 2014, eq. for the wrist centre ``C`` and ``R_0e``): joint
    ``i``'s OPW angle is ``s_i u_i + o_i`` with ``s_i`` the sign of the URDF axis and ``o_i``
    the OPW angles of the URDF zero (upright arm: 0; forward: 90°)."""
    a1, a2, b, c1, c2, c3, c4 = r.opw
    sign = np.array([-1.0 if s.startswith("-") else 1.0 for s in _AXES[r.style]])
    offset = np.array([0.0, math.pi / 2, 0.0, 0.0, 0.0, 0.0])
    if r.style != "kuka":  # upper arm up, forearm forward at zero
        offset = np.array([0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0])
    q = sign * np.asarray(u, dtype=float) + offset
    psi3 = math.atan2(a2, c3)
    k = math.hypot(a2, c3)
    cx1 = c2 * math.sin(q[1]) + k * math.sin(q[1] + q[2] + psi3) + a1
    cz1 = c2 * math.cos(q[1]) + k * math.cos(q[1] + q[2] + psi3)
    c = np.array(
        [
            cx1 * math.cos(q[0]) - b * math.sin(q[0]),
            cx1 * math.sin(q[0]) + b * math.cos(q[0]),
            cz1 + c1,
        ]
    )
    R0c = _rot("z", q[0]) @ _rot("y", q[1] + q[2])
    R = R0c @ _rot("z", q[3]) @ _rot("y", q[4]) @ _rot("z", q[5])
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = c + c4 * R[:, 2]
    return T


def dh_fk(r: RosRobot, u: np.ndarray) -> np.ndarray:
    """``T_base_tool0`` (mm) of a UR arm, the product of its standard DH matrices
    ``Rz(θ) Tz(d) Tx(a) Rx(α)`` (the controller's base frame, which is ``base``)."""
    d1, a2, a3, d4, d5, d6 = r.dh
    rows = zip(
        (d1, 0.0, 0.0, d4, d5, d6),
        (0.0, a2, a3, 0.0, 0.0, 0.0),
        (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0),
        strict=True,
    )
    T = np.eye(4)
    for theta, (d, a, alpha) in zip(u, rows, strict=True):
        ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
        T = T @ np.array(
            [[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
             [0.0, sa, ca, d], [0.0, 0.0, 0.0, 1.0]]
        )  # fmt: skip
    return T


def reference_fk(r: RosRobot, u: np.ndarray) -> np.ndarray:
    """``T_base_link_tool0`` (mm) of the URDF joint values ``u`` (rad) by the published
    parameters, for either family."""
    if r.dh is None:
        return opw_fk(r, u)
    half_turn = np.diag([-1.0, -1.0, 1.0, 1.0])  # base_link -> base: half a turn about z
    return half_turn @ dh_fk(r, u)
