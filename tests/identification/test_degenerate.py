"""Honest identification on degenerate data (issue 26, item 4): copies and repeats of a test
count once for identifiability and for the noise; the file's standard deviations are a floor.

The standard errors are checked against the textbook formula computed here from the design
matrix, ``se(c) = sqrt(diag((AᵀWA)⁻¹))`` with the file's σ, not against earlier outputs.
"""

from __future__ import annotations

import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from stiffmap.identification import (
    IdentifiabilityWarning,
    Measurements,
    identify,
    read_measurements,
)
from stiffmap.identification.model import design_matrix
from stiffmap.model.robot import Robot

EXAMPLE = Path(__file__).parents[2] / "docs" / "identify-example.csv"


@pytest.fixture(scope="module")
def nachi() -> Robot:
    return Robot.preset("nachi-sc300f-02")


@pytest.fixture(scope="module")
def example() -> Measurements:
    return read_measurements(EXAMPLE)


def rows(data: Measurements, index, *, sigma: bool = True) -> Measurements:
    """The rows ``index`` of ``data`` (with or without its sigma columns)."""
    index = np.asarray(index)
    return replace(
        data,
        joints_deg=data.joints_deg[index],
        wrench=data.wrench[index],
        displacement=data.displacement[index],
        sigma_mm=data.sigma_mm[index] if sigma else None,
        sigma_rad=data.sigma_rad[index] if sigma else None,
        lines=data.lines[index],
    )


def quiet(robot: Robot, data: Measurements):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentifiabilityWarning)
        return identify(robot, data)


def hand_std_error(robot: Robot, data: Measurements, c: np.ndarray) -> np.ndarray:
    """Stiffness standard errors N·mm/rad from the file's σ alone: ``se(c)/c²``."""
    q = robot.joints_from_controller(data.joints_deg)
    A, _, _ = design_matrix(robot, q, data.wrench)
    sigma = np.hstack([np.repeat(data.sigma_mm[:, None], 3, 1),
                       np.repeat(data.sigma_rad[:, None], 3, 1)])  # fmt: skip
    Aw = (A / sigma[:, :, None]).reshape(-1, 6)
    se_c = np.sqrt(np.diag(np.linalg.inv(Aw.T @ Aw)))
    return se_c / c**2


@pytest.mark.parametrize("sigma", [True, False], ids=["sigma_mm given", "no sigma"])
def test_one_row_copied_12_times_identifies_nothing(nachi, example, sigma) -> None:
    data = rows(example, np.zeros(12, dtype=int), sigma=sigma)
    with pytest.warns(IdentifiabilityWarning, match="not identifiable from these tests: k1, k2, "
                      "k3, k4, k5, k6"):  # fmt: skip
        result = identify(nachi, data)
    assert not result.identifiable.any()
    lone = "rests on the tests at one pose and load direction alone (line 2; 1 distinct"
    assert all(lone in r or "nearly the same as other joints" in r for r in result.reasons)
    assert lone in result.reasons[0]
    if sigma:  # the file's noise: standard errors from it, not from a zero residual
        one = hand_std_error(nachi, rows(example, [0]), 1.0 / result.stiffness)
        np.testing.assert_allclose(result.std_error, one, rtol=1e-6)
        assert np.all(result.std_error / result.stiffness > 1e-3)
    else:  # no degree of freedom is left for the noise: no standard error is claimed
        assert np.isnan(result.std_error).all() and np.isnan(result.sigma_mm)
        assert np.isnan(result.ci95).all() and np.isnan(result.loo_rms_mm)


def test_the_example_keeps_its_stiffness_and_gets_the_files_noise(nachi, example) -> None:
    """12 distinct tests: the stiffness is that of before; the standard errors are those of
    the file's σ (its residual scatter is smaller: the σ is a floor), by the formula."""
    result = quiet(nachi, example)
    assert result.identifiable.all()
    expected_k = np.array([3208547.47, 2503411.17, 1598598.05, 398910.582, 349801.330,
                           200848.573]) * 1000.0  # fmt: skip
    np.testing.assert_allclose(result.stiffness, expected_k, rtol=1e-8)
    np.testing.assert_allclose(
        result.std_error, hand_std_error(nachi, example, 1.0 / result.stiffness), rtol=1e-6
    )


def test_copies_of_every_row_change_nothing(nachi, example) -> None:
    base = quiet(nachi, example)
    tripled = quiet(nachi, rows(example, np.repeat(np.arange(12), 3)))
    np.testing.assert_allclose(tripled.stiffness, base.stiffness, rtol=1e-9)
    np.testing.assert_allclose(tripled.std_error, base.std_error, rtol=1e-9)
    assert tripled.identifiable.all()


def test_a_small_sigma_is_a_floor_not_a_ceiling(nachi, example) -> None:
    """σ stated 100 times smaller than the real scatter: the standard errors follow the
    residuals (the lack of fit over the distinct tests), not the file's σ."""
    small = replace(example, sigma_mm=example.sigma_mm / 100, sigma_rad=example.sigma_rad / 100)
    stated = quiet(nachi, small)
    honest = quiet(nachi, rows(example, np.arange(12), sigma=False))
    np.testing.assert_allclose(stated.std_error, honest.std_error, rtol=0.05)
    assert np.all(stated.std_error > 10 * hand_std_error(nachi, small, 1 / stated.stiffness))


def test_repeats_with_their_own_noise_leave_the_noise_unknown(nachi, example) -> None:
    """One pose measured 12 times (different readings): 6 equations for 6 compliances from
    one distinct test, so no degree of freedom for the noise (the scatter of the repeats is
    not taken for it) and every joint rests on that one test."""
    data = rows(example, np.zeros(12, dtype=int), sigma=False)
    rng = np.random.default_rng(3)
    scale = np.array([1, 1, 1, 1e-3, 1e-3, 1e-3]) * 1e-3
    noisy = replace(data, displacement=data.displacement + rng.normal(0, 1, (12, 6)) * scale)
    result = quiet(nachi, noisy)
    assert result.n_tests == 12 and not result.identifiable.any()
    assert np.isnan(result.std_error).all() and np.isnan(result.sigma_mm)


def test_two_distinct_poses_repeated_give_six_degrees_of_freedom(nachi, example) -> None:
    """Two poses, six readings each: 12 distinct equations for 6 compliances. The noise is the
    lack of fit of the two poses' mean readings over those 6 degrees of freedom."""
    data = rows(example, np.repeat([0, 1], 6), sigma=False)
    rng = np.random.default_rng(4)
    scale = np.array([1, 1, 1, 1e-3, 1e-3, 1e-3]) * 5e-3
    noisy = replace(data, displacement=data.displacement + rng.normal(0, 1, (12, 6)) * scale)
    result = quiet(nachi, noisy)
    q = nachi.joints_from_controller(noisy.joints_deg[[0, 6]])
    A, _, _ = design_matrix(nachi, q, noisy.wrench[[0, 6]])
    means = noisy.displacement.reshape(2, 6, 6).mean(axis=1)
    lack = means - np.einsum("nri,i->nr", A, 1.0 / result.stiffness)
    # the translations' share of the 6 degrees of freedom is 3; six readings per mean
    expected = np.sqrt(6 * np.sum(lack[:, :3] ** 2) / 3)
    assert result.sigma_mm == pytest.approx(expected, rel=1e-6)
