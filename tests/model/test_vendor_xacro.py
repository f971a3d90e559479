"""The vendors' own description files (tests/data/vendor, see its README): every top-level
xacro expands with stiffmap's evaluator to what the xacro package itself wrote, without
Python's ``eval``; every arm loads and matches a NumPy chain read from the expected URDF."""

from __future__ import annotations

import ast
import builtins
import sys
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from stiffmap.model.ros import expand_xacro, xml_kind
from stiffmap.model.urdf import robot_from_urdf

VENDOR = Path(__file__).parent.parent / "data" / "vendor"
K_NM = [1.0e6, 1.0e6, 5.0e5, 1.0e5, 1.0e5, 5.0e4]  # N·m/rad, test values

#: (top-level xacro, expected URDF, xacro arguments, the xacro namespace URI it declares)
ARMS = {
    "kuka-kr10r1100sixx": ("kuka_kr10_support/urdf/kr10r1100sixx.xacro", "kr10r1100sixx", {},
                           "http://wiki.ros.org/xacro"),
    "fanuc-cr7ia": ("fanuc_cr7ia_support/urdf/cr7ia.xacro", "cr7ia", {},
                    "http://wiki.ros.org/xacro"),
    "staubli-rx160": ("staubli_rx160_support/urdf/rx160.xacro", "rx160", {},
                      "http://wiki.ros.org/xacro"),
    "abb-irb1200-5-90": ("abb_irb1200_support/urdf/irb1200_5_90.xacro", "irb1200_5_90", {},
                         "http://ros.org/wiki/xacro"),
    "ur5e": ("ur_description/urdf/ur.urdf.xacro", "ur5e", {"ur_type": "ur5e", "name": "ur5e"},
             "http://wiki.ros.org/xacro"),
    "kawasaki-rs007n": ("khi_rs_description/urdf/rs007n.urdf.xacro", "rs007n", {},
                        "http://ros.org/wiki/xacro"),
    "techman-tm5-900": ("tm_description/xacro/tm5-900.urdf.xacro", "tm5-900", {},
                        "http://www.ros.org/wiki/xacro"),
    "kinova-gen3-6dof": ("kortex_description/robots/gen3.xacro", "gen3_6dof", {"dof": "6"},
                         "http://ros.org/wiki/xacro"),
    "doosan-m1013": ("dsr_description2/xacro/m1013.urdf.xacro", "m1013", {},
                     "http://www.ros.org/wiki/xacro"),
    "ur3e": ("ur_description/urdf/ur.urdf.xacro", "ur3e", {"ur_type": "ur3e", "name": "ur3e"},
             "http://wiki.ros.org/xacro"),
    "kuka-kr6r900sixx": ("kuka_kr6_support/urdf/kr6r900sixx.xacro", "kr6r900sixx", {},
                         "http://wiki.ros.org/xacro"),
    "fanuc-lrmate200id": ("fanuc_lrmate200id_support/urdf/lrmate200id.xacro", "lrmate200id",
                          {}, "http://wiki.ros.org/xacro"),
    "abb-irb120-3-58": ("abb_irb120_support/urdf/irb120_3_58.xacro", "irb120_3_58", {},
                        "http://ros.org/wiki/xacro"),
    "fanuc-crx10ial": ("fanuc_crx10ia_support/urdf/crx10ial.xacro", "crx10ial", {},
                       "http://wiki.ros.org/xacro"),
}  # fmt: skip


def _paths(key: str) -> tuple[Path, Path, dict[str, str]]:
    top, name, args, _ = ARMS[key]
    return VENDOR / top, (VENDOR / top).parent / f"{name}.expected.urdf", args


def _canonical(element: etree._Element) -> tuple:
    """An element as nested tuples: tag, sorted attributes, stripped text, children (no
    comments, no whitespace-only text)."""
    children = [c for c in element if isinstance(c.tag, str)]
    text = (element.text or "").strip()
    return (element.tag, tuple(sorted(element.attrib.items())), text,
            tuple(_canonical(c) for c in children))  # fmt: skip


def _parse(text: bytes) -> etree._Element:
    return etree.fromstring(text, etree.XMLParser(remove_comments=True))


@pytest.fixture
def no_python_eval(monkeypatch: pytest.MonkeyPatch) -> None:
    """Python's ``eval``, ``exec`` and ``compile`` (but to a syntax tree, what
    :func:`ast.parse` does) fail for the duration of the test when called from xacro's or
    stiffmap's code (the standard library's own uses, such as ``namedtuple``, pass)."""
    originals = {n: getattr(builtins, n) for n in ("eval", "exec", "compile")}

    def guard(name: str):
        def guarded(*args, **kwargs):
            frame = sys._getframe(1)
            caller = frame.f_globals.get("__name__", "")
            if name != "compile" and len(args) == 1 and not kwargs:  # the caller's scope
                args = (args[0], frame.f_globals, frame.f_locals)
            tree_only = name == "compile" and (
                (len(args) > 3 and args[3] & ast.PyCF_ONLY_AST)
                or kwargs.get("flags", 0) & ast.PyCF_ONLY_AST
            )
            if caller.split(".")[0] in ("xacro", "stiffmap") and not tree_only:
                raise AssertionError(f"Python's {name} called from {caller}")
            return originals[name](*args, **kwargs)

        return guarded

    for name in originals:
        monkeypatch.setattr(builtins, name, guard(name))


def test_the_guard_catches_xacros_own_eval(no_python_eval: None) -> None:
    """The guard above does catch xacro's evaluation (the control of the tests below)."""
    import xacro

    with pytest.raises(AssertionError, match="called from xacro"):
        xacro.safe_eval("1 + 1", {})


@pytest.mark.parametrize("key", list(ARMS))
def test_the_vendor_xacro_expands_to_what_xacro_writes_without_pythons_eval(
    key: str, no_python_eval: None
) -> None:
    top, expected, args = _paths(key)
    assert ARMS[key][3] in top.read_text()  # the namespace spelling this arm tests
    assert xml_kind(_parse(top.read_bytes())) == "xacro"
    ours = expand_xacro(top, args, packages=[VENDOR])
    ours = ours.replace(str(VENDOR.resolve()) + "/", "")  # as make_expected.py: no local path
    assert _canonical(_parse(ours.encode())) == _canonical(_parse(expected.read_bytes()))


def test_the_canonical_form_sees_a_changed_number() -> None:
    """The comparison above can fail: one digit changed in the expected URDF is a difference."""
    _, expected, _ = _paths("kuka-kr10r1100sixx")
    text = expected.read_bytes()
    changed = text.replace(b'rpy="0 1.5707963267948966 0"', b'rpy="0 1.5707963267948967 0"')
    assert changed != text
    assert _canonical(_parse(changed)) != _canonical(_parse(text))


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])  # fmt: skip


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    x, y, z = axis / np.linalg.norm(axis)
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)


def _numpy_fk(urdf: etree._Element, base: str, tip: str, q: np.ndarray) -> np.ndarray:
    """T_base_tip (mm) of the expected URDF's joints from ``base`` to ``tip`` at the values
    ``q`` (radians) of its revolute joints in chain order."""
    by_child = {j.find("child").get("link"): j for j in urdf.findall("joint")}
    chain = []
    link = tip
    while link != base:
        joint = by_child[link]
        chain.append(joint)
        link = joint.find("parent").get("link")
    T = np.eye(4)
    values = iter(q)
    for joint in reversed(chain):
        origin = joint.find("origin")
        xyz = [
            float(v)
            for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()
        ]
        rpy = [
            float(v)
            for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()
        ]
        step = np.eye(4)
        step[:3, :3] = _rpy(*rpy)
        step[:3, 3] = np.array(xyz) * 1000.0
        T = T @ step
        if joint.get("type") in ("revolute", "continuous"):
            axis_element = joint.find("axis")
            axis = np.array([float(v) for v in axis_element.get("xyz").split()])
            turn = np.eye(4)
            turn[:3, :3] = _axis_angle(axis, next(values))
            T = T @ turn
    return T


@pytest.mark.parametrize("key", ARMS)
def test_each_vendor_arm_loads_and_matches_a_numpy_chain_of_the_expected_urdf(
    key: str, no_python_eval: None
) -> None:
    top, expected, args = _paths(key)
    robot = robot_from_urdf(top, xacro_args=args, packages=[VENDOR], stiffness=K_NM)
    base, tip = robot.description.split(": ")[-1].split(" -> ")
    urdf = _parse(expected.read_bytes())
    lo, hi = np.clip(robot.joint_limits.T, -np.pi, np.pi)  # continuous joints: one turn
    u = np.random.default_rng(3).uniform(lo, hi, size=(30, 6))
    q_urdf = u * robot.controller_sign  # URDF joint values are the controller's
    want = np.array([_numpy_fk(urdf, base, tip, q) for q in q_urdf])
    got = robot.chain.fk(q_urdf)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-6)
