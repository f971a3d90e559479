"""Tests of stiffmap.reference.loads: the tool's weight and process load as a TCP wrench."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stiffmap.errors import InputError
from stiffmap.model.rotations import matrix_from_zyx
from stiffmap.reference.loads import (
    PAPER_EXTRUDER_MASS_KG,
    PAPER_EXTRUDER_WEIGHT_N,
    STANDARD_GRAVITY,
    ToolLoad,
)

G = STANDARD_GRAVITY


def pose(xyz: tuple[float, float, float], zyx: tuple[float, float, float]) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = matrix_from_zyx(zyx)
    T[:3, 3] = xyz
    return T


def test_cog_offset_along_tool_x_by_hand() -> None:
    load = ToolLoad(mass_kg=10.0, cog=(100.0, 0.0, 0.0))
    w = 10.0 * G
    # Tool aligned with the base: r = (100, 0, 0), F = (0, 0, −w), r × F = (0, 100 w, 0).
    F = load.wrench(pose((1200.0, -300.0, 900.0), (0.0, 0.0, 0.0)))
    np.testing.assert_allclose(F, [0, 0, -w, 0, 100 * w, 0], atol=1e-9)
    # Tool turned 90° about z: tool x along base y, r = (0, 100, 0), r × F = (−100 w, 0, 0).
    F = load.wrench(pose((0.0, 0.0, 0.0), (np.pi / 2, 0.0, 0.0)))
    np.testing.assert_allclose(F, [0, 0, -w, -100 * w, 0, 0], atol=1e-9)
    # Tool pointing down (rotated π about x): tool x stays base x, same moment as aligned.
    F = load.wrench(pose((0.0, 0.0, 0.0), (0.0, 0.0, np.pi)))
    np.testing.assert_allclose(F, [0, 0, -w, 0, 100 * w, 0], atol=1e-9)
    # A COG straight below the TCP gives no moment.
    down = ToolLoad(mass_kg=10.0, cog=(0.0, 0.0, 250.0))
    F = down.wrench(pose((0.0, 0.0, 0.0), (0.3, 0.0, np.pi)))
    np.testing.assert_allclose(F, [0, 0, -w, 0, 0, 0], atol=1e-9)


def test_process_force_and_moment_add_at_the_tcp() -> None:
    load = ToolLoad(
        mass_kg=2.0,
        cog=(0.0, 50.0, 0.0),
        process_force=(10.0, -20.0, 30.0),
        process_moment=(1, 2, 3),
    )
    F = load.wrench(np.eye(4))
    w = 2.0 * G
    # r = (0, 50, 0), weight (0, 0, −w): r × weight = (−50 w, 0, 0).
    np.testing.assert_allclose(F, [10, -20, 30 - w, 1 - 50 * w, 2, 3], atol=1e-9)
    np.testing.assert_allclose(load.gravity_force, [0, 0, -w])
    no_weight = ToolLoad(process_force=(10.0, -20.0, 30.0), process_moment=(1, 2, 3))
    np.testing.assert_array_equal(no_weight.wrench(np.eye(4)), [10, -20, 30, 1, 2, 3])


def test_default_load_is_zero() -> None:
    np.testing.assert_array_equal(ToolLoad().wrench(pose((1, 2, 3), (0.1, 0.2, 0.3))), np.zeros(6))


def test_paper_extruder_constants() -> None:
    lbf = 0.45359237 * G  # N per pound-force
    assert PAPER_EXTRUDER_WEIGHT_N == pytest.approx(500 * lbf, rel=1e-4)
    assert PAPER_EXTRUDER_MASS_KG == pytest.approx(226.8, abs=0.05)
    load = ToolLoad(mass_kg=PAPER_EXTRUDER_MASS_KG)
    assert load.wrench(np.eye(4))[2] == pytest.approx(-PAPER_EXTRUDER_WEIGHT_N)


def test_batched_poses_equal_element_calls() -> None:
    rng = np.random.default_rng(0)
    T = np.empty((3, 4, 4, 4))
    for idx in np.ndindex(3, 4):
        T[idx] = pose(tuple(rng.uniform(-1e3, 1e3, 3)), tuple(rng.uniform(-np.pi, np.pi, 3)))
    load = ToolLoad(mass_kg=50.0, cog=(30.0, -20.0, 150.0), process_force=(1.0, 2.0, 3.0))
    F = load.wrench(T)
    assert F.shape == (3, 4, 6)
    assert load.cog_lever(T).shape == (3, 4, 3)
    for idx in np.ndindex(3, 4):
        np.testing.assert_array_equal(F[idx], load.wrench(T[idx]))
    assert len({tuple(np.round(f, 6)) for f in F.reshape(-1, 6)}) == 12  # not one pose repeated


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    mass=st.floats(0.0, 500.0),
    cog=st.tuples(*[st.floats(-500.0, 500.0)] * 3),
    xyz=st.tuples(*[st.floats(-3e3, 3e3)] * 3),
    zyx=st.tuples(*[st.floats(-np.pi, np.pi)] * 3),
)
def test_wrench_moves_the_weight_from_the_cog_to_the_tcp(
    mass: float,
    cog: tuple[float, float, float],
    xyz: tuple[float, float, float],
    zyx: tuple[float, float, float],
) -> None:
    # Independent route: the COG point by the homogeneous transform; moving the TCP wrench back
    # to the COG must leave the pure weight (no moment), and the moment is normal to the weight.
    T = pose(xyz, zyx)
    load = ToolLoad(mass_kg=mass, cog=cog)
    F = load.wrench(T)
    p_cog = (T @ np.r_[cog, 1.0])[:3]
    np.testing.assert_allclose(load.cog_lever(T), p_cog - T[:3, 3], atol=1e-9)
    np.testing.assert_allclose(F[:3], [0.0, 0.0, -mass * G])
    moment_at_cog = F[3:] + np.cross(T[:3, 3] - p_cog, F[:3])
    np.testing.assert_allclose(moment_at_cog, 0.0, atol=1e-9 * max(1.0, mass * G * 1e3))
    assert F[5] == 0.0  # a vertical force has no moment about the vertical


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"mass_kg": -1.0}, "mass_kg"),
        ({"mass_kg": float("nan")}, "mass_kg"),
        ({"mass_kg": "heavy"}, "mass_kg"),
        ({"g": float("inf")}, "g"),
        ({"g": -9.81}, "g"),
        ({"cog": (0.0, float("nan"), 0.0)}, "cog"),
        ({"cog": (0.0, 0.0)}, "cog"),
        ({"process_force": (1.0, 2.0, float("inf"))}, "process_force"),
        ({"process_moment": "x"}, "process_moment"),
    ],
)
def test_invalid_loads_name_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(InputError, match=f"^load: {field}: expected") as err:
        ToolLoad(**kwargs)
    assert err.value.source == "load"
    assert err.value.location == field


def test_load_is_frozen_and_normalised() -> None:
    load = ToolLoad(mass_kg=1, cog=np.array([1, 2, 3]))
    assert load.cog == (1.0, 2.0, 3.0) and isinstance(load.cog[0], float)
    assert load == ToolLoad(mass_kg=1.0, cog=(1.0, 2.0, 3.0))
    with pytest.raises(dataclasses.FrozenInstanceError, match="cannot assign to field 'mass_kg'"):
        load.mass_kg = 2.0  # type: ignore[misc]


def test_pose_shape_is_checked() -> None:
    with pytest.raises(InputError, match=": T_tcp: expected") as err:
        ToolLoad(mass_kg=1.0).wrench(np.eye(3))
    assert err.value.location == "T_tcp"
