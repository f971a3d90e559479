"""Robots from URDF files: the serial chain between two links, and joint stiffness side files.

URDF describes a robot by links and joints; a joint's ``<origin xyz rpy>`` places its frame in
its parent link's frame, it turns about its ``<axis>`` (given in its own frame) and its
``<limit lower upper>`` bounds its value. Lengths are metres there and millimetres here. URDF
has no joint stiffness: it comes from a side file (:func:`read_stiffness_file`) or is given.

Errors are :class:`~stiffmap.errors.InputError` naming the file, the joint or link, and what was
expected.
"""

from __future__ import annotations

import io
import logging
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from stiffmap.errors import InputError
from stiffmap.limits import MAX_TEXT_BYTES, read_regular
from stiffmap.model.chain import KinematicChain
from stiffmap.model.inertia import LinkInertias, chain_link_inertias
from stiffmap.model.near_ideal import near_ideal
from stiffmap.model.offset_wrist import offset_wrist_geometry
from stiffmap.model.robot import STIFFNESS_UNITS, Robot, coupling_matrix, interval_image
from stiffmap.model.ros import expand_xacro, find_packages, looks_like_xacro, xml_kind
from stiffmap.model.rotations import is_rigid
from stiffmap.model.visuals import LinkVisual, link_visuals
from stiffmap.validate import Fields, decimal, display_name, load_toml

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "UrdfChain",
    "joint_stiffness",
    "read_controller_coupling",
    "read_stiffness_file",
    "read_urdf_chain",
    "robot_from_urdf",
]

#: URDF lengths (m) → mm.
M_TO_MM = 1000.0
#: The ROS-Industrial name of the tool flange frame, the default ``tip_link``.
TOOL_LINK = "tool0"
_MAX_NAMES = 8


@dataclass(frozen=True)
class UrdfChain:
    """The six-revolute-joint chain of a URDF file between two links.

    Attributes
    ----------
    chain
        The kinematics; joint values are the URDF's (radians).
    limits
        ``(6, 2)`` lower and upper limit of each joint value, radians; ``(−inf, inf)`` for a
        continuous joint.
    robot_name, base_link, tip_link
        The URDF robot's name and the chain's end links.
    visuals
        The visual shapes of the chain's links (:class:`~stiffmap.model.visuals.LinkVisual`).
    inertias
        The six moving links' inertias in the chain frames ``F_1 … F_6``, folded from the
        links' ``<inertial>`` (:func:`~stiffmap.model.inertia.chain_link_inertias`); ``None``
        when the file gives none (``inertia_problem`` empty) or leaves a moving link
        massless or gives an unphysical one (``inertia_problem`` says which).
    """

    chain: KinematicChain
    limits: NDArray[np.float64]
    robot_name: str
    base_link: str
    tip_link: str
    visuals: tuple[LinkVisual, ...] = ()
    inertias: LinkInertias | None = None
    inertia_problem: str = ""


def _names(names: Sequence[str]) -> str:
    shown = ", ".join(sorted(names)[:_MAX_NAMES])
    return shown + (", ..." if len(names) > _MAX_NAMES else "")


def _load(
    path: Path, source: str, xacro_args: Mapping[str, str] | None, packages: Sequence[str | Path]
):  # -> yourdfpy.URDF
    """Parse the file with yourdfpy (expanded with xacro first when its content is xacro),
    after checking it is well-formed XML with a named ``<robot>`` root (yourdfpy's own
    messages for those are obscure)."""
    import yourdfpy
    from lxml import etree

    if not path.exists():
        raise InputError(source, None, "no such URDF file")
    if path.is_dir():
        raise InputError(source, None, "is a directory, expected a URDF file")
    try:
        raw = read_regular(path, source, "URDF", MAX_TEXT_BYTES)
    except OSError as exc:
        raise InputError(source, None, f"cannot read the URDF file: {exc}") from None
    try:
        root = etree.fromstring(raw, base_url=str(path))
    except etree.XMLSyntaxError as exc:
        if not looks_like_xacro(raw):  # xacro takes undeclared xacro: elements
            raise InputError(
                source, None, f"not well-formed XML ({exc.msg}), expected URDF"
            ) from None
        root = None
    text = raw
    if root is None or xml_kind(root) == "xacro":
        text = expand_xacro(path, xacro_args, packages).encode()
        try:
            root = etree.fromstring(text)
        except etree.XMLSyntaxError as exc:
            raise InputError(source, None, f"the expanded xacro is not URDF ({exc.msg})") from None
    if root.tag != "robot":
        raise InputError(
            source, None, f"root element <{root.tag}>, expected <robot> (neither URDF nor xacro)"
        )
    if not root.get("name"):
        raise InputError(source, "robot", "missing the name attribute")
    for joint in root.findall("joint"):
        if not joint.get("name"):
            raise InputError(source, "joint", "a <joint> without a name attribute")
    for tag in ("joint", "link"):
        seen: set[str] = set()
        for element in root.findall(tag):
            name = element.get("name")
            if name in seen:
                raise InputError(
                    source, tag, f"two <{tag}> elements named {name!r}: expected unique names"
                )
            seen.add(name)
    _check_numbers(root, source)
    del root, raw  # yourdfpy parses the text again: never hold two trees of a large file
    logger = logging.getLogger("yourdfpy")
    level = logger.level
    logger.setLevel(logging.CRITICAL)
    try:
        return yourdfpy.URDF.load(
            io.BytesIO(text),
            build_scene_graph=False,
            build_collision_scene_graph=False,
            load_meshes=False,
            load_collision_meshes=False,
        )
    except (KeyError, ValueError, TypeError, AttributeError, IndexError) as exc:
        raise InputError(source, None, f"cannot read as URDF: {type(exc).__name__} {exc}") from None
    finally:
        logger.setLevel(level)


#: The numeric attributes checked before yourdfpy reads them (it takes any count and any
#: spelling Python's ``float`` takes): element → attribute → how many numbers.
_NUMBERS = {
    "origin": {"xyz": 3, "rpy": 3},
    "axis": {"xyz": 3},
    "limit": {"lower": 1, "upper": 1, "effort": 1, "velocity": 1},
    "mass": {"value": 1},
    "inertia": dict.fromkeys(("ixx", "iyy", "izz", "ixy", "ixz", "iyz"), 1),
}


def _check_numbers(root: Any, source: str) -> None:
    """Every ``<origin xyz rpy>``, ``<axis xyz>``, ``<limit>``, ``<mass>`` and ``<inertia>``
    value of the URDF tree ``root``: exactly as many finite plain decimals as the attribute
    takes (3 for a vector), else an InputError naming the element and its joint or link."""
    for element in root.iter(*_NUMBERS):
        for attribute, count in _NUMBERS[element.tag].items():
            text = element.get(attribute)
            if text is None:
                continue
            try:
                values = [decimal(part) for part in text.split()]
            except ValueError:
                values = None
            if values is not None and len(values) == count and all(map(math.isfinite, values)):
                continue
            inner, owner = [element.tag], None
            for above in element.iterancestors():
                if above.tag in ("joint", "link", "robot"):
                    owner = above if above.tag != "robot" else None
                    break
                inner.append(str(above.tag))
            where = "".join(f"<{tag}>" for tag in reversed(inner[1:]))
            where += f"<{element.tag} {attribute}>"
            if owner is not None:
                where = f"{owner.tag} {owner.get('name')!r}: {where}"
            what = f"{count} finite numbers" if count > 1 else "a finite number"
            shown = text if len(text) <= 40 else text[:40] + "..."
            raise InputError(source, where, f"expected {what} (plain decimals), got {shown!r}")


MAX_DEVIATION_MM = 1e-3
MAX_DEVIATION_RAD = 1e-6
"""Largest difference between a converted DH model and its URDF chain that is taken (frames
and TCP at eight configurations); more, and the file is refused rather than mis-modelled."""
#: How far a DH model may move the frames when it takes nearly parallel axes (within
#: ``chain.NEAR_PARALLEL``) as parallel, the chain's exact model failing: mm and rad.
SNAPPED_DEVIATION_MM = 0.1
SNAPPED_DEVIATION_RAD = 1e-3
MAX_LIMIT_RAD = 4.0 * math.pi
"""Largest joint limit taken, radians (two turns): beyond it the file most likely gives
degrees."""


def _only(candidates: set[str], source: str, key: str, kind: str, which: str) -> str:
    """The one link of ``candidates`` (the file's root or end links), for a ``key`` not given."""
    if len(candidates) != 1:
        raise InputError(
            source, key, f"missing: the file has {len(candidates)} {kind} links "
            f"({_names(sorted(candidates))}); name the chain's {which} link"
        )  # fmt: skip
    return next(iter(candidates))


def _revolute_limits(lim: Any, source: str, where: str) -> tuple[float, float]:
    """``(lower, upper)`` of a revolute joint's ``<limit>``, radians, checked."""
    if lim is None or lim.lower is None or lim.upper is None:
        raise InputError(source, where, "missing <limit lower upper> (radians)")
    lo, hi = float(lim.lower), float(lim.upper)
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise InputError(
            source, where, f"expected finite limits with lower < upper, got {lo:g}, {hi:g}"
        )
    if max(abs(lo), abs(hi)) > MAX_LIMIT_RAD:
        raise InputError(
            source, where, f"limits {lo:g}, {hi:g} are more than two turns: URDF limits are "
            "radians (degrees written by mistake?)"
        )  # fmt: skip
    return lo, hi


def read_urdf_chain(
    path: str | Path,
    base_link: str | None = None,
    tip_link: str | None = None,
    *,
    xacro_args: Mapping[str, str] | None = None,
    packages: Sequence[str | Path] = (),
) -> UrdfChain:
    """The chain of six revolute joints from ``base_link`` to ``tip_link``.

    ``tip_link`` defaults to the end link ``tool0`` (the ROS-Industrial convention), or the
    one end link named ``<prefix>tool0``, else to the only end link; ``base_link`` to the
    root link. A ``base_link`` off the path from the root to ``tip_link`` (such as
    ROS-Industrial's ``base``, a child of ``base_link``) is taken when only fixed joints lead
    from it up to that path. A xacro file
    (by content, whatever its name) is expanded first with ``xacro_args`` and the ROS
    packages found below ``packages`` (see :func:`stiffmap.model.ros.expand_xacro`). Fixed
    joints fold into the neighbouring transforms; a continuous joint is a revolute joint
    without limits (``(−inf, inf)``; the IK takes its angle modulo 2π); a prismatic, floating
    or planar joint, a revolute joint without limits, or a number of revolute and continuous
    joints other than six is an InputError naming the file and the joint."""
    path = Path(path)
    source = display_name(path)
    model = _load(path, source, xacro_args, packages).robot
    links = {link.name for link in model.links}
    by_child: dict[str, Any] = {}
    for j in model.joints:
        if j.child in by_child:  # a tree has one parent joint per link
            raise InputError(
                source, f"joint {j.name!r}", f"link {j.child!r} is already the child of joint "
                f"{by_child[j.child].name!r}: expected a tree of links"
            )  # fmt: skip
        by_child[j.child] = j
    parents = {j.parent for j in model.joints}
    if base_link is None:
        base_link = _only(links - set(by_child), source, "base_link", "root", "first")
    if tip_link is None:
        ends = links - parents
        tools = {n for n in ends if n.endswith(TOOL_LINK)}  # tool0, or a prefixed one
        tools = {TOOL_LINK} if TOOL_LINK in tools else tools
        tip_link = _only(tools if len(tools) == 1 else ends, source, "tip_link", "end", "last")
    for key, link in (("base_link", base_link), ("tip_link", tip_link)):
        if link not in links:
            raise InputError(source, key, f"no link named {link!r} (links: {_names(links)})")
    above_tip, up_from_tip = _ancestors(tip_link, by_child, source)
    # Up from base_link to the root-to-tip path: fixed joints only, folded in inverted.
    above_base = set(_ancestors(base_link, by_child, source)[0]) - {base_link}
    pending = np.eye(4)
    link = base_link
    seen = {link}
    while link not in above_tip:
        joint = by_child.get(link)
        if joint is None or tip_link in above_base:
            raise InputError(
                source, "tip_link", f"link {tip_link!r} is not below base_link {base_link!r}"
            )
        if joint.type != "fixed":
            raise InputError(
                source, "base_link", f"the chain from {base_link!r} to {tip_link!r} runs "
                f"against {joint.type} joint {joint.name!r}: expected only fixed joints "
                f"between base_link and the arm (choose a link below {joint.name!r})"
            )  # fmt: skip
        if joint.parent in seen:
            raise InputError(source, f"joint {joint.name!r}", "closes a loop of links: "
                             "expected a tree of links")  # fmt: skip
        pending = pending @ np.linalg.inv(_origin(joint, source))
        link = joint.parent
        seen.add(link)
    path_joints = up_from_tip[: above_tip[link]][::-1]
    junction, T_base_junction = link, pending
    origins, axes, names, limits = [], [], [], []
    for joint in path_joints:  # ``pending``: fixed transforms since the last revolute joint
        where = f"joint {joint.name!r}"
        for end in (joint.parent, joint.child):
            if end not in links:
                raise InputError(source, where, f"names link {end!r}, which the file does not have")
        origin = _origin(joint, source)
        if joint.type == "fixed":
            pending = pending @ origin
            continue
        if joint.type not in ("revolute", "continuous"):
            raise InputError(
                source, where, f"type {joint.type!r}, expected revolute, continuous or fixed "
                "(a 6R arm)"
            )  # fmt: skip
        if joint.mimic is not None:
            raise InputError(source, where, "a mimic joint, expected an independent joint")
        axis = np.array(joint.axis, dtype=float).ravel()
        if not (axis.shape == (3,) and np.all(np.isfinite(axis)) and np.linalg.norm(axis) > 0):
            raise InputError(source, where, "expected a non-zero, finite <axis xyz> of 3 numbers")
        if joint.type == "continuous":  # no limits: its <limit> gives effort and velocity only
            lo, hi = -math.inf, math.inf
        else:
            lo, hi = _revolute_limits(joint.limit, source, where)
        origins.append(pending @ origin)
        pending = np.eye(4)
        axes.append(axis)
        names.append(joint.name)
        limits.append((lo, hi))
    if len(names) != 6:
        more = f" and {len(names) - _MAX_NAMES:,} more" if len(names) > _MAX_NAMES else ""
        listed = f" ({', '.join(names[:_MAX_NAMES])}{more})" if names else ""
        raise InputError(
            source, f"chain {base_link!r} -> {tip_link!r}",
            f"has {len(names)} revolute joints{listed}, expected 6",
        )  # fmt: skip
    chain = KinematicChain(
        origins=np.array(origins), axes=np.array(axes), tool=pending, joint_names=tuple(names)
    )
    placed = _placed_links(source, base_link, junction, T_base_junction, path_joints)
    visuals = _chain_visuals(model, path, packages, placed)
    fixed: dict[str, list[Any]] = {}
    for j in model.joints:
        if j.type == "fixed":
            fixed.setdefault(j.parent, []).append(j)
    links_by_name = {link.name: link for link in model.links}
    inertias, problem = chain_link_inertias(links_by_name, fixed, placed, source)
    return UrdfChain(
        chain, np.array(limits), model.name, base_link, tip_link, visuals, inertias, problem
    )


def _placed_links(
    source: str, base_link: str, junction: str, T_base_junction: NDArray[np.float64],
    path_joints: Sequence[Any],
) -> list[tuple[str, int, NDArray[np.float64]]]:  # fmt: skip
    """``base_link``, the link where the chain joins the path to the tip, and every link
    along ``path_joints``, each as ``(name, chain frame it rides on, T_body_link (4, 4) mm)``."""
    placed = [(base_link, 0, np.eye(4))]
    if junction != base_link:
        placed.append((junction, 0, T_base_junction))
    body, T = 0, T_base_junction
    for joint in path_joints:
        if joint.type == "fixed":
            T = T @ _origin(joint, source)
        else:
            body, T = body + 1, np.eye(4)
        placed.append((joint.child, body, T))
    return placed


def _chain_visuals(
    model: Any, path: Path, packages: Sequence[str | Path],
    placed: Sequence[tuple[str, int, NDArray[np.float64]]],
) -> tuple[LinkVisual, ...]:  # fmt: skip
    """The visual shapes of the ``placed`` links (:func:`_placed_links`), each on its chain
    frame."""
    links = {link.name: link for link in model.links}
    meshes = any(
        v.geometry.mesh is not None and str(v.geometry.mesh.filename).startswith("package://")
        for link in links.values() for v in (link.visuals or ())
    )  # fmt: skip
    found = find_packages(packages) if meshes and packages else {}
    folder = path.parent
    return tuple(
        shape
        for name, on, T_link in placed
        for shape in link_visuals(links[name], on, T_link, folder, found)
    )


def _origin(joint: Any, source: str) -> NDArray[np.float64]:
    """``(4, 4)`` parent link → joint frame of a URDF joint, translation in mm."""
    origin = np.eye(4) if joint.origin is None else np.array(joint.origin, dtype=float)
    origin[:3, 3] *= M_TO_MM
    if not np.all(np.isfinite(origin)):
        raise InputError(source, f"joint {joint.name!r}", "expected a finite <origin xyz rpy>")
    return origin


def _ancestors(tip: str, by_child: Mapping[str, Any], source: str) -> tuple[dict[str, int], list]:
    """Every link from ``tip`` up to the root → how many joints lie between it and ``tip``;
    and those joints from ``tip`` upward (linear in the number of links: the joints from a
    link ``l`` down to ``tip`` are ``up[: depth[l]][::-1]``)."""
    depth: dict[str, int] = {tip: 0}
    up: list[Any] = []
    link = tip
    while (joint := by_child.get(link)) is not None:
        if joint.parent in depth:
            raise InputError(source, f"joint {joint.name!r}", "closes a loop of links: "
                             "expected a tree of links")  # fmt: skip
        up.append(joint)
        link = joint.parent
        depth[link] = len(up)
    return depth, up


def joint_stiffness(
    values: Sequence[float] | Mapping[str, float],
    units: str,
    joint_names: Sequence[str],
    source: str,
    location: str = "stiffness",
) -> NDArray[np.float64]:
    """Joint stiffness ``(6,)`` in N·mm/rad from ``values`` in ``units`` (``"N*m/rad"`` or
    ``"N*mm/rad"``): six numbers in chain order, or a mapping joint name → value that covers
    every joint. ``source``/``location`` name the input in errors."""
    if units not in STIFFNESS_UNITS:
        raise InputError(
            source, "units", f"expected one of {', '.join(STIFFNESS_UNITS)}, got {units!r}"
        )
    fields = Fields({location: values}, source)
    if isinstance(values, Mapping):
        table = fields.subtable(location)
        assert table is not None
        table.reject_unknown(joint_names)
        missing = [n for n in joint_names if not table.has(n)]
        if missing:
            raise fields.error(
                location, f"no value for joint {missing[0]!r}; expected one for each of "
                f"{', '.join(joint_names)}"
            )  # fmt: skip
        out = [table.number(n, positive=True) for n in joint_names]
    else:
        out = fields.numbers(location, required=True, length=6, positive=True)
    k = np.array(out) * STIFFNESS_UNITS[units]
    if not np.all(np.isfinite(k)):
        raise fields.error(location, "expected finite numbers once converted")
    return k


def read_stiffness_file(
    path: str | Path, joint_names: Sequence[str]
) -> tuple[NDArray[np.float64], str]:
    """Joint stiffness ``(6,)`` N·mm/rad and its provenance from a TOML side file::

    units = "N*m/rad"                    # or "N*mm/rad"
    source = "identified by ..."         # optional; "placeholder ..." if not identified
    stiffness = [1.2e6, 1.1e6, 4.0e5, 9.0e4, 8.0e4, 5.0e4]   # chain order
    # or, by joint name:
    # [stiffness]
    # joint_a1 = 1.2e6 ...
    # [controller]                       # optional: see read_controller_coupling
    # j23_factor = 1.0
    """
    data = load_toml(path, "joint stiffness")
    source = display_name(path)
    top = Fields(data, source)
    top.reject_unknown({"units", "source", "stiffness", "controller"})
    units = top.string("units", required=True)
    if not top.has("stiffness"):
        raise top.error("stiffness", f"missing: one value per joint ({', '.join(joint_names)})")
    values = top.table["stiffness"]
    if not isinstance(values, Mapping | list):
        raise top.error("stiffness", "expected a list of six numbers or a table by joint name")
    k = joint_stiffness(values, units, joint_names, source)
    return k, top.string("source", f"given in {source}")


def read_controller_coupling(path: str | Path) -> NDArray[np.float64] | None:
    """``C (6, 6)`` of a stiffness side file's optional ``[controller]`` table, ``None``
    without one: the URDF joint values ``v = C · u`` of the controller's ``u``, with the rows
    of a robot file's ``[controller]`` (``j3 = { j2 = 1.0, j3 = 1.0 }``, or ``j23_factor = f``
    for ``v3 = u3 + f · u2``, ROS-Industrial's FANUC driver's ``J23_factor``)."""
    top = Fields(load_toml(path, "joint stiffness"), display_name(path))
    ctrl = top.subtable("controller")
    if ctrl is None:
        return None
    return coupling_matrix(ctrl, np.ones(6), [False] * 6)


def robot_from_urdf(
    path: str | Path,
    base_link: str | None = None,
    tip_link: str | None = None,
    *,
    stiffness: Sequence[float] | Mapping[str, float] | None = None,
    stiffness_units: str = "N*m/rad",
    stiffness_file: str | Path | None = None,
    tool: ArrayLike | None = None,
    home: ArrayLike | None = None,
    name: str | None = None,
    base: ArrayLike | None = None,
    xacro_args: Mapping[str, str] | None = None,
    packages: Sequence[str | Path] = (),
) -> Robot:
    """A robot from the serial chain of a URDF (or xacro) file between two links.

    Parameters
    ----------
    path
        The URDF file (read with yourdfpy; meshes are neither needed nor loaded), or a
        xacro file (told by its content), expanded with the ``xacro`` package.
    base_link, tip_link
        The chain's first and last link; default the file's root link, and ``tool0``
        (ROS-Industrial; or the one ``<prefix>tool0``) if the file has it, else its only
        end link. Six revolute joints
        must lie between them; fixed joints are folded into the neighbouring transforms,
        and what follows the last joint up to ``tip_link`` is the tool. A ``base_link``
        beside the arm (ROS-Industrial's ``base``) is taken when only fixed joints lead
        from it up to the arm.
    stiffness
        Joint stiffness, one value per joint in chain order or a mapping joint name →
        value, in ``stiffness_units`` (``"N*m/rad"`` or ``"N*mm/rad"``). URDF has none:
        give this or ``stiffness_file``.
    stiffness_file
        A TOML side file: ``units = "N*m/rad"``, ``stiffness = [...]`` (per joint) or a
        ``[stiffness]`` table by joint name, optional ``source`` (the provenance).
    tool
        ``(4, 4)`` extra transform ``tip_link`` → TCP, translation in mm (default identity).
    home
        ``(6,)`` home configuration as URDF joint values, radians, within the limits
        (default 0; for a joint whose limits exclude 0, the middle of its range, which
        the robot's notes name).
    name
        The robot's name (default the URDF's).
    base
        ``(4, 4)`` world → ``base_link`` transform (``T_world_base_link``), mm (default
        identity): where the robot stands.
    xacro_args
        Values of a xacro file's ``<xacro:arg>`` arguments, name → text.
    packages
        Folders searched for the ROS packages that a xacro file's ``$(find pkg)`` and
        ``package://pkg/`` includes name (see :func:`stiffmap.model.ros.find_packages`).

    Notes
    -----
    The URDF joint values are the controller's: ``controller_sign`` is −1 where the DH
    joint turns against the URDF axis, ``controller_offset`` is 0, and the limits and home
    are the URDF's. A side file's ``[controller]`` table (:func:`read_controller_coupling`)
    couples them instead: ``v = C · u``, so ``q = diag(sign) · C · u``; the URDF's limits and
    home are then read as controller values (as ROS-Industrial's FANUC packages give FANUC's
    motion ranges), checked as a robot file's coupled limits are. See
    :mod:`stiffmap.model.chain` for the DH conversion and the closed-form test.
    """
    source = display_name(Path(path))
    loaded = read_urdf_chain(path, base_link, tip_link, xacro_args=xacro_args, packages=packages)
    chain, visuals = loaded.chain, loaded.visuals
    if base is not None:  # world -> base_link, folded into joint 1's origin
        offset = np.asarray(base, dtype=float)
        if offset.shape != (4, 4) or not is_rigid(offset):
            raise InputError(
                "argument", "base", "expected a (4, 4) rigid transform (orthonormal rotation, "
                f"det +1, bottom row 0 0 0 1), got shape {offset.shape}"
            )  # fmt: skip
        origins = np.array(chain.origins)
        origins[0] = offset @ origins[0]
        chain = KinematicChain(origins, chain.axes, chain.tool, chain.joint_names)
        visuals = tuple(replace(v, T_body_shape=offset @ v.T_body_shape) if v.body == 0 else v
                        for v in visuals)  # fmt: skip
    if tool is not None:
        extra = np.asarray(tool, dtype=float)
        if extra.shape != (4, 4) or not is_rigid(extra):
            raise InputError(
                "argument", "tool", "expected a (4, 4) rigid transform (orthonormal rotation, "
                f"det +1, bottom row 0 0 0 1), got shape {extra.shape}"
            )  # fmt: skip
        chain = KinematicChain(chain.origins, chain.axes, chain.tool @ extra, chain.joint_names)
    names = chain.joint_names
    if stiffness is not None and stiffness_file is not None:
        raise InputError("argument", "stiffness", "expected stiffness or stiffness_file, not both")
    coupling = None
    if stiffness_file is not None:
        k, k_source = read_stiffness_file(stiffness_file, names)
        coupling = read_controller_coupling(stiffness_file)
    elif stiffness is not None:
        k = _stiffness_argument(stiffness, stiffness_units, names)
        k_source = "given with the robot"
    else:
        raise InputError(
            source, "stiffness", "missing: URDF has no joint stiffness; give a stiffness file "
            "or the values (N*m/rad), one per joint"
        )  # fmt: skip
    form = chain.to_dh()
    sign = form.sign
    lo, hi = sign * loaded.limits[:, 0], sign * loaded.limits[:, 1]
    limits = np.stack([np.minimum(lo, hi), np.maximum(lo, hi)], axis=1)
    M = None
    if coupling is not None:
        M = sign[:, None] * coupling
        couples = (M != 0) & ~np.eye(6, dtype=bool)
        if np.any(np.isinf(loaded.limits[:, 0]) & (couples.any(axis=0) | couples.any(axis=1))):
            raise InputError(display_name(stiffness_file), "controller",
                             "a continuous joint cannot be coupled")  # fmt: skip
        limits = interval_image(M, loaded.limits)
    moved: list[str] = []
    if home is None:  # 0, or the middle of the range of a joint whose limits exclude 0
        inside = (loaded.limits[:, 0] <= 0.0) & (loaded.limits[:, 1] >= 0.0)
        middle = np.where(np.isinf(loaded.limits), 0.0, loaded.limits).mean(axis=1)
        u_home = np.where(inside, 0.0, middle)  # a continuous joint is inside: 0
        moved = [f"{names[i]} {np.degrees(u_home[i]):g}°" for i in np.flatnonzero(~inside)]
    else:
        u_home = np.asarray(home, dtype=float).ravel()
        if u_home.shape != (6,) or not np.all(np.isfinite(u_home)):
            raise InputError("argument", "home", "expected 6 finite URDF joint values (radians)")
        if np.any((u_home < loaded.limits[:, 0]) | (u_home > loaded.limits[:, 1])):
            raise InputError("argument", "home", "expected URDF joint values within the limits")
    if form.closed_form:
        model = "ortho-parallel with a spherical wrist"
    elif offset_wrist_geometry(form.d, form.a, form.alpha) is not None:
        model = "offset wrist, axes 2-4 parallel"
    elif (ideal := near_ideal(form.d, form.a, form.alpha)) is not None:
        family = "ortho-parallel with a spherical wrist" if ideal.family == "opw" else (
            "offset wrist, axes 2-4 parallel")  # fmt: skip
        model = f"near-ideal {family}: its closed form polished on the true rows"
    else:
        model = "general 6R"
    notes = (
        f"DH rows, base and tool converted from the URDF chain ({model}); the URDF joint values "
        "are the controller values."
        if M is None
        else f"DH rows, base and tool converted from the URDF chain ({model}); the controller "
        f"values map to the URDF joint values by the [controller] table of "
        f"{display_name(stiffness_file)}; the URDF's limits and home are read as controller values."
    )
    if moved:
        notes += (
            " No home given and 0 lies outside the limits of some joints: home is the middle "
            f"of their range ({', '.join(moved)}, URDF values)."
        )
    if not (form.deviation_mm <= MAX_DEVIATION_MM and form.deviation_rad <= MAX_DEVIATION_RAD):
        exact = form
        pairs = ", ".join(f"axes {i} and {j} ({rad:.2g} rad from parallel)"
                          for i, j, rad in exact.near_parallel)  # fmt: skip
        form = chain.to_dh(snap_near_parallel=True)
        if not (exact.near_parallel and form.deviation_mm <= SNAPPED_DEVIATION_MM
                and form.deviation_rad <= SNAPPED_DEVIATION_RAD):  # fmt: skip
            raise InputError(
                source, f"chain {loaded.base_link!r} -> {loaded.tip_link!r}",
                f"no DH model within {MAX_DEVIATION_MM:g} mm of the chain (off by "
                f"{exact.deviation_mm:.3g} mm, {exact.deviation_rad:.3g} rad)"
                + (f": {pairs} put the common normal far away" if pairs else "")
                + "; write such axes exactly parallel",
            )  # fmt: skip
        notes += (
            f" No exact DH model ({exact.deviation_mm:.3g} mm off): {pairs} put their common "
            f"normal far away, so those axes are taken as parallel; frames move by up to "
            f"{form.deviation_mm:.3g} mm, {form.deviation_rad:.3g} rad."
        )
    elif form.deviation_mm > 1e-9 or form.deviation_rad > 1e-9:
        what = "Idealised to exact ortho-parallel geometry" if form.closed_form else "Converted"
        notes += (
            f" {what}: frames move by up to {form.deviation_mm:.3g} mm, "
            f"{form.deviation_rad:.3g} rad."
        )
    inertia = None
    if loaded.inertias is not None:  # chain frames F_i -> DH frames i, both on link i
        T_dh_chain = np.linalg.inv(form.fk(np.zeros(6), frames=True)[1:7])
        inertia = loaded.inertias.moved(T_dh_chain @ chain.fk(np.zeros(6), frames=True)[1:7])
    elif loaded.inertia_problem:
        notes += f" No link inertias: {loaded.inertia_problem}."
    return Robot(
        name=name or loaded.robot_name,
        d=form.d,
        a=form.a,
        alpha=form.alpha,
        theta_offset=form.theta_offset,
        tool=form.tool,
        joint_limits=limits,
        joint_stiffness=k,
        controller_sign=sign if M is None else np.sign(np.diag(M)),
        controller_offset=np.zeros(6),
        home=sign * u_home if M is None else M @ u_home,
        base=form.base,
        description=f"URDF {source}: {loaded.base_link} -> {loaded.tip_link}",
        source=source,
        notes=notes,
        stiffness_source=k_source,
        chain=chain,
        visuals=visuals,
        controller_matrix=M,
        controller_limits=None if M is None else loaded.limits,
        inertia=inertia,
    )


def _stiffness_argument(
    values: Sequence[float] | Mapping[str, float], units: str, names: Sequence[str]
) -> NDArray[np.float64]:
    if not isinstance(values, Mapping):
        values = list(values)  # Fields.numbers checks each entry, with a one-line error
    return joint_stiffness(values, units, names, "argument")
