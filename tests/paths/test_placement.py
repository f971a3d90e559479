"""Placement transforms, the fixed tool orientation, the workspace grid."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stiffmap.errors import InputError
from stiffmap.paths.placement import TOOL_DOWN, Placement, place_points, tcp_poses, workspace_grid
from stiffmap.paths.toolpath import zigzag

PAPER_GRID = ((-500, 500), (1200, 1800), (800, 1400), 200)


def rotate_by_complex(points: np.ndarray, angle: float) -> np.ndarray:
    """Turn points about z with complex multiplication (an independent route)."""
    w = (points[:, 0] + 1j * points[:, 1]) * np.exp(1j * angle)
    return np.column_stack([w.real, w.imag, points[:, 2]])


# ------------------------------------------------------------------------ place_points
def test_quarter_turn_maps_local_x_to_base_y() -> None:
    position = np.array([100.0, 1500.0, 900.0])
    out = place_points(np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]), position, math.pi / 2)
    np.testing.assert_allclose(out[0] - position, [0.0, 1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(out[1] - position, [-1.0, 0.0, 0.0], atol=1e-15)


def test_origin_maps_to_position() -> None:
    position = np.array([-400.0, 1300.0, 900.0])
    np.testing.assert_array_equal(place_points(np.zeros((1, 3)), position, 1.234)[0], position)


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), angle=st.floats(-10, 10))
def test_placement_is_a_rigid_turn_about_vertical(seed: int, angle: float) -> None:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-500, 500, size=(12, 3))
    position = rng.uniform(-2000, 2000, size=3)
    out = place_points(pts, position, angle)
    np.testing.assert_allclose(out - position, rotate_by_complex(pts, angle), atol=1e-9)
    d_local = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
    d_base = np.linalg.norm(out[:, None] - out[None], axis=-1)
    np.testing.assert_allclose(d_base, d_local, atol=1e-9)
    np.testing.assert_allclose(out[:, 2], pts[:, 2] + position[2])


def test_batched_placements_match_one_by_one() -> None:
    rng = np.random.default_rng(3)
    pts = zigzag(100, 100, 30, 10, 20, 0.3).turning_points
    positions = rng.uniform(-500, 500, size=(4, 1, 3))
    angles = np.radians([0, 60, 120, 180, 240, 300])
    out = place_points(pts, positions, angles)
    assert out.shape == (4, 6, 48, 3)
    for i in range(4):
        for j in range(6):
            np.testing.assert_allclose(
                out[i, j], place_points(pts, positions[i, 0], angles[j]), atol=1e-12
            )


def test_one_position_many_angles_broadcast() -> None:
    position = np.array([0.0, 1600.0, 800.0])
    angles = np.radians([0.0, 30.0, 90.0, 180.0, -45.0])
    out = place_points(np.eye(3), position, angles)
    assert out.shape == (5, 3, 3)
    for k, angle in enumerate(angles):
        np.testing.assert_allclose(out[k], position + rotate_by_complex(np.eye(3), angle),
                                   atol=1e-12)  # fmt: skip


@pytest.mark.parametrize(
    ("points", "position", "angle", "name"),
    [
        (np.zeros((4, 2)), np.zeros(3), 0.0, "points"),
        (np.zeros((4, 3)), np.zeros(2), 0.0, "position"),
        (np.zeros((4, 3)), np.zeros((3, 3)), np.zeros(2), "angle"),
        (np.zeros((4, 3)), np.array([0.0, np.nan, 0.0]), 0.0, "position"),
        (np.zeros((4, 3)), np.zeros(3), "a", "angle"),
    ],
)
def test_place_points_rejects_bad_arguments(points, position, angle, name: str) -> None:
    with pytest.raises(InputError, match=f"^argument: {name}: ") as err:
        place_points(points, position, angle)
    assert err.value.location == name


# -------------------------------------------------------------------- tool orientation
def test_tool_down_is_the_fixed_rotation() -> None:
    np.testing.assert_array_equal(TOOL_DOWN, np.diag([1.0, -1.0, -1.0]))
    assert np.linalg.det(TOOL_DOWN) == pytest.approx(1.0)
    assert not TOOL_DOWN.flags.writeable
    np.testing.assert_array_equal(TOOL_DOWN[:, 2], [0.0, 0.0, -1.0])  # tool z points down
    np.testing.assert_array_equal(TOOL_DOWN[:, 0], [1.0, 0.0, 0.0])  # tool x along base +x


def test_turning_the_part_moves_only_the_points() -> None:
    pts = zigzag(100, 100, 30, 10, 20, 0.3).turning_points
    position = np.array([0.0, 1600.0, 800.0])
    poses = tcp_poses(place_points(pts, position, np.radians([0.0, 60.0])))
    assert poses.shape == (2, 48, 4, 4)
    np.testing.assert_array_equal(poses[..., :3, :3], np.broadcast_to(TOOL_DOWN, (2, 48, 3, 3)))
    np.testing.assert_array_equal(poses[..., 3, :], np.broadcast_to([0, 0, 0, 1.0], (2, 48, 4)))
    np.testing.assert_allclose(poses[0, :, :3, 3], pts + position)
    assert not np.allclose(poses[0, :, :3, 3], poses[1, :, :3, 3])


def test_tcp_poses_with_a_given_rotation_and_rejects_non_rotations() -> None:
    rot = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    pose = tcp_poses(np.array([1.0, 2.0, 3.0]), rot)
    np.testing.assert_array_equal(pose[:3, :3], rot)
    np.testing.assert_array_equal(pose[:3, 3], [1.0, 2.0, 3.0])
    for bad in (np.diag([1.0, 1.0, -1.0]), 2 * np.eye(3), np.eye(2)):
        with pytest.raises(InputError, match="rotation"):
            tcp_poses(np.zeros(3), bad)


# ---------------------------------------------------------------------------- Placement
def test_placement_matrix_agrees_with_place_points() -> None:
    rng = np.random.default_rng(11)
    pts = rng.normal(size=(7, 3)) * 100
    placement = Placement.from_degrees([10.0, 1500.0, 1000.0], 120.0)
    assert placement.angle == pytest.approx(2 * math.pi / 3)
    homogeneous = np.column_stack([pts, np.ones(7)]) @ placement.T_base_path.T
    np.testing.assert_allclose(homogeneous[:, :3], placement.place(pts), atol=1e-12)
    assert not placement.position.flags.writeable
    with pytest.raises(InputError, match="position"):
        Placement([0.0, 1.0], 0.0)


# ------------------------------------------------------------------------ workspace grid
def test_paper_grid_count_and_order() -> None:
    grid = workspace_grid(*PAPER_GRID)
    assert grid.shape == (45, 3)
    np.testing.assert_array_equal(grid[0], [-400, 1300, 900])
    np.testing.assert_array_equal(grid[1], [-200, 1300, 900])
    np.testing.assert_array_equal(grid[-1], [400, 1700, 1300])
    expected = [
        (x, y, z)
        for z in (900, 1100, 1300)
        for y in (1300, 1500, 1700)
        for x in (-400, -200, 0, 200, 400)
    ]
    np.testing.assert_array_equal(grid, expected)


def test_grid_of_one_cube() -> None:
    np.testing.assert_array_equal(workspace_grid((0, 1), (0, 1), (0, 1), 1), [[0.5, 0.5, 0.5]])


@pytest.mark.parametrize(
    ("ranges", "cube", "name", "match"),
    [
        (((-500, 500), (1200, 1850), (800, 1400)), 200, "y_range", "whole number of 200 mm"),
        (((500, -500), (1200, 1800), (800, 1400)), 200, "x_range", "low < high"),
        (((-500, 500), (1200, 1800), (800, np.inf)), 200, "z_range", "low < high"),
        (((-500, 500), (1200,), (800, 1400)), 200, "y_range", r"\(low, high\)"),
        (((-500, 500), (1200, 1800), (800, 1400)), 0, "cube", "positive"),
    ],
)
def test_grid_rejects_bad_ranges(ranges, cube, name: str, match: str) -> None:
    with pytest.raises(InputError, match=match) as err:
        workspace_grid(*ranges, cube, source="study.toml")
    assert err.value.location == name
    assert str(err.value).startswith(f"study.toml: {name}: ")
