"""Experiment planning: test poses and loads chosen over a candidate set by a greedy
A-optimal design with exchange passes.

The design minimises the sum of the predicted *relative* variances of the compliances,
``Σ Var(c_i)/c_i²`` at the robot's current stiffness values (the model of
:mod:`stiffmap.identification.model` is linear in ``c``, so the information matrix does not
depend on ``c``; the current values only set the scale).

Units: lengths mm, angles rad (controller joint values: degrees), forces N, moments N·mm,
joint stiffness N·mm/rad; wrenches and the TCP region in the robot's base frame.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stiffmap.errors import InputError
from stiffmap.identification.measurements import Measurements
from stiffmap.identification.model import IdentifiabilityWarning, design_matrix
from stiffmap.model.robot import Robot, require_robot
from stiffmap.reference.kinematics import fk, jacobian
from stiffmap.reference.stiffness import condition_number

__all__ = ["Plan", "plan_experiment"]


@dataclass(frozen=True, eq=False)
class Plan:
    """A planned experiment and its predicted precision.

    Attributes
    ----------
    tests
        The tests (no displacements; ``sigma_mm`` and, when rotations are to be measured,
        ``sigma_rad`` set to the noise levels).
    predicted_std_error
        ``(6,)`` predicted standard error of each stiffness for the given noise, N·mm/rad, at
        the robot's current stiffness (``inf`` where the candidates cannot identify a joint).
    random_std_error
        ``(6,)`` the same for as many random reachable poses (within the joint limits, TCP in
        the region), each with one of the candidate loads drawn at random.
    criterion
        The design criterion, in words.
    n_candidate_poses
        How many reachable candidate poses the design chose from.
    """

    tests: Measurements
    predicted_std_error: NDArray[np.float64]
    random_std_error: NDArray[np.float64]
    criterion: str
    n_candidate_poses: int


def _information(A: NDArray, sigma: NDArray, scale: NDArray) -> NDArray:
    """Fisher information ``(..., 6, 6)`` of tests ``A (..., m, 6)`` with noise ``sigma (m,)``
    for the relative compliances ``c / scale``."""
    Aw = A * (scale / sigma[:, None])
    return np.einsum("...ri,...rj->...ij", Aw, Aw)


def _relative_se(info: NDArray, usable: NDArray) -> NDArray:
    """Predicted relative standard errors ``(6,)`` from an information matrix (inf where the
    joint is not usable or the matrix is singular there)."""
    out = np.full(6, np.inf)
    sub = info[np.ix_(usable, usable)]
    if np.linalg.matrix_rank(sub) == usable.sum():
        out[usable] = np.sqrt(np.clip(np.diag(np.linalg.inv(sub)), 0.0, None))
    return out


def _candidate_poses(
    robot: Robot,
    count: int,
    region: ArrayLike | None,
    rng: np.random.Generator,
    *,
    margin_deg: float = 10.0,
    max_condition: float = 50.0,
) -> NDArray:
    """``(≤ count, 6)`` random joint vectors (rad) within the limits less ``margin_deg`` (at
    most a tenth of the range), with the TCP in ``region`` (x0, x1, y0, y1, z0, z1 mm; default
    ``z ≥ 0``) and the scaled Jacobian's condition number below ``max_condition``. A
    continuous joint is sampled over one turn, ``[−π, π]``."""
    lo, hi = np.where(robot.continuous[:, None], [-np.pi, np.pi], robot.joint_limits).T
    margin = np.minimum(np.radians(margin_deg), 0.1 * (hi - lo))
    box = (
        np.array([-np.inf, np.inf, -np.inf, np.inf, 0.0, np.inf])
        if region is None
        else np.asarray(region, dtype=float)
    )
    if box.shape != (6,) or not np.all(box[1::2] > box[::2]):
        raise InputError("argument", "region", "expected x0 x1 y0 y1 z0 z1 with x0 < x1 etc.")
    found = []
    total = 0
    for _ in range(20):
        q = rng.uniform(lo + margin, hi - margin, (20 * count, 6))
        q = q[robot.within_controller_limits(q)]  # coupled limits: the box is an outer bound
        p = fk(robot, q)[:, :3, 3]
        q = q[np.all((p >= box[::2]) & (p <= box[1::2]), axis=1)]
        q = q[condition_number(jacobian(robot, q, frame="base"), robot.reach) < max_condition]
        found.append(q)
        total += len(q)
        if total >= count:
            break
    q = np.concatenate(found)[:count]
    if len(q) == 0:
        raise InputError("argument", "region", "no reachable pose of the robot has its TCP there")
    return q


_AXES = np.vstack([np.eye(3), -np.eye(3)])
"""±x, ±y, ±z: the force directions, in the base frame and in the tool frame."""
_FORCES_PER_POSE = 2 * len(_AXES)
"""Candidate force directions of a pose: ±x, ±y, ±z of the base frame and of the tool frame."""
_LEVERS = np.array([[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]])
"""Lever directions along ±x, ±y of the tool frame."""


def _candidate_wrenches(robot: Robot, q: NDArray, force_N: float, lever_mm: float) -> NDArray:
    """``(P, L, 6)`` wrenches per candidate pose: the force ``force_N`` along ±x, ±y, ±z of the
    base frame, applied at the TCP or, with ``lever_mm > 0``, at the end of a lever of that
    length along ±x or ±y of the tool frame."""
    R = fk(robot, q)[:, :3, :3]
    axes = _AXES * force_N  # (6, 3)
    dirs = np.concatenate(
        [np.broadcast_to(axes, (len(q), 6, 3)), np.einsum("pab,db->pda", R, axes)], axis=1
    )  # (P, 12, 3)
    if lever_mm > 0:
        levers_tool = _LEVERS * lever_mm
    else:
        levers_tool = np.zeros((1, 3))
    r = np.einsum("pab,lb->pla", R, levers_tool)  # (P, levers, 3) base frame
    f = np.broadcast_to(dirs[:, None], (len(q), len(levers_tool), 12, 3))
    moment = np.cross(r[:, :, None, :], f)
    return np.concatenate([f, moment], axis=-1).reshape(len(q), -1, 6)


def plan_experiment(
    robot: Robot,
    n_tests: int,
    force_N: float,
    noise_mm: float,
    *,
    noise_rad: float | None = None,
    lever_mm: float = 0.0,
    region: ArrayLike | None = None,
    n_candidates: int = 300,
    exchange_passes: int = 2,
    rounds: int = 3,
    seed: int = 0,
) -> Plan:
    """Choose ``n_tests`` poses and loads that minimise the predicted uncertainty of the
    identified stiffnesses (greedy A-optimal design with exchange passes, see the module).

    Parameters
    ----------
    robot
        The robot; its current joint stiffness (N·mm/rad) sets the scale of the relative errors.
    n_tests
        Number of tests to plan.
    force_N
        Magnitude of the test force, N.
    noise_mm
        Standard deviation of a measured translation, mm.
    noise_rad
        Standard deviation of a measured rotation, rad; rotations are measured only if given.
    lever_mm
        Length of a lever on the tool along which the force may be applied, mm (0: at the TCP);
        with rotations, a lever lets a joint whose axis passes through the TCP be identified.
    region
        ``(6,)`` TCP box ``x0, x1, y0, y1, z0, z1`` in the base frame, mm (default ``z ≥ 0``).
    n_candidates
        Number of random reachable candidate poses (joint limits less 10°, scaled Jacobian
        condition number below 50).
    exchange_passes
        Passes of the exchange step after the greedy selection.
    rounds
        Designs made in turn; after the first, each weighs the joints by the predicted relative
        variances of the one before, which pulls the design toward the worst-determined joint.
    seed
        Seed of the candidate poses and of the random comparison.

    Returns
    -------
    Plan
        The tests and the predicted standard errors, beside those of random tests.
    """
    require_robot(robot)
    for name, value in (("force_N", force_N), ("noise_mm", noise_mm), ("lever_mm", lever_mm)):
        if not (math.isfinite(value) and value >= 0 and (value > 0 or name == "lever_mm")):
            raise InputError("argument", name, f"expected a finite number > 0, got {value!r}")
    if noise_rad is not None and not (math.isfinite(noise_rad) and noise_rad > 0):
        raise InputError("argument", "noise_rad", f"expected a finite number > 0, got {noise_rad}")
    for name, value, low in (("tests", n_tests, 1), ("n_candidates", n_candidates, 1),
                             ("seed", seed, 0)):  # fmt: skip
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
            raise InputError("argument", name, f"expected an integer ≥ {low}, got {value!r}")
    # Before any work: at most one test per candidate pose and load.
    loads = _FORCES_PER_POSE * (len(_LEVERS) if lever_mm > 0 else 1)
    if n_tests > n_candidates * loads:
        raise InputError(
            "argument", "tests", f"expected at most {n_candidates * loads:,} tests (the "
            f"{n_candidates:,} candidate poses × {loads} loads to choose from), got {n_tests:,}"
        )  # fmt: skip
    rng = np.random.default_rng(seed)
    q = _candidate_poses(robot, n_candidates, region, rng)
    wrenches = _candidate_wrenches(robot, q, force_N, lever_mm)  # (P, L, 6)
    P, L, _ = wrenches.shape
    qq = np.repeat(q, L, axis=0)
    ww = wrenches.reshape(-1, 6)
    m = 6 if noise_rad is not None else 3
    A, _, _ = design_matrix(robot, qq, ww)
    sigma = np.array([noise_mm] * 3 + ([noise_rad] * 3 if m == 6 else []))
    scale = 1.0 / robot.joint_stiffness
    info = _information(A[:, :m, :], sigma, scale)  # (P*L, 6, 6)
    usable = np.diag(info.sum(axis=0)) > 1e-12 * np.trace(info.sum(axis=0))
    sub = info[:, usable][:, :, usable]
    weights = np.ones(int(usable.sum()))
    for _ in range(rounds):
        chosen = _greedy_a_optimal(sub, weights, n_tests, exchange_passes)
        variance = np.diag(np.linalg.inv(sub[chosen].sum(axis=0)))
        weights = variance / variance.max()
    if len(chosen) < n_tests:
        raise InputError("argument", "tests", f"only {len(chosen)} candidate tests available")
    # The comparison: as many random reachable poses (anywhere within the limits, TCP in the
    # region), each with one of the candidate loads at random.
    q_random = _candidate_poses(robot, n_tests, region, rng, margin_deg=0.0, max_condition=np.inf)
    w_random = _candidate_wrenches(robot, q_random, force_N, lever_mm)
    w_random = w_random[np.arange(len(q_random)), rng.integers(0, L, len(q_random))]
    A_random, _, _ = design_matrix(robot, q_random, w_random)
    info_random = _information(A_random[:, :m, :], sigma, scale).sum(axis=0)
    k = robot.joint_stiffness
    planned = _relative_se(info[chosen].sum(axis=0), usable) * k
    randomly = _relative_se(info_random, usable) * k
    tests = Measurements(
        joints_deg=robot.controller_from_joints(qq[chosen]),
        wrench=ww[chosen],
        sigma_mm=np.full(n_tests, float(noise_mm)),
        sigma_rad=np.full(n_tests, float(noise_rad)) if noise_rad is not None else None,
        has_moments=lever_mm > 0,
        has_rotations=noise_rad is not None,
        source="<plan>",
    )
    if not usable.all():
        names = ", ".join(f"k{i + 1}" for i in np.flatnonzero(~usable))
        warnings.warn(
            f"no candidate test identifies {names}: "
            + ("measure rotations (noise_rad) and " if noise_rad is None else "")
            + "apply moments (lever_mm > 0)",
            IdentifiabilityWarning,
            stacklevel=2,
        )
    return Plan(
        tests=tests,
        predicted_std_error=planned,
        random_std_error=randomly,
        criterion="A-optimal (sum of relative variances of the compliances), greedy + exchange",
        n_candidate_poses=P,
    )


def _greedy_a_optimal(info: NDArray, weights: NDArray, n: int, passes: int) -> NDArray[np.intp]:
    """Indices of ``n`` distinct candidates whose summed information ``info (M, p, p)`` has a
    small weighted ``trace(W · inverse)`` (``weights (p,)``): greedy additions, then exchanges
    that lower it."""
    M, p, _ = info.shape
    eps = 1e-9 * float(np.trace(info.mean(axis=0))) / p * np.eye(p)
    total = eps.copy()
    taken = np.zeros(M, dtype=bool)
    chosen: list[int] = []

    def best_addition(base: NDArray) -> tuple[int, float]:
        crit = np.einsum("mii,i->m", np.linalg.inv(base + info), weights)
        crit[taken] = np.inf
        j = int(np.argmin(crit))
        return j, float(crit[j])

    for _ in range(min(n, M)):
        j, _ = best_addition(total)
        chosen.append(j)
        taken[j] = True
        total = total + info[j]
    for _ in range(passes):
        improved = False
        for slot, old in enumerate(chosen):
            without = total - info[old]
            current = float(np.diag(np.linalg.inv(total)) @ weights)
            j, value = best_addition(without)
            if value < current * (1.0 - 1e-9):
                taken[old], taken[j] = False, True
                chosen[slot] = j
                total = without + info[j]
                improved = True
        if not improved:
            break
    return np.array(chosen, dtype=np.intp)
