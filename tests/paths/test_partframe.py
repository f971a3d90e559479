"""Part frame of file paths: origin, rotate, scale; extents and warnings; the study keys."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from stiffmap.errors import InputError
from stiffmap.paths import read_gcode
from stiffmap.paths.partframe import describe, part_frame
from stiffmap.paths.placement import place_points
from stiffmap.paths.toolpath import Toolpath
from stiffmap.study import load_study

CORPUS = Path(__file__).parents[1] / "data" / "gcode"
PRINT = CORPUS / "plate-20mm-prusaslicer.gcode"


def l_path() -> Toolpath:
    """An L of two runs at z 5..6, away from the file's zero."""
    pts = [[100, 50, 5], [120, 50, 5], [120, 60, 5], [100, 60, 6], [100, 70, 6]]
    return Toolpath.from_polyline(pts, run_starts=[0, 3], travel=[[0, 0, 20]])


@pytest.mark.parametrize(
    ("origin", "at"),
    [("file", [0, 0, 0]), ("centre", [110, 60, 5]), ([1.5, -2.0, 3.0], [1.5, -2.0, 3.0])],
)
@pytest.mark.parametrize(("rotate", "scale"), [(0.0, 1.0), (30.0, 1.0), (-90.0, 25.4)])
def test_points_follow_the_formula(origin, at, rotate: float, scale: float) -> None:
    path = l_path()
    framed, extent = part_frame(path, origin, rotate, scale)
    c, s = math.cos(math.radians(rotate)), math.sin(math.radians(rotate))
    for before, after in ((path.points, framed.points), (path.travel, framed.travel)):
        d = (before - at) * scale
        expected = np.stack([c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1], d[:, 2]], 1)
        np.testing.assert_allclose(after, expected, atol=1e-9)
    np.testing.assert_array_equal(extent.origin_file, at)
    np.testing.assert_allclose(extent.low, framed.points.min(0))
    np.testing.assert_allclose(extent.high, framed.points.max(0))
    # turning points and directions agree with those found afresh on the moved points
    fresh = Toolpath.from_polyline(framed.points, run_starts=framed.run_starts)
    np.testing.assert_array_equal(framed.turning_index, fresh.turning_index)
    np.testing.assert_allclose(framed.direction_before, fresh.direction_before, atol=1e-12)
    np.testing.assert_allclose(framed.direction_after, fresh.direction_after, atol=1e-12)


def test_centre_is_the_footprint_centre_at_the_lowest_layer() -> None:
    _, extent = part_frame(l_path())
    np.testing.assert_allclose(extent.low, [-10, -10, 0])
    np.testing.assert_allclose(extent.high, [10, 10, 1])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"origin": "middle"}, r"argument: origin: expected one of \['centre', 'file'\] or \[x, y"),
        ({"origin": [1, 2]}, r"argument: origin: expected \[x, y, z\] in mm, got \[1, 2\]"),
        ({"origin": [1, 2, "a"]}, r"argument: origin: expected \[x, y, z\] in mm"),
        ({"rotate_deg": math.nan}, "argument: rotate: expected degrees, got nan"),
        ({"scale": 0.0}, "argument: scale: expected a positive number, got 0.0"),
        ({"scale": 1e300}, "argument: scale: expected the part within ±1e9 mm after scaling"),
    ],
)
def test_bad_frames(kwargs: dict, message: str) -> None:
    with pytest.raises(InputError, match=message):
        part_frame(l_path(), **kwargs)


def test_describe_prints_the_extent_and_warns_when_it_misses() -> None:
    _, centred = part_frame(l_path())
    grid = np.array([[1000.0, 0.0, 500.0], [1100.0, 0.0, 500.0]])
    lines = describe("part", centred, grid, np.array([0.0, 90.0]), cube=100.0)
    assert lines == [
        "part: path extent in the part frame x [-10, 10] y [-10, 10] z [0, 1] mm "
        "(origin at file (110, 60, 5) mm, rotate 0 deg, scale 1)"
    ]
    _, corner = part_frame(l_path(), "file")
    lines = describe("part", corner, grid[:1], np.array([0.0]), cube=None)
    assert len(lines) == 3
    assert lines[1].startswith("part: warning: the origin lies 111.")
    assert lines[2] == (
        "part: warning: at every position and angle the placed path lies outside the "
        "placement region x [1000, 1000] y [0, 0] z [500, 500] mm"
    )
    # a grid wide enough to hold the offset path: the origin warning only
    wide = describe("part", corner, grid, np.array([0.0]), cube=400.0)
    assert len(wide) == 2 and "origin lies" in wide[1]


STUDY = """
[robot]
preset = "nachi-sc300f-02"
[[study]]
name = "print"
angles = [0, 90, 180, 270]
[study.path]
kind = "gcode"
file = "{file}"
{extra}
[study.placements]
kind = "grid"
x = [800.0, 1000.0]
y = [-100.0, 100.0]
z = [400.0, 500.0]
cube = 100.0
"""


def test_a_centred_sliced_part_is_placed_where_the_grid_says(tmp_path: Path) -> None:
    study_file = tmp_path / "s.toml"
    study_file.write_text(STUDY.format(file=PRINT, extra='origin = "centre"'))
    case = load_study(study_file).cases[0]
    assert len(case.positions) == 4
    for position in case.positions:
        for angle in case.angles_deg:
            placed = place_points(case.path.points, position, math.radians(angle))
            lo, hi = placed.min(axis=0), placed.max(axis=0)
            np.testing.assert_allclose((lo[:2] + hi[:2]) / 2, position[:2], atol=1e-9)
            np.testing.assert_allclose(lo[2], position[2], atol=1e-9)
    # the default origin is the centre too; the skirt spans x, y 83.643..116.357 in the file
    study_file.write_text(STUDY.format(file=PRINT, extra=""))
    default = load_study(study_file).cases[0]
    np.testing.assert_array_equal(default.path.points, case.path.points)
    assert describe(case.name, case.extent, case.positions, case.angles_deg, case.cube)[0] == (
        "print: path extent in the part frame x [-16.357, 16.357] y [-16.357, 16.357] "
        "z [0, 0.6] mm (origin at file (100, 100, 0.2) mm, rotate 0 deg, scale 1)"
    )


def test_study_keys_feed_clip_rotate_scale(tmp_path: Path) -> None:
    study_file = tmp_path / "s.toml"
    extra = (
        'feed = "motion"\nclip = {z = [0.3, 0.9]}\norigin = [100, 100, 0]\nrotate = 90\nscale = 2'
    )
    study_file.write_text(STUDY.format(file=PRINT, extra=extra))
    case = load_study(study_file).cases[0]
    from_file = part_frame(
        read_gcode(PRINT, feed="motion", clip={"z": (0.3, 0.9)}),
        [100, 100, 0], 90, 2,
    )[0]  # fmt: skip
    np.testing.assert_allclose(case.path.points, from_file.points)
    assert case.path.points[:, 2].min() == pytest.approx(0.8)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        ('feed = "deposit"', "study[0].path.feed: expected one of auto, extrusion, motion"),
        ("clip = {z = [2, 1]}", "study[0].path.clip.z: expected [low, high] with low <= high"),
        ("clip = {q = [2, 1]}", "study[0].path.clip.q: unknown key; expected one of x, y, z"),
        ('origin = "middle"', "study[0].path.origin: expected one of ['centre', 'file']"),
        ("scale = -1", "study[0].path.scale: expected a positive"),
    ],
)
def test_bad_study_keys_name_the_key(tmp_path: Path, extra: str, message: str) -> None:
    study_file = tmp_path / "s.toml"
    study_file.write_text(STUDY.format(file=PRINT, extra=extra))
    with pytest.raises(InputError, match=re.escape(message)):
        load_study(study_file)
