"""Rotation vectors: a hand example, the round trip, NaN rows, and no SciPy at import."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

from stiffmap.model.rotations import (
    matrix_from_axis_angle,
    matrix_from_rotvec,
    matrix_from_z_angle,
    matrix_from_zyx,
    rotvec_from_matrix,
    zyx_from_matrix,
)


def test_a_turn_about_z_is_its_angle_along_z() -> None:
    np.testing.assert_allclose(rotvec_from_matrix(matrix_from_z_angle(0.3)), [0.0, 0.0, 0.3])


def test_round_trip_and_rodrigues() -> None:
    rng = np.random.default_rng(3)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angles = rng.uniform(-3.0, 3.0, size=(4, 5))
    R = matrix_from_axis_angle(axis, angles)  # (4, 5, 3, 3)
    v = rotvec_from_matrix(R)
    assert v.shape == (4, 5, 3)
    np.testing.assert_allclose(v, angles[..., None] * axis, atol=1e-12)
    np.testing.assert_allclose(matrix_from_rotvec(v), R, atol=1e-12)


def test_zyx_angles_of_gimbal_locked_rotations_rebuild_them() -> None:
    """At b = ±90° only a ∓ c is defined; the angles must still give the rotation back
    (a tool whose axes are permuted, e.g. rows [[0, 1, 0], [0, 0, 1], [1, 0, 0]])."""
    rng = np.random.default_rng(7)
    for b in (-np.pi / 2, np.pi / 2):
        angles = np.column_stack([rng.uniform(-3, 3, 20), np.full(20, b), rng.uniform(-3, 3, 20)])
        R = (
            matrix_from_axis_angle([0, 0, 1.0], angles[:, 0])
            @ matrix_from_axis_angle([0, 1.0, 0], angles[:, 1])
            @ matrix_from_axis_angle([1.0, 0, 0], angles[:, 2])
        )
        np.testing.assert_allclose(matrix_from_zyx(zyx_from_matrix(R)), R, atol=1e-12)
    permuted = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    np.testing.assert_allclose(np.degrees(zyx_from_matrix(permuted)), [-90.0, -90.0, 0.0])


def test_rows_with_nan_give_nan() -> None:
    R = np.stack([np.eye(3), np.full((3, 3), np.nan)])
    v = rotvec_from_matrix(R)
    np.testing.assert_array_equal(v[0], [0.0, 0.0, 0.0])
    assert np.isnan(v[1]).all()


def test_the_command_line_starts_without_scipy() -> None:
    code = "import sys, stiffmap.cli; print(sorted(m for m in sys.modules if m in "
    code += "('scipy.spatial', 'scipy.optimize', 'scipy.stats')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
