"""Fuzzing the four readers: any input parses, or fails with InputError and a one-line message.

Readers: ``Robot.from_file`` (robot TOML), ``load_study`` (study TOML, which also reads the robot,
G-code and CSV files it names), ``read_gcode`` and ``read_points_csv``. Inputs: random bytes;
mutations of the valid files in ``tests/data/bad/seeds/`` (bytes deleted, inserted or replaced,
lines duplicated or dropped, numbers swapped for nan, inf, 1e999, huge, negative or strings);
and, for the TOML files, the parsed seed with one value swapped for one of a wrong type, a key
dropped or an unknown key added. Hypothesis runs derandomized (seeded) with bounded examples.

What a parse must give is checked as well: finite numbers, coordinates within ±1e9 mm, unit
directions, turning points inside the path. An error must be an InputError whose message is one
printable line that starts with the name of a file of the fuzzing folder.
"""

from __future__ import annotations

import math
import re
import shutil
import tomllib
import unicodedata
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import stiffmap
from stiffmap.errors import InputError
from stiffmap.paths.toolpath import MAX_COORDINATE_MM

SEEDS = Path(__file__).parents[1] / "data" / "bad" / "seeds"
SEED = {kind: (SEEDS / name).read_bytes() for kind, name in [
    ("robot", "robot.toml"), ("study", "study.toml"), ("gcode", "part.gcode"),
    ("csv", "points.csv"), ("study-beyond", "study-beyond.toml"),
]}  # fmt: skip
FILE_NAME = {"robot": "fuzz-robot.toml", "study": "fuzz-study.toml", "gcode": "fuzz.gcode",
             "csv": "fuzz.csv", "study-beyond": "fuzz-study-beyond.toml"}  # fmt: skip
READERS: dict[str, Callable[[Path], Any]] = {
    "robot": stiffmap.Robot.from_file,
    "study": stiffmap.load_study,
    "study-beyond": stiffmap.load_study,
    "gcode": stiffmap.read_gcode,
    "csv": stiffmap.read_points_csv,
}
pytestmark = pytest.mark.timeout(900, method="thread")  # stops a hang only, never a speed claim

FUZZ = settings(
    max_examples=100,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

NASTY_NUMBERS = [
    b"nan", b"-nan", b"inf", b"-inf", b"+inf", b"1e999", b"-1e999", b"1e308", b"-1.7e308",
    b"9" * 400, b"-" + b"9" * 320, b"1e-320", b"-1", b"-0", b"0", b"0.0", b"1e9", b"1e10",
    b"123456789012345678901234567890", b'"abc"', b"'1.5'", b"true", b"[]", b"{}", b"[1, 2]",
    b"1_000", b"0x1F", b"0o17", b"1979-05-27", b"", b"1e", b".", b"--1", b"1.2.3",
]  # fmt: skip
NUMBER = re.compile(rb"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


# ---------------------------------------------------------------------------- checks
def assert_input_error(exc: InputError, folder: Path) -> None:
    """The message is one line (no control character, no line break) naming a file of
    ``folder``, of sensible length."""
    message = str(exc)
    assert isinstance(exc, ValueError)
    assert message == message.strip() and message
    assert "\n" not in message and "\r" not in message
    assert len(message.splitlines()) == 1, message
    assert not any(unicodedata.category(c) in ("Cc", "Zl", "Zp") for c in message), repr(message)
    assert message.startswith(str(folder)), message
    assert len(message) < 600, message
    assert exc.problem and exc.problem in message


def assert_robot(robot: stiffmap.Robot) -> None:
    for name in ("d", "a", "alpha", "theta_offset", "tool", "joint_limits", "joint_stiffness",
                 "controller_sign", "controller_offset", "home"):  # fmt: skip
        assert np.all(np.isfinite(getattr(robot, name))), name
    assert np.all(robot.joint_limits[:, 0] < robot.joint_limits[:, 1])
    assert np.all(robot.joint_stiffness > 0)
    assert robot.within_limits(robot.home)


def assert_toolpath(path: stiffmap.Toolpath) -> None:
    n = len(path.points)
    assert n >= 2 and path.n_turning >= 2
    assert np.all(np.isfinite(path.points))
    assert np.all(np.abs(path.points) <= MAX_COORDINATE_MM)
    assert np.all(np.isfinite(path.travel))
    assert path.run_starts[0] == 0 and np.all(np.diff(path.run_starts) > 0)
    assert path.run_starts[-1] < n
    assert np.all(np.diff(path.turning_index) > 0)
    assert 0 <= path.turning_index[0] and path.turning_index[-1] < n
    for d in (path.direction_before, path.direction_after):
        np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, atol=1e-9)
    if path.tool_axis is not None:
        np.testing.assert_allclose(np.linalg.norm(path.tool_axis, axis=1), 1.0, atol=1e-6)


def assert_study(study: Any) -> None:
    assert_robot(study.robot)
    assert study.cases
    for case in study.cases:
        assert_toolpath(case.path)
        assert case.positions.ndim == 2 and case.positions.shape[1] == 3
        assert len(case.positions) >= 1 and np.all(np.isfinite(case.positions))
        assert len(case.angles_deg) >= 1 and np.all(np.isfinite(case.angles_deg))
        for pair in (case.bounds.x, case.bounds.y, case.bounds.z, case.bounds.angle):
            assert pair is None or (np.all(np.isfinite(pair)) and pair[0] <= pair[1])
    for choice in study.others:
        assert_robot(choice.robot)
    angles = study.tool_axis.angles_deg
    assert 1 <= len(angles) <= 3601 and np.all(np.isfinite(angles))
    assert study.optimiser.maxiter >= 1 and study.optimiser.popsize >= 5


CHECK_RESULT = {
    "robot": assert_robot,
    "study": assert_study,
    "study-beyond": assert_study,
    "gcode": assert_toolpath,
    "csv": assert_toolpath,
}


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder holding the seeds, so a fuzzed study finds the files it names."""
    path = tmp_path_factory.mktemp("fuzz")
    for seed in SEEDS.iterdir():
        shutil.copy(seed, path / seed.name)
    return path


def run_reader(kind: str, data: bytes, folder: Path) -> str:
    """Feed ``data`` to a reader; return "parsed" or "error"; fail on anything else."""
    path = folder / FILE_NAME[kind]
    path.write_bytes(data)
    try:
        result = READERS[kind](path)
    except InputError as exc:
        outcome = "error"
        assert_input_error(exc, folder)
    else:
        outcome = "parsed"
        CHECK_RESULT[kind](result)
    return outcome


# ---------------------------------------------------------------------------- strategies
@st.composite
def mutated(draw: st.DrawFn, seed: bytes) -> bytes:
    """``seed`` with one to four byte-, line- or number-level mutations."""
    data = bytearray(seed)
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["delete", "insert", "replace", "dup", "drop", "number"]))
        at = draw(st.integers(0, max(len(data) - 1, 0)))
        if op == "delete":
            del data[at : at + draw(st.integers(1, 16))]
        elif op == "insert":
            data[at:at] = draw(st.binary(min_size=1, max_size=16))
        elif op == "replace":
            data[at : at + 1] = draw(st.binary(min_size=1, max_size=1))
        elif op in ("dup", "drop"):
            lines = bytes(data).splitlines(keepends=True)
            if lines:
                k = draw(st.integers(0, len(lines) - 1))
                lines[k : k + 1] = [lines[k]] * 2 if op == "dup" else []
                data = bytearray(b"".join(lines))
        else:
            spans = [m.span() for m in NUMBER.finditer(data)]
            if spans:
                a, b = draw(st.sampled_from(spans))
                data[a:b] = draw(st.sampled_from(NASTY_NUMBERS))
    return bytes(data)


TOML_VALUES = st.one_of(
    st.integers(-(2**70), 2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.booleans(),
    st.datetimes(),
    st.lists(st.one_of(st.integers(-5, 5), st.floats(-1e3, 1e3), st.text(max_size=3)), max_size=4),
    st.dictionaries(st.text(max_size=6), st.integers(-5, 5), max_size=2),
    st.sampled_from([float("nan"), float("inf"), -float("inf"), 1e308, -1e308, 10**400, -1, 0]),
)


def _paths(tree: Any, prefix: tuple = ()) -> list[tuple]:
    """Key paths of every value in a parsed TOML document (tables and arrays included)."""
    out = []
    items = tree.items() if isinstance(tree, dict) else enumerate(tree)
    for key, value in items:
        out.append((*prefix, key))
        if isinstance(value, dict | list):
            out.extend(_paths(value, (*prefix, key)))
    return out


@st.composite
def wrong_types(draw: st.DrawFn, seed: bytes) -> bytes:
    """The parsed ``seed`` with one value replaced, one key dropped or one unknown key added."""
    doc = tomllib.loads(seed.decode())
    path = draw(st.sampled_from(_paths(doc)))
    parent = doc
    for key in path[:-1]:
        parent = parent[key]
    op = draw(st.sampled_from(["replace", "replace", "drop", "unknown"]))
    if op == "replace":
        parent[path[-1]] = draw(TOML_VALUES)
    elif op == "drop":
        del parent[path[-1]]
    else:
        target = parent[path[-1]] if isinstance(parent[path[-1]], dict) else parent
        if isinstance(target, dict):
            target[draw(st.text(min_size=1, max_size=10))] = draw(TOML_VALUES)
    try:
        return tomli_w.dumps(doc).encode()
    except (TypeError, ValueError):  # a value tomli_w cannot write, e.g. an int beyond 64 bits
        return seed.replace(b"1070.0", str(draw(TOML_VALUES)).encode())


# ---------------------------------------------------------------------------- the seeds
@pytest.mark.parametrize("kind", READERS)
def test_seeds_parse(kind: str, folder: Path) -> None:
    assert run_reader(kind, SEED[kind], folder) == "parsed"


# ---------------------------------------------------------------------------- random bytes
@pytest.mark.parametrize("kind", READERS)
@FUZZ
@given(data=st.binary(max_size=2048))
def test_random_bytes(kind: str, data: bytes, folder: Path) -> None:
    assert run_reader(kind, data, folder) in ("parsed", "error")


@pytest.mark.parametrize("kind", READERS)
@FUZZ
@given(text=st.text(max_size=400))
def test_random_text(kind: str, text: str, folder: Path) -> None:
    assert run_reader(kind, text.encode("utf-8", "surrogatepass"), folder) in ("parsed", "error")


# ---------------------------------------------------------------------------- mutated files
@pytest.mark.parametrize("kind", READERS)
@settings(FUZZ, max_examples=200)
@given(data=st.data())
def test_mutated_valid_files(kind: str, data: st.DataObject, folder: Path) -> None:
    assert run_reader(kind, data.draw(mutated(SEED[kind])), folder) in ("parsed", "error")


@pytest.mark.parametrize("kind", ["robot", "study", "study-beyond"])
@settings(FUZZ, max_examples=150)
@given(data=st.data())
def test_toml_with_wrong_types(kind: str, data: st.DataObject, folder: Path) -> None:
    assert run_reader(kind, data.draw(wrong_types(SEED[kind])), folder) in ("parsed", "error")


@pytest.mark.parametrize("kind", ["gcode", "csv"])
@FUZZ
@given(
    rows=st.lists(
        st.lists(
            st.one_of(
                st.floats(allow_nan=True, allow_infinity=True).map(repr),
                st.sampled_from([x.decode() for x in NASTY_NUMBERS]),
            ),
            min_size=1,
            max_size=4,
        ),
        min_size=1,
        max_size=12,
    ),
    crlf=st.booleans(),
)
def test_numbers_of_every_kind(kind: str, rows: list[list[str]], crlf: bool, folder: Path) -> None:
    """Lines of G1 moves or CSV rows built from finite, huge, non-finite and broken numbers."""
    end = "\r\n" if crlf else "\n"
    if kind == "gcode":
        lines = [
            "G1 " + " ".join(f"{a}{v}" for a, v in zip("XYZIJ", row, strict=False)) for row in rows
        ]
    else:
        lines = ["x,y,z", *(",".join(row) for row in rows)]
    outcome = run_reader(kind, (end.join(lines) + end).encode(), folder)
    finite = all(
        math.isfinite(float(v)) and abs(float(v)) <= MAX_COORDINATE_MM
        if re.fullmatch(r"[-+]?\d+(\.\d*)?(e[-+]?\d+)?", v)
        else False
        for row in rows
        for v in row
    )
    if not finite:  # a value that is not a plain finite number never parses
        assert outcome == "error" or kind == "gcode"  # G-code ignores E..., reads 1e5 as X1 E5


# ---------------------------------------------------------------------------- CRLF and BOM
def _same(kind: str, a: Any, b: Any) -> None:
    if kind in ("gcode", "csv"):
        np.testing.assert_array_equal(a.points, b.points)
        np.testing.assert_array_equal(a.turning_index, b.turning_index)
    elif kind == "robot":
        for name in ("d", "a", "alpha", "joint_limits", "joint_stiffness", "tool", "home"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    else:
        assert [c.name for c in a.cases] == [c.name for c in b.cases]
        for ca, cb in zip(a.cases, b.cases, strict=True):
            np.testing.assert_array_equal(ca.positions, cb.positions)
            np.testing.assert_array_equal(ca.path.points, cb.path.points)


@pytest.mark.parametrize("kind", READERS)
def test_crlf_parses_like_lf(kind: str, folder: Path) -> None:
    path = folder / FILE_NAME[kind]
    path.write_bytes(SEED[kind])
    lf = READERS[kind](path)
    path.write_bytes(SEED[kind].replace(b"\n", b"\r\n"))
    assert b"\r\n" in path.read_bytes()
    _same(kind, READERS[kind](path), lf)


@pytest.mark.parametrize("kind", ["robot", "gcode", "csv"])  # the study file: test_bad_inputs
def test_a_utf8_byte_order_mark_is_read_past(kind: str, folder: Path) -> None:
    path = folder / FILE_NAME[kind]
    path.write_bytes(SEED[kind])
    plain = READERS[kind](path)
    path.write_bytes(b"\xef\xbb\xbf" + SEED[kind])
    _same(kind, READERS[kind](path), plain)
