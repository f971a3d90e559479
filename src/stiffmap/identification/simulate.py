"""Simulated measurements: the displacements the model predicts for planned tests, plus
Gaussian noise, linearised or from the loaded equilibrium.

Units: lengths mm, angles rad (controller joint values: degrees), forces N, moments N·mm,
joint stiffness N·mm/rad; wrenches and displacements in the robot's base frame.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from stiffmap.errors import InputError
from stiffmap.identification.measurements import Measurements
from stiffmap.model.robot import Robot
from stiffmap.model.rotations import rotvec_from_matrix
from stiffmap.reference.kinematics import fk, jacobian

__all__ = ["simulate_measurements"]


def simulate_measurements(
    robot: Robot,
    plan: Measurements,
    noise_mm: float,
    *,
    noise_rad: float | None = None,
    seed: int = 0,
    nonlinear: bool = False,
) -> Measurements:
    """The displacements the model predicts for the tests of ``plan``, plus Gaussian noise.

    Parameters
    ----------
    robot
        The robot with the (known) joint stiffness to simulate, N·mm/rad.
    plan
        The tests (poses in controller degrees, wrenches N and N·mm, base frame).
    noise_mm, noise_rad
        Standard deviation of the noise on each translation (mm) and rotation (rad); rotations
        are simulated when ``noise_rad`` is given (default: when the plan has ``sigma_rad``,
        with that value).
    seed
        Seed of the noise (``numpy.random.default_rng``).
    nonlinear
        Instead of the linearised ``δ = J Kq⁻¹ Jᵀ w``, solve the equilibrium
        ``Kq Δq = J(q + Δq)ᵀ w`` (fixed point) and return ``FK(q + Δq) − FK(q)`` (the rotation
        as the rotation vector of ``R(q + Δq) R(q)ᵀ``).

    Returns
    -------
    Measurements
        The plan's tests with ``displacement`` ``(n, 6)`` and ``sigma_mm`` (and ``sigma_rad``)
        set to the noise levels (``None`` where the noise is 0).
    """
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InputError("argument", "seed", f"expected an integer ≥ 0, got {seed!r}")
    for name, value in (("noise_mm", noise_mm), ("noise_rad", noise_rad)):
        if value is not None and not (math.isfinite(value) and value >= 0):
            raise InputError("argument", name, f"expected a finite number ≥ 0, got {value!r}")
    if noise_rad is None and plan.sigma_rad is not None:
        noise_rad = float(np.median(plan.sigma_rad))
    q = robot.joints_from_controller(plan.joints_deg)
    c = 1.0 / robot.joint_stiffness
    J = jacobian(robot, q, frame="base")
    if nonlinear:
        dq = c * np.einsum("nri,nr->ni", J, plan.wrench)
        for _ in range(50):
            dq_new = c * np.einsum("nri,nr->ni", jacobian(robot, q + dq, frame="base"), plan.wrench)
            done = np.max(np.abs(dq_new - dq)) < 1e-15
            dq = dq_new
            if done:
                break
        T0, T1 = fk(robot, q), fk(robot, q + dq)
        turn = rotvec_from_matrix(T1[:, :3, :3] @ np.swapaxes(T0[:, :3, :3], 1, 2))
        delta = np.concatenate([T1[:, :3, 3] - T0[:, :3, 3], turn], axis=1)
    else:
        delta = np.einsum("nri,ni->nr", J, c * np.einsum("nri,nr->ni", J, plan.wrench))
    rng = np.random.default_rng(seed)
    n = plan.n_tests
    rotations = noise_rad is not None
    delta[:, :3] += rng.normal(0.0, noise_mm, (n, 3))
    if rotations:
        delta[:, 3:] += rng.normal(0.0, noise_rad, (n, 3))
    else:
        delta[:, 3:] = np.nan
    return replace(
        plan,
        displacement=delta,
        sigma_mm=np.full(n, float(noise_mm)) if noise_mm > 0 else None,
        sigma_rad=np.full(n, float(noise_rad)) if rotations and noise_rad > 0 else None,
        has_rotations=rotations,
    )
