"""The xacro expression evaluator (stiffmap.model.xacro_eval): the supported subset gives what
Python gives, everything else is refused in one line, every result is bounded before it is
built; and xacro files are told from URDF the way the xacro package tells them."""

from __future__ import annotations

import math
import time
from pathlib import Path

import pytest
import xacro
from lxml import etree

from stiffmap.errors import InputError
from stiffmap.model.ros import expand_xacro, xml_kind
from stiffmap.model.urdf import robot_from_urdf
from stiffmap.model.xacro_eval import Budget, Scope, XacroRefusal, evaluate

PROPERTIES = {"a": 2, "b": 0.5, "name": "arm", "limits": {"lower": -1.5, "upper": 2.0},
              "xs": [1, 2, 3], "flag": True}  # fmt: skip

#: expressions robot descriptions write, checked against Python's own evaluation in this test
SUPPORTED = [
    "1 + 2 * 3 - 4 / 5", "7 // 2", "7 % 3", "2 ** 10", "-a", "+b", "not flag", "~a",
    "a < 3 <= 3", "a == 2 and b != 1", "a > 5 or b", "'x' if a > 1 else 'y'",
    "pi / 2", "radians(90)", "degrees(pi)", "math.sin(pi / 6)", "cos(0)", "atan2(1, 1)",
    "sqrt(2)", "abs(-3)", "min(xs)", "max(1, 2, 3)", "round(2.567, 2)", "int('42')",
    "float('1.5')", "str(a) + name", "len(xs)", "sum(xs)", "sorted([3, 1, 2])",
    "list(range(3))", "bool(0)", "tuple(xs)", "dict(x=1, y=2)", "list(zip(xs, xs))",
    "xs[0]", "xs[-1]", "xs[1:]", "name[::-1]", "limits['upper'] - limits['lower']",
    "limits.upper", "[1, 2, a]", "(1, 2)", "{'k': a}", "'a' in name", "3 not in xs",
    "python.len(xs)", "python.abs(-1)", "True", "None is None", "1e-3 * 2", "0.1 + 0.2",
    "list(map(float, xs))", "'x' * 3", "[0] * 4", "divmod(7, 2)", "any(xs)", "all(xs)",
]  # fmt: skip

#: constructs refused, and a part of each refusal
REFUSED = {
    "__import__('os')": "the name '__import__' (double underscore)",
    "open('/etc/passwd')": "the name 'open' is not defined",
    "python.vars(python.type)": "no 'vars' in 'python'",
    "python.type(1)": "no 'type' in 'python'",
    "name.upper()": "attribute access 'upper' on a value of type 'str'",
    "xs.__class__": "the attribute '__class__' (underscore)",
    "(lambda: 1)()": "a lambda is not supported",
    "[x for x in xs]": "a comprehension is not supported",
    "f'{a}'": "an f-string is not supported",
    "'%s' % a": "'%' formatting of a string",
    "{1, 2}": "a set is not supported",
    "(y := 1)": "an assignment expression is not supported",
    "getattr(xs, 'x')": "the name 'getattr' is not defined",
    "eval('1')": "the name 'eval' is not defined",
    "math.factorial(100000)": "no 'factorial' in 'math'",
    "sin": "a function or namespace used as a value",
    "str(math)": "a function or namespace used as a value",
    "sorted(xs, key=abs)": "a function or namespace used as a value",
    "list(map(open, xs))": "the name 'open' is not defined",
    "math": "a function or namespace used as a value",
    "1 +": "not an expression",
    "undefined_name": "the name 'undefined_name' is not defined",
    "1 / 0": "ZeroDivisionError: division by zero",
    "'x' * (4 * 10**9)": "a repetition of 1 characters or items 4,000,000,000 times",
    "[0] * 10**7": "characters or items 10,000,000 times (more than 1,048,576, the limit)",
    "10**10**8": "an integer power of more than 4096 bits",
    "2 ** 5000": "an integer power of more than 4096 bits",
    "1 << 10**6": "an integer of more than 4096 bits",
    "range(10**12)": "a range of 1,000,000,000,000 items",
    "round(1, -10**9)": "round() to -1000000000 digits",
    "b'x'": "the literal b'x'",
    "1j": "the literal 1j",
}


def _lookup(name: str):
    return PROPERTIES[name]


@pytest.mark.parametrize("text", SUPPORTED)
def test_the_supported_subset_gives_what_python_gives(text: str) -> None:
    scope = {**vars(math), "xs": [1, 2, 3], **PROPERTIES}
    helpers = (abs, min, max, round, int, float, str, len, sum, sorted, range, bool, tuple,
               dict, zip, list, map, divmod, any, all)  # fmt: skip
    scope.update({f.__name__: f for f in helpers})
    scope["python"] = type("P", (), {"len": staticmethod(len), "abs": staticmethod(abs)})
    scope["math"] = math
    scope["limits"] = type("D", (dict,), {"__getattr__": dict.__getitem__})(PROPERTIES["limits"])
    want = eval(text, {"__builtins__": {}}, scope)  # the independent route: Python itself
    got = evaluate(text, _lookup)
    assert got == want and type(got) is type(want)


@pytest.mark.parametrize("text", list(REFUSED))
def test_everything_else_is_refused_in_one_line_at_once(text: str) -> None:
    start = time.perf_counter()
    with pytest.raises(XacroRefusal) as info:
        evaluate(text, _lookup)
    assert time.perf_counter() - start < 5.0  # refused before the result is built
    assert REFUSED[text] in str(info.value)
    assert len(str(info.value).splitlines()) == 1


def test_properties_win_over_the_built_in_names_and_scopes_read_by_attribute() -> None:
    assert evaluate("pi", lambda n: {"pi": 3}[n]) == 3
    ns = Scope("ns", {"k": 7}.__getitem__)
    assert evaluate("ns.k * 2", lambda n: {"ns": ns}[n]) == 14
    with pytest.raises(XacroRefusal, match="no 'missing' in 'ns'"):
        evaluate("ns.missing", lambda n: {"ns": ns}[n])


def test_the_step_budget_is_shared_by_the_evaluations_of_one_expansion() -> None:
    budget = Budget(100)
    evaluate("1 + 1", _lookup, budget=budget)
    assert budget.left < 100
    with pytest.raises(XacroRefusal, match="steps"):
        for _ in range(100):
            evaluate("1 + 2 + 3 + 4", _lookup, budget=budget)


_MACRO = '<xacro:macro name="m"><link name="made"/></xacro:macro><xacro:m/>'


@pytest.mark.parametrize(
    "declaration, prefix",
    [('xmlns:xacro="http://www.ros.org/wiki/xacro"', "xacro"),
     ('xmlns:xacro="http://wiki.ros.org/xacro"', "xacro"),
     ('xmlns:xacro="http://wiki.ros.org/xacro/"', "xacro"),
     ('xmlns:xacro="http://ros.org/wiki/xacro"', "xacro"),
     ('xmlns:xacro="http://example.com/anything"', "xacro"),
     ('xmlns:x="http://www.ros.org/wiki/xacro"', "x")],
)  # fmt: skip
def test_a_file_is_xacro_exactly_when_the_xacro_package_processes_it(
    declaration: str, prefix: str, tmp_path: Path
) -> None:
    """Asked of the xacro package itself (a file without expressions, so its own evaluator
    is never reached): the macro is expanded (its definition gone) exactly when xml_kind says
    xacro."""
    body = _MACRO.replace("xacro:", f"{prefix}:")
    path = tmp_path / "arm.xml"
    path.write_text(f'<robot name="r" {declaration}>{body}<link name="base_link"/></robot>')
    try:
        xacro.init_stacks(None)
        processed = "macro" not in xacro.process_file(str(path), verbosity=0).toxml()
    except Exception:  # xacro fails on it: still its own file kind
        processed = True
    finally:
        xacro.init_stacks(None)
    kind = xml_kind(etree.fromstring(path.read_bytes()))
    assert kind == ("xacro" if processed else "urdf")
    assert processed == (prefix == "xacro")


def test_undeclared_xacro_elements_are_taken_as_xacro_and_xacro_says_what_is_wrong(
    tmp_path: Path,
) -> None:
    path = tmp_path / "arm.urdf"
    path.write_text(f'<robot name="r">{_MACRO}<link name="base_link"/></robot>')
    with pytest.raises(InputError) as info:
        robot_from_urdf(path, stiffness=[1.0] * 6)
    assert str(info.value) == f"{path}: cannot expand as xacro: unbound prefix: line 1, column 16"


def test_a_file_neither_urdf_nor_xacro_names_its_root(tmp_path: Path) -> None:
    path = tmp_path / "launch.xml"
    path.write_text('<launch><node name="x"/></launch>')
    with pytest.raises(InputError) as info:
        robot_from_urdf(path, stiffness=[1.0] * 6)
    assert str(info.value) == (
        f"{path}: root element <launch>, expected <robot> (neither URDF nor xacro)"
    )


def test_a_kuka_file_with_the_wiki_spelling_is_expanded(tmp_path: Path) -> None:
    """The issue-27 case: KUKA's spelling was read as plain URDF (0 root links)."""
    vendor = Path(__file__).parents[1] / "data" / "vendor"
    top = vendor / "kuka_kr10_support" / "urdf" / "kr10r1100sixx.xacro"
    assert 'xmlns:xacro="http://wiki.ros.org/xacro"' in top.read_text()
    assert '<joint name="joint_a6" type="revolute">' in expand_xacro(top, packages=[vendor])


def test_eval_substitutions_see_the_arguments_as_xacro_does(tmp_path: Path) -> None:
    """``$(eval)`` reads the xacro arguments (typed as xacro types them); the expected names
    are what the xacro 2.2.0 command wrote for this file."""
    path = tmp_path / "arm.xacro"
    path.write_text(
        '<robot name="r" xmlns:xacro="http://wiki.ros.org/xacro"><xacro:arg name="n" '
        'default="abc"/><xacro:arg name="k" default="21"/>'
        "<link name=\"$(eval k * 2 + 1 if n == 'abc' else 0)\"/>"
        '<link name="${3 * 0.1}_$(eval true and k > 20)_$(arg n)"/></robot>'
    )
    text = expand_xacro(path)
    assert '<link name="43"/><link name="0.30000000000000004_True_abc"/>' in text
    assert '<link name="0"/>' in expand_xacro(path, {"n": "x", "k": "1"})
