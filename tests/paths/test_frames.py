"""Controller frames: ZYX Euler angles and quaternions round-trip with the matrix, checked
against formulas written out here (not SciPy's)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import special_ortho_group

from stiffmap.paths.frames import ControllerFrame, frame_from_matrix, placement_frame


def rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def ry(b):
    c, s = math.cos(b), math.sin(b)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


def rx(c_):
    c, s = math.cos(c_), math.sin(c_)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def quaternion_matrix(w, x, y, z):
    """The rotation of a unit quaternion, written out."""
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


@pytest.fixture(scope="module")
def transforms() -> np.ndarray:
    T = np.tile(np.eye(4), (50, 1, 1))
    T[:, :3, :3] = special_ortho_group.rvs(3, size=50, random_state=7)
    T[:, :3, 3] = np.random.default_rng(7).uniform(-2000, 2000, (50, 3))
    return T


def test_round_trip_matrix_euler_quaternion(transforms: np.ndarray) -> None:
    for T in transforms:
        f = frame_from_matrix(T)
        np.testing.assert_allclose(f.matrix, T, atol=1e-12)
        R_euler = rz(math.radians(f.a)) @ ry(math.radians(f.b)) @ rx(math.radians(f.c))
        np.testing.assert_allclose(R_euler, T[:3, :3], atol=1e-12)
        np.testing.assert_allclose(quaternion_matrix(*f.quaternion), T[:3, :3], atol=1e-12)
        assert np.linalg.norm(f.quaternion) == pytest.approx(1.0, abs=1e-14)
        assert f.quaternion[0] >= 0.0
        assert -90.0 <= f.b <= 90.0 and -180.0 <= f.a <= 180.0 and -180.0 <= f.c <= 180.0
        assert (f.x, f.y, f.z) == tuple(T[:3, 3])


def test_hand_example_kuka_abc() -> None:
    """A frame turned 90° about z, then 30° about the new y: A = 90, B = 30, C = 0."""
    T = np.eye(4)
    T[:3, :3] = rz(math.pi / 2) @ ry(math.pi / 6)
    f = frame_from_matrix(T)
    assert (f.a, f.b, f.c) == pytest.approx((90.0, 30.0, 0.0), abs=1e-12)


def test_placement_frame_is_a_turn_about_the_vertical() -> None:
    f = placement_frame([100.0, 1500.0, 900.0], 120.0)
    assert (f.x, f.y, f.z) == (100.0, 1500.0, 900.0)
    assert (f.a, f.b, f.c) == pytest.approx((120.0, 0.0, 0.0), abs=1e-12)
    half = math.radians(60.0)
    assert f.quaternion == pytest.approx((math.cos(half), 0.0, 0.0, math.sin(half)), abs=1e-15)
    # 300° is -60°: the same frame, the angle in (-180, 180].
    assert placement_frame([0, 0, 0], 300.0).a == pytest.approx(-60.0, abs=1e-12)


def test_to_dict_states_the_convention() -> None:
    d = ControllerFrame(1.0, 2.0, 3.0, 10.0, 20.0, 30.0, (1.0, 0.0, 0.0, 0.0)).to_dict()
    assert d["quaternion_wxyz"] == [1.0, 0.0, 0.0, 0.0]
    assert "Rz(a)·Ry(b)·Rx(c)" in d["convention"] and "scalar first" in d["convention"]
