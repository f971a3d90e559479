# ruff: noqa: E501  (the expected messages are kept whole, one per line)
"""The corpus of nasty files in tests/data/bad/: each one's exact, one-line message.

Every message is ``<file>: [<line or field>: ]<problem and expectation>``. The files are made by
``tests/data/bad/make_bad_files.py`` from the valid seeds in ``tests/data/bad/seeds/``; the
10 MB-line files are made here. CRLF files must parse, and parse the same as the LF seeds.
The study-file cases at the end cover study.py.
"""

from __future__ import annotations

import math
import re
import shutil
import unicodedata
from collections.abc import Callable
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import stiffmap
from stiffmap.errors import InputError

BAD = Path(__file__).parents[1] / "data" / "bad"
SEEDS = BAD / "seeds"
READERS: dict[str, Callable[[Path], Any]] = {
    "robot": stiffmap.Robot.from_file,
    "study": stiffmap.load_study,
    "path": stiffmap.read_gcode,
    "points": stiffmap.read_points_csv,
}
HEADER = "expected a header naming the columns x,y,z (and optionally i,j,k)"
ROBOT_KEYS = "a, alpha, com, continuous, d, home, inertia, lower, mass_kg, offset, sign, stiffness, theta_offset, upper"
GCODES = (
    "G0 G1 G2 G3 G4 G10 G11 G17 G18 G19 G20 G21 G28 G29 G29.1 G40 G43 G44 G49 G54 G61 G61.1 G64 G73 "
    "G74 G80 G81 G82 G83 G84 G85 G86 G89 G90 G90.1 G91 G91.1 G92 G92.1 G92.2 G92.3 G93 G94 G95 G96 G97 G98 G99"
)
NINES = "9" * 69

# file -> (the file the message names, relative to BAD; the rest of the message)
# study-huge-zigzag.toml: width 100, track_width 20, overlap 0.99999999999, height 30, layer 10.
# Passes at y = 0, s, 2s, ... <= width with s = 20 * 1e-11 mm; round(30 / 10) = 3 layers;
# two points per pass, counted exactly in decimal.
HUGE_ZIGZAG_POINTS = (
    2 * (math.floor(Fraction(100) / (20 * (1 - Fraction("0.99999999999")))) + 1) * 3
)
MESSAGES = {
    # robot files
    "robot-empty.toml": (None, "units: missing (required)"),
    "robot-junk.toml": (None, "binary data (NUL bytes), expected a TOML robot file"),
    "robot-hex.toml": (None, "line 18: a hexadecimal integer: expected a decimal number (0x, 0o and 0b are not read)"),
    "robot-binary.toml": (None, "line 26: a binary integer: expected a decimal number (0x, 0o and 0b are not read)"),
    "robot-utf16.toml": (None, "UTF-16 text (byte-order mark), expected UTF-8 TOML"),
    "robot-nan.toml": (None, "joint[0].d: expected a finite number, got nan"),
    "robot-inf.toml": (None, "joint[0].stiffness: expected a finite number, got inf"),
    "robot-1e999.toml": (None, "joint[0].a: expected a finite number, got inf"),
    "robot-huge-int.toml": (None, "joint[0].d: expected a finite number, got an integer beyond 1e308"),
    "robot-overflow.toml": (None, "joint[0].d: expected a finite number once converted, got 1e+306"),
    "robot-negative-stiffness.toml": (None, "joint[0].stiffness: expected a positive number, got -1e+06"),
    "robot-wrong-type.toml": (None, "joint[0].lower: expected a number, got a string ('-150')"),
    "robot-huge-stiffness.toml": (None, "joint[0].stiffness: expected a stiffness within [1, 1e+10] N·m/rad, got 1e+305 N·m/rad"),
    "robot-huge-alpha.toml": (None, "joint[0].alpha: expected an angle within [-360, 360] deg, got 1e+300 deg"),
    "robot-huge-limits.toml": (None, "joint[0].lower: expected a limit within [-720, 720] deg, got -1e+06 deg"),
    "robot-home-outside.toml": (None, "joint[0].home: expected a value within [lower, upper]"),
    "robot-missing-units.toml": (None, "units: missing (required)"),
    "robot-missing-tool.toml": (None, "tool.xyz: missing (required)"),
    "robot-five-joints.toml": (None, "joint: expected 6 [[joint]] tables, got 5"),
    "robot-duplicate-key.toml": (None, "not valid TOML: Cannot overwrite a value (at line 20, column 10)"),
    "robot-unknown-key.toml": (None, f"joint[0].stifness: unknown key; expected one of {ROBOT_KEYS}"),
    "robot-deep.toml": (None, "not valid TOML: arrays or tables nested too deeply"),
    "robot-empty-range.toml": (None, "joint[0].offset: expected an offset that leaves a finite, non-empty range [lower, upper], got 1e+20"),
    "robot-convention.toml": (None, "convention: expected one of standard, modified, got 'craig'"),
    "robot-singular-coupling.toml": (None, "controller: expected an invertible map q = M (u - u0), got a singular one"),
    # study files
    "study-empty.toml": (None, "robot: missing (required)"),
    "study-junk.toml": (None, "binary data (NUL bytes), expected a TOML study file"),
    "study-utf16.toml": (None, "UTF-16 text (byte-order mark), expected UTF-8 TOML"),
    "study-nan.toml": (None, "study[0].angles[1]: expected a finite number, got nan"),
    "study-hex.toml": (None, "line 36: a hexadecimal integer: expected a decimal number (0x, 0o and 0b are not read)"),
    "study-inf.toml": (None, "study[0].placements.cube: expected a finite number, got inf"),
    "study-huge-mass.toml": (None, "load.mass_kg: expected a mass within [0, 100000] kg, got 1e+300 kg"),
    "study-huge-force.toml": (None, "load.process_force: expected a force within [-1e+07, 1e+07] N, got 1e+305 N"),
    "study-1e999.toml": (None, "study[0].path.width: expected a finite number, got inf"),
    "study-huge-grid.toml": (None, "study[0].placements.x: expected at most 10000000 cubes of 200 mm, got 1e+298"),
    "study-huge-zigzag.toml": (None, f"study[0].path: track_width: expected a zigzag of at most 10000000 points, got about {HUGE_ZIGZAG_POINTS:.3g} (2 x passes x layers, from width, track_width, overlap, height and layer)"),
    "study-missing-study.toml": (None, "study: missing (required)"),
    "study-missing-path.toml": (None, "study[0].path: missing (required)"),
    "study-duplicate-key.toml": (None, "not valid TOML: Cannot overwrite a value (at line 8, column 12)"),
    "study-unknown-key.toml": (None, "evaluation.idx: unknown key; expected one of aggregate, index, max_evaluations, near_singular_cond, scheduler, secondary_index"),
    "study-bad-gcode.toml": ("path-nan.gcode", "line 8: cannot parse 'G1 Xnan Y5 E2': 'X' is not followed by a number"),
    "study-no-robot-file.toml": ("nobot.toml", "no such robot file"),
    "study-duplicate-angles.toml": (None, "study[0].angles: expected distinct angles, got 0 more than once"),
    "study-name-control.toml": (None, "study[0].name: expected a name of 1 to 200 printable characters, got 'a\\x00b'"),
    # G-code files
    "path-empty.gcode": (None, "no G-code in the file: it is empty or holds only comments"),
    "path-junk.gcode": (None, "line 1: not a text file: it holds NUL bytes"),
    "path-utf16.gcode": (None, "line 1: UTF-16 or UTF-32 text (byte-order mark), expected UTF-8 or ASCII"),
    "path-nan.gcode": (None, "line 8: cannot parse 'G1 Xnan Y5 E2': 'X' is not followed by a number"),
    "path-inf.gcode": (None, "line 8: cannot parse 'G1 X10 Yinf E2': 'Y' is not followed by a number"),
    "path-huge.gcode": (None, f"line 8: cannot parse 'G1 X10 Y{NINES}...': expected coordinates within ±1e9 mm"),
    "path-no-feed.gcode": (None, "no feed move (G1/G2/G3) that moves the tool"),
    "path-duplicate-word.gcode": (None, "line 8: cannot parse 'G1 X10 Y5 X12 E2': X is given twice"),
    "path-unknown-gcode.gcode": (None, f"line 8: cannot parse 'G5 X10 Y5 E2': unsupported G-code G5 (supported: {GCODES})"),
    "path-unclosed-comment.gcode": (None, "line 8: cannot parse 'G1 X10 Y5 E2 (no end': a '(' comment is not closed"),
    "path-control-character.gcode": (None, "line 8: cannot parse 'G1 X10 Y5 E2 ?[31m': unexpected control character 0x1b"),
    # points CSV files
    "points-empty.csv": (None, f"the file is empty: {HEADER}"),
    "points-junk.csv": (None, "line 1: not a text file: it holds NUL bytes"),
    "points-utf16.csv": (None, "line 1: UTF-16 or UTF-32 text (byte-order mark), expected UTF-8"),
    "points-cr-only.csv": (None, "line 1: a carriage return inside a line: expected LF or CRLF line ends"),
    "points-nan.csv": (None, "line 3, column y: expected a finite number, got 'nan'"),
    "points-inf.csv": (None, "line 3, column z: expected a finite number, got '-inf'"),
    "points-1e999.csv": (None, "line 3, column x: expected a finite number, got '1e999'"),
    "points-huge.csv": (None, "line 3, column y: expected a number within ±1e9 mm, got '1e308'"),
    "points-huge-axis.csv": (None, "line 3, columns i,j,k: expected a unit tool axis (length 1 within 1e-06), got length 1e+308"),
    "points-no-header.csv": (None, f"line 1: no header: {HEADER}, got '0,0,0,0,0,-1'"),
    "points-missing-column.csv": (None, f"line 1: missing column z: {HEADER}"),
    "points-duplicate-column.csv": (None, "line 1: column 'x' is named twice"),
    "points-unknown-column.csv": (None, f"line 1: unknown column 'w' (column 6): {HEADER}"),
    "points-short-row.csv": (None, "line 3: expected 6 values (x,y,z,i,j,k), got 3"),
    "points-one-point.csv": (None, "a feed run does not move: it needs two distinct points"),
    "points-underscore.csv": (None, "line 3, column x: expected a plain decimal number such as 1000, -2.5 or 1.5e3, got '1_000'"),
    "points-hex.csv": (None, "line 3, column y: expected a finite number, got '0x10'"),
    "points-infinity.csv": (None, "line 3, column z: expected a plain decimal number such as 1000, -2.5 or 1.5e3, got 'Infinity'"),
    "points-arabic-digits.csv": (None, "line 3, column x: expected a plain decimal number such as 1000, -2.5 or 1.5e3, got '\u0662\u0660'"),
}  # fmt: skip
CRLF = ["robot-crlf.toml", "study-crlf.toml", "path-crlf.gcode", "points-crlf.csv"]
SEED_OF = {
    "robot": "robot.toml",
    "study": "study.toml",
    "path": "part.gcode",
    "points": "points.csv",
}


def read(path: Path) -> Any:
    return READERS[path.name.split("-")[0]](path)


def assert_one_line(message: str) -> None:
    assert message and message == message.strip()
    assert len(message.splitlines()) == 1
    assert not any(unicodedata.category(c) in ("Cc", "Zl", "Zp") for c in message)


def test_the_corpus_is_complete_and_up_to_date(tmp_path: Path) -> None:
    """Every file is in a table here, and make_bad_files.py makes exactly the files kept."""
    kept = {p.name for p in BAD.iterdir() if p.is_file() and p.suffix not in (".py", ".md")}
    kept -= {p.name for p in BAD.glob("measurements-*")}  # test_fuzz_measurements.py's
    kept -= {p.name for p in BAD.glob("xacro-*")}  # tests/model/test_xacro_attacks.py's
    assert kept == set(MESSAGES) | set(CRLF) | {"study-bom.toml", "path-huge-arc.gcode",
                                                "robot-underscore.toml"}  # fmt: skip
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_bad_files", BAD / "make_bad_files.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.HERE = tmp_path
    module.main()
    for name in kept:
        assert (tmp_path / name).read_bytes() == (BAD / name).read_bytes(), name


@pytest.mark.parametrize("name", MESSAGES)
def test_bad_file_message(name: str) -> None:
    named, rest = MESSAGES[name]
    with pytest.raises(InputError, match=re.escape(rest)) as info:
        read(BAD / name)
    message = str(info.value)
    assert message == f"{BAD / (named or name)}: {rest}"
    assert_one_line(message)


@pytest.mark.parametrize("name", CRLF)
def test_crlf_files_parse_like_their_lf_seed(name: str, tmp_path: Path) -> None:
    kind = name.split("-")[0]
    seed = SEEDS / SEED_OF[kind]
    crlf = read(BAD / name)
    if kind == "study":  # the corpus' study names the seeds as seeds/...; compare like with like
        shutil.copytree(SEEDS, tmp_path / "seeds")
        lf = tmp_path / "study-lf.toml"
        lf.write_bytes((BAD / name).read_bytes().replace(b"\r\n", b"\n"))
        plain = stiffmap.load_study(lf)
        assert [c.name for c in crlf.cases] == [c.name for c in plain.cases]
        for a, b in zip(crlf.cases, plain.cases, strict=True):
            np.testing.assert_array_equal(a.path.points, b.path.points)
            np.testing.assert_array_equal(a.positions, b.positions)
        return
    plain = READERS[kind](seed)
    if kind == "robot":
        for attr in ("d", "a", "alpha", "joint_limits", "joint_stiffness", "tool", "home"):
            np.testing.assert_array_equal(getattr(crlf, attr), getattr(plain, attr))
    else:
        np.testing.assert_array_equal(crlf.points, plain.points)
        np.testing.assert_array_equal(crlf.turning_index, plain.turning_index)
        assert crlf.n_runs == plain.n_runs


def test_an_arc_of_huge_radius_is_cut_into_at_most_a_million_chords() -> None:
    """Radius 1e9 mm: 0.7 million chords at 0.01 mm; a tighter tolerance is refused."""
    path = BAD / "path-huge-arc.gcode"
    toolpath = stiffmap.read_gcode(path)
    assert 500_000 < len(toolpath.points) <= 1_000_002
    centre = np.array([1.0 + 999_999_999.0, 0.0])
    radius = np.linalg.norm(toolpath.points[1:, :2] - centre, axis=1)
    np.testing.assert_allclose(radius, 999_999_999.0, rtol=1e-12)
    with pytest.raises(InputError, match="needs more than 1000000 chords") as info:
        stiffmap.read_gcode(path, chord_tol=0.001)
    assert str(info.value) == (
        f"{path}: line 2: cannot parse 'G2 X1 Y0 I999999999': the arc (radius 1e+09 mm) needs "
        "more than 1000000 chords at chord_tol 0.001 mm: expected a larger chord_tol"
    )


# ---------------------------------------------------------------------------- 10 MB lines
TEN_MB = 10 << 20


@pytest.mark.parametrize(
    ("kind", "make", "expected"),
    [
        ("robot", lambda seed: b"x" * TEN_MB + b"\n" + seed,
         "not valid TOML: Expected '=' after a key in a key/value pair (at line 1, column 10485761)"),
        ("robot", lambda seed: b"#" * TEN_MB + b"\n" + seed, None),
        ("study", lambda seed: seed + b"\nx = " + b"1" * TEN_MB + b"\n",
         "not valid TOML: an integer of more than 4300 digits"),
        ("path", lambda seed: seed + b"G1 X" + b"1" * TEN_MB + b"\n",
         "line 19: longer than 1048576 bytes: not a G-code file"),
        ("path", lambda seed: b";" * TEN_MB,
         "line 1: longer than 1048576 bytes: not a G-code file"),
        ("points", lambda seed: seed.replace(b"\n", b"\n" + b"1" * TEN_MB, 1),
         "line 2: longer than 1048576 bytes: not a points CSV file"),
    ],
)  # fmt: skip
def test_a_10mb_line(kind: str, make: Callable[[bytes], bytes], expected: str | None,
                     tmp_path: Path) -> None:  # fmt: skip
    seed = (SEEDS / SEED_OF[kind]).read_bytes()
    if kind == "study":  # let the study find its files
        for name in SEED_OF.values():
            (tmp_path / name).write_bytes((SEEDS / name).read_bytes())
    path = tmp_path / f"{kind}-10mb-line{(SEEDS / SEED_OF[kind]).suffix}"
    path.write_bytes(make(seed))
    assert path.stat().st_size >= TEN_MB
    if expected is None:
        assert READERS[kind](path).name == "nachi-sc300f-02"
        return
    with pytest.raises(InputError, match=re.escape(expected)) as info:
        READERS[kind](path)
    assert str(info.value) == f"{path}: {expected}"
    assert_one_line(str(info.value))


# ---------------------------------------------------------------------------- names
@pytest.mark.parametrize("kind", READERS)
def test_a_file_name_with_control_characters_stays_on_one_line(kind: str, tmp_path: Path) -> None:
    path = tmp_path / "bad\nname\x1b.txt"
    path.write_bytes(b"\x00")
    with pytest.raises(InputError, match=re.escape("bad\\nname\\x1b.txt")) as info:
        READERS[kind](path)
    assert_one_line(str(info.value))
    assert "bad\\nname\\x1b.txt" in str(info.value)


@pytest.mark.parametrize("kind", READERS)
def test_a_file_name_with_a_nul_is_an_input_error(kind: str, tmp_path: Path) -> None:
    with pytest.raises(InputError, match=re.escape("a\\x00b")) as info:
        READERS[kind](str(tmp_path / "a\x00b"))
    assert_one_line(str(info.value))
    assert "a\\x00b" in str(info.value)


# ---------------------------------------------------------------------------- study files
def test_toml_underscores_between_digits_are_toml_decimals() -> None:
    """``d = 1_070.0`` is TOML's own decimal syntax: the same robot as ``d = 1070.0``."""
    robot = stiffmap.Robot.from_file(BAD / "robot-underscore.toml")
    assert robot.d[0] == stiffmap.Robot.from_file(BAD / "seeds" / "robot.toml").d[0] == 1070.0


def test_a_study_file_with_a_utf8_bom_parses() -> None:
    study = stiffmap.load_study(BAD / "study-bom.toml")
    assert [c.name for c in study.cases] == ["zigzag", "gcode", "csv"]


def _not_closed_form_study(tmp_path: Path, branch: str | None) -> Path:
    robot = (SEEDS / "robot.toml").read_text()
    second = robot.index("[[joint]]", robot.index("[[joint]]") + 1)
    robot = robot[:second] + robot[second:].replace("alpha = 0.0", "alpha = 10.0", 1)
    (tmp_path / "skew.toml").write_text(robot)
    assert not stiffmap.Robot.from_file(tmp_path / "skew.toml").closed_form
    study = (
        '[robot]\nfile = "skew.toml"\n'
        + (f'branch = "{branch}"\n' if branch else "")
        + '[[study]]\nname = "a"\n[study.path]\nkind = "zigzag"\nlength = 10.0\n'
        "width = 10.0\nheight = 10.0\nlayer = 10.0\ntrack_width = 10.0\noverlap = 0.0\n"
        '[study.placements]\nkind = "list"\npositions = [[0.0, 1500.0, 1000.0]]\n'
    )
    path = tmp_path / "study.toml"
    path.write_text(study)
    return path


def test_a_study_of_a_robot_without_closed_form_and_no_branch_parses(tmp_path: Path) -> None:
    study = stiffmap.load_study(_not_closed_form_study(tmp_path, None))
    assert study.branch is None
    assert not study.robot.closed_form


def test_a_branch_for_a_robot_without_closed_form_parses_and_a_bad_one_is_refused(
    tmp_path: Path,
) -> None:
    """The numeric IK tells branches from the joint values, so a branch is accepted; a word
    that is not one is refused as for any robot."""
    study = stiffmap.load_study(_not_closed_form_study(tmp_path, "front-up"))
    assert study.branch == "front-up" and not study.robot.closed_form
    path = _not_closed_form_study(tmp_path, "sideways")
    with pytest.raises(InputError, match=r": robot\.branch: ") as info:
        stiffmap.load_study(path)
    assert str(info.value).startswith(f"{path}: robot.branch: cannot read 'sideways'")


@pytest.mark.timeout(
    300, method="thread"
)  # stops a hang only; benchmarks/bench_failures.py times it
@pytest.mark.parametrize(
    "line", [b"(" * 1_000_000, b"G1 X1 " + b"()" * 500_000 + b"(", b"(;" * 500_000]
)
def test_a_megabyte_of_comment_brackets_is_refused_with_one_line(
    line: bytes, tmp_path: Path
) -> None:
    """Stripping comments was a regular expression that retried every '(' (quadratic: about
    half an hour for a 1 MB line); now a line is scanned once."""
    path = tmp_path / "brackets.gcode"
    path.write_bytes(line + b"\n")
    with pytest.raises(InputError, match=r": a '\(' comment is not closed$") as info:
        stiffmap.read_gcode(path)
    assert str(info.value).endswith(": a '(' comment is not closed")
    assert str(info.value).startswith(f"{path}: line 1: cannot parse '")
