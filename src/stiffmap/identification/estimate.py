"""Joint stiffness from measured TCP displacements under known loads: weighted non-negative
least squares on the compliances, standard errors, 95 % intervals, identifiability,
leave-one-test-out errors and outliers.

The model is :mod:`stiffmap.identification.model` (``δ = J · diag(Jᵀ w) · c``). :func:`identify`
solves it by weighted linear least squares with ``c ≥ 0`` (SciPy's ``lsq_linear``); with
``geometric=True`` the load's geometric stiffness ``K_g = ∂(Jᵀ w)/∂q`` (Chen & Kao) is included
by iteration: ``Kq Δq = τ + K_g Δq``.

Units: lengths mm, angles rad (controller joint values in files: degrees), forces N, moments
N·mm, joint stiffness N·mm/rad in the API (N·m/rad in files and reports). Frames: wrenches,
displacements and rotation vectors are in the robot's base (world) frame.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace
from datetime import date as Date

import numpy as np
from numpy.typing import NDArray

from stiffmap.errors import InputError
from stiffmap.identification.measurements import Measurements
from stiffmap.identification.model import AXES, IdentifiabilityWarning, design_matrix
from stiffmap.model.robot import Robot
from stiffmap.reference.stiffness import condition_number
from stiffmap.status import Status

__all__ = ["Identification", "identified_robot", "identify"]

MAX_RELATIVE_SE = 0.5
"""A joint whose relative standard error exceeds this is flagged as not identifiable."""
MAX_VIF = 1e6
"""A joint whose column's variance inflation factor ``1/(1 − R²)`` (on the column regressed on
the others) exceeds this is flagged as nearly dependent on others."""
OUTLIER_SIGMA = 4.0
"""A residual beyond this many standard deviations is reported as an outlier."""
SINGULAR_CONDITION = 1e3
"""A test pose whose scaled Jacobian's condition number exceeds this has status singular."""


@dataclass(frozen=True, eq=False)
class Identification:
    """The identified joint stiffnesses and how well the tests determine them.

    Attributes
    ----------
    stiffness
        ``(6,)`` identified joint stiffness, N·mm/rad; NaN for a joint that no test loads,
        ``inf`` where the compliance hit its bound 0.
    std_error
        ``(6,)`` standard error of each stiffness (delta method, ``se(c)/c²``), N·mm/rad.
    ci95
        ``(6, 2)`` 95 % confidence interval of each stiffness, N·mm/rad: the inverted interval
        of the compliance, ``[1/c_hi, 1/c_lo]`` (upper bound ``inf`` when ``c_lo ≤ 0``).
    identifiable
        ``(6,)`` False for a joint whose relative standard error exceeds
        :data:`MAX_RELATIVE_SE` or whose column is nearly dependent on others.
    reasons
        ``(6,)`` for each joint not identifiable, why and which tests would excite it; else "".
    correlation
        ``(6, 6)`` correlation matrix of the estimates (NaN rows for unloaded joints).
    rms_residual
        ``(6,)`` RMS residual per axis: dx, dy, dz in mm, rx, ry, rz in rad (NaN if not measured).
    loo_rms_mm, loo_rms_rad
        RMS leave-one-test-out prediction error of the translations (mm) and rotations (rad,
        NaN if not measured), of the unconstrained linear fit.
    sigma_mm, sigma_rad
        Noise level used for the weights: the file's (median), or estimated from the residuals.
    noise_estimated
        True when the noise levels were estimated (no sigma columns).
    condition_number
        2-norm condition number of the weighted design with unit-norm columns (``inf`` when a
        joint is not loaded at all).
    predicted, measured
        ``(n, 6)`` displacements, base frame (mm, rad; NaN rotations when not measured).
    outliers
        ``(line, axis, residual in σ)`` of every residual beyond :data:`OUTLIER_SIGMA`.
    test_status
        ``(n,)`` :class:`~stiffmap.status.Status` of each test pose (ok, singular, joint limit).
    warnings
        The messages of the warnings issued.
    n_tests, source, geometric
        Number of tests, the measurement file, whether the geometric stiffness was included.
    """

    stiffness: NDArray[np.float64]
    std_error: NDArray[np.float64]
    ci95: NDArray[np.float64]
    identifiable: NDArray[np.bool_]
    reasons: tuple[str, ...]
    correlation: NDArray[np.float64]
    rms_residual: NDArray[np.float64]
    loo_rms_mm: float
    loo_rms_rad: float
    sigma_mm: float
    sigma_rad: float
    noise_estimated: bool
    condition_number: float
    predicted: NDArray[np.float64]
    measured: NDArray[np.float64]
    outliers: tuple[tuple[int, str, float], ...]
    test_status: NDArray[np.int64]
    warnings: tuple[str, ...]
    n_tests: int
    source: str
    geometric: bool

    @property
    def rms_residual_mm(self) -> float:
        """RMS translational residual over the three axes, mm."""
        return float(np.sqrt(np.mean(self.rms_residual[:3] ** 2)))


def _test_status(robot: Robot, q: NDArray, J: NDArray) -> NDArray[np.int64]:
    """``(n,)`` Status code of each test pose: joint limit, singular (condition number of the
    scaled Jacobian beyond SINGULAR_CONDITION) or ok."""
    status = np.full(len(q), int(Status.OK), dtype=np.int64)
    status[condition_number(J, robot.reach) > SINGULAR_CONDITION] = int(Status.SINGULAR)
    status[~robot.within_limits(q)] = int(Status.JOINT_LIMIT)
    return status


def identify(
    robot: Robot,
    measurements: Measurements,
    *,
    geometric: bool = False,
    max_iterations: int = 20,
) -> Identification:
    """Identify the six joint stiffnesses from measured TCP displacements under known loads.

    Parameters
    ----------
    robot
        The robot (its geometry; its joint stiffness is not used).
    measurements
        The tests, with displacements (:func:`~stiffmap.identification.read_measurements`).
    geometric
        Include the load's geometric stiffness (``K_g``) by fixed-point iteration.
    max_iterations
        Iterations of the noise-level estimate and of the geometric term.

    Returns
    -------
    Identification
        Stiffness N·mm/rad with standard errors, 95 % intervals, identifiability, residuals.

    Without sigma columns, the noise levels of translations and rotations are estimated
    separately from their residuals (iteratively reweighted). Standard errors use the residual
    variance and the weighted normal matrix: ``Cov(c) = s² (AᵀWA)⁻¹`` with ``n_obs − p``
    degrees of freedom; the intervals use Student's t.

    Raises
    ------
    InputError
        No displacements, or fewer observations than loaded joints.
    """
    src = measurements.source
    if measurements.displacement is None:
        raise InputError(src, None, "no displacement columns (dx_mm, dy_mm, dz_mm): a plan?")
    m = 6 if measurements.has_rotations else 3
    n = measurements.n_tests
    q = robot.joints_from_controller(measurements.joints_deg)
    wrench = measurements.wrench
    y = measurements.displacement[:, :m]
    A, J, tau = design_matrix(robot, q, wrench)
    group = np.arange(m) >= 3  # False: translation rows, True: rotation rows
    sig_file = [measurements.sigma_mm, measurements.sigma_rad]
    estimated = sig_file[0] is None or (m == 6 and sig_file[1] is None)
    for name, s in (("sigma_mm", sig_file[0]), ("sigma_rad", sig_file[1])):
        if s is not None and not np.all(np.isfinite(s) & (s > 0)):
            raise InputError(src, name, "expected standard deviations > 0")
    sigma = np.ones((n, m))
    for g, s in enumerate(sig_file[: 1 + (m == 6)]):
        if s is not None:
            sigma[:, group == bool(g)] = s[:, None]

    c = np.full(6, np.nan)
    dq = None
    for _ in range(max_iterations if (estimated or geometric) else 1):
        if geometric:
            A, _, tau = design_matrix(robot, q, wrench, dq)
        c_new, active = _solve(A[:, :m, :], y, sigma)
        resid = y - np.einsum("nri,i->nr", A[:, :m, :], np.nan_to_num(c_new))
        for g, s in enumerate(sig_file[: 1 + (m == 6)]):
            if s is None:  # re-estimate this group's noise level from its residuals
                cols = group == bool(g)
                dof = resid[:, cols].size * (1.0 - active.sum() / resid.size)
                level = math.sqrt(float(np.sum(resid[:, cols] ** 2)) / max(dof, 1.0))
                sigma[:, cols] = max(level, np.finfo(float).tiny)
        if geometric:  # the joint deflection under this estimate: Kq Δq = τ + K_g Δq
            dq = np.nan_to_num(c_new) * tau
        converged = np.allclose(c_new, c, rtol=1e-10, atol=0.0, equal_nan=True)
        c = c_new
        if converged:
            break
    return _report(robot, measurements, q, J, A[:, :m, :], y, sigma, c, active, estimated,
                   geometric)  # fmt: skip


def _solve(A: NDArray, y: NDArray, sigma: NDArray) -> tuple[NDArray, NDArray]:
    """Weighted non-negative least squares: ``c (6,)`` (NaN for unloaded joints) and the mask
    ``(6,)`` of joints that take part in the fit."""
    Aw = (A / sigma[:, :, None]).reshape(-1, 6)
    yw = (y / sigma).reshape(-1)
    norm = np.linalg.norm(Aw, axis=0)
    active = norm > 1e-12 * max(float(norm.max()), np.finfo(float).tiny)
    if Aw.shape[0] <= active.sum():
        raise InputError(
            "measurements",
            None,
            f"{Aw.shape[0]} measured values cannot determine {int(active.sum())} joint "
            "stiffnesses: give more tests",
        )
    # SciPy's solvers are imported on use: scipy.optimize takes about 0.3 s to import, paid
    # by every command otherwise.
    from scipy.optimize import lsq_linear

    c = np.full(6, np.nan)
    if active.any():
        x = lsq_linear(Aw[:, active] / norm[active], yw, bounds=(0.0, np.inf), method="bvls").x
        c[active] = x / norm[active]
    return c, active


def _report(
    robot: Robot,
    meas: Measurements,
    q: NDArray,
    J: NDArray,
    A: NDArray,
    y: NDArray,
    sigma: NDArray,
    c: NDArray,
    active: NDArray,
    estimated: bool,
    geometric: bool,
) -> Identification:
    n, m, _ = A.shape
    Aw = A / sigma[:, :, None]
    flat = Aw.reshape(-1, 6)
    norm = np.linalg.norm(flat, axis=0)
    cn = np.nan_to_num(c)
    resid = y - np.einsum("nri,i->nr", A, cn)
    rw = resid / sigma
    from scipy import special  # imported on use, as lsq_linear

    dof = flat.shape[0] - int(active.sum())
    s2 = float(np.sum(rw**2)) / dof
    cond, vif, G = _covariance(flat, norm, active)
    with np.errstate(divide="ignore", invalid="ignore"):
        cov = s2 * G
        se_c = np.sqrt(np.diag(cov))
        tq = float(special.stdtrit(dof, 0.975))  # Student's t quantile, scipy.stats.t.ppf's own
        lo, hi = c - tq * se_c, c + tq * se_c
        k = 1.0 / c
        se_k = se_c / c**2
        ci = np.stack([1.0 / hi, np.where(lo > 0, 1.0 / lo, np.inf)], axis=1)
        rel = se_c / c
        d = np.sqrt(np.diag(cov))
        corr = cov / np.outer(d, d)
    rel = np.where(np.isnan(rel), np.inf, rel)
    identifiable = (rel <= MAX_RELATIVE_SE) & (vif <= MAX_VIF)
    reasons = tuple(
        "" if identifiable[i] else _reason(i, J, meas, A, active, rel, vif, corr) for i in range(6)
    )
    loo = _leave_one_out(Aw, G, active, rw) * sigma
    predicted = np.full((n, 6), np.nan)
    predicted[:, :m] = y - resid
    measured = np.full((n, 6), np.nan)
    measured[:, :m] = y
    rms = np.full(6, np.nan)
    rms[:m] = np.sqrt(np.mean(resid**2, axis=0))
    outliers = _outliers(meas, rw, s2)
    status = _test_status(robot, q, J)
    messages = _messages(meas, identifiable, reasons, outliers, status)
    for message in messages:
        warnings.warn(message, IdentifiabilityWarning, stacklevel=3)
    rot = m == 6
    return Identification(
        stiffness=k,
        std_error=se_k,
        ci95=ci,
        identifiable=identifiable,
        reasons=reasons,
        correlation=corr,
        rms_residual=rms,
        loo_rms_mm=float(np.sqrt(np.mean(loo[:, :3] ** 2))),
        loo_rms_rad=float(np.sqrt(np.mean(loo[:, 3:] ** 2))) if rot else math.nan,
        sigma_mm=float(np.median(sigma[:, 0])),
        sigma_rad=float(np.median(sigma[:, 3])) if rot else math.nan,
        noise_estimated=estimated,
        condition_number=cond,
        predicted=predicted,
        measured=measured,
        outliers=outliers,
        test_status=status,
        warnings=tuple(messages),
        n_tests=n,
        source=meas.source,
        geometric=geometric,
    )


def _covariance(flat: NDArray, norm: NDArray, active: NDArray) -> tuple[float, NDArray, NDArray]:
    """From the weighted design ``flat (n_obs, 6)`` and its column norms: the condition
    number of the loaded joints' unit-norm columns (``inf`` unless every joint is loaded),
    each joint's variance inflation factor ``(6,)`` and ``G = (AᵀWA)⁻¹ (6, 6)`` (NaN outside
    the loaded joints)."""
    scaled = flat[:, active] / norm[active]
    _, sv, Vt = np.linalg.svd(scaled, full_matrices=False)
    cond = float(sv[0] / sv[-1]) if active.all() and sv[-1] > 0 else math.inf
    with np.errstate(divide="ignore", invalid="ignore"):
        G_scaled = np.linalg.pinv(scaled.T @ scaled, rcond=1e-15, hermitian=True)
        vif = np.full(6, np.inf)  # unit-norm columns, uncentred: diag((AᵀA)⁻¹) = 1/(1 − R²)
        vif[active] = np.sum(Vt.T**2 / np.maximum(sv, np.finfo(float).tiny) ** 2, axis=1)
        G = np.full((6, 6), np.nan)
        G[np.ix_(active, active)] = G_scaled / np.outer(norm[active], norm[active])
    return cond, vif, G


def _leave_one_out(Aw: NDArray, G: NDArray, active: NDArray, rw: NDArray) -> NDArray:
    """Weighted leave-one-test-out prediction errors ``(n, m)``: ``e_t / (I − H_tt)`` per
    test block of the weighted linear fit (``Aw (n, m, 6)``, weighted residuals ``rw``)."""
    m = Aw.shape[1]
    Gw = np.zeros((6, 6))
    Gw[np.ix_(active, active)] = G[np.ix_(active, active)]
    H = np.einsum("nri,ij,nsj->nrs", Aw, Gw, Aw)
    return np.linalg.solve(np.eye(m) - H, rw[..., None])[..., 0]


def _outliers(meas: Measurements, rw: NDArray, s2: float) -> tuple[tuple[int, str, float], ...]:
    """``(line, axis, residual in σ)`` of every weighted residual beyond OUTLIER_SIGMA."""
    standard = rw / math.sqrt(s2) if s2 > 0 else np.zeros_like(rw)
    rows, axes = np.nonzero(np.abs(standard) > OUTLIER_SIGMA)
    return tuple(
        (int(meas.line_numbers[r]), AXES[a], float(standard[r, a]))
        for r, a in zip(rows, axes, strict=True)
    )


def _reason(
    i: int,
    J: NDArray,
    meas: Measurements,
    A: NDArray,
    active: NDArray,
    rel: NDArray,
    vif: NDArray,
    corr: NDArray,
) -> str:
    """Why joint ``i`` is not identifiable and which tests would excite it."""
    name = f"k{i + 1}"
    tau = np.einsum("nr,nr->n", J[:, :, i], meas.wrench)
    lever = np.linalg.norm(J[:, :3, i], axis=1)  # |z_i × (p − o_i)|, mm
    if not active[i]:
        if np.max(np.abs(tau)) == 0 or np.max(np.abs(tau)) < 1e-9 * np.max(np.abs(meas.wrench)):
            return (
                f"{name}: no test loads joint {i + 1} (its torque is zero in every test); "
                f"apply forces with a lever arm about its axis, or moments along it"
            )
        if not meas.has_rotations and np.max(lever) < 1e-9 * max(1.0, np.max(np.abs(J[:, :3]))):
            return (
                f"{name}: joint {i + 1} turns the TCP without moving it (the TCP is on its "
                f"axis); apply moments about it (a load on a lever) and measure rotations "
                f"(rx_rad, ry_rad, rz_rad)"
            )
        return f"{name}: no measured displacement depends on joint {i + 1}; vary the poses"
    if vif[i] > MAX_VIF:
        partners = [f"k{j + 1}" for j in np.argsort(-np.abs(np.nan_to_num(corr[i])))
                    if j != i and abs(np.nan_to_num(corr[i, j])) > 0.5]  # fmt: skip
        with_ = f" ({', '.join(partners)})" if partners else ""
        return (
            f"{name}: its effect is nearly the same as other joints'{with_}; vary the pose "
            f"between tests (other joint angles and load directions)"
        )
    if not np.isfinite(rel[i]):
        return (
            f"{name}: the compliance estimate is 0 (its bound), no finite stiffness fits; add "
            f"tests with a larger torque about joint {i + 1}"
        )
    return (
        f"{name}: relative standard error {rel[i]:.0%} exceeds {MAX_RELATIVE_SE:.0%}; "
        f"add tests with a larger torque about joint {i + 1} (largest so far "
        f"{np.max(np.abs(tau)) / 1000:.3g} N·m) or larger loads"
    )


def _messages(
    meas: Measurements,
    identifiable: NDArray,
    reasons: tuple[str, ...],
    outliers: tuple[tuple[int, str, float], ...],
    status: NDArray,
) -> list[str]:
    out = []
    if not identifiable.all():
        names = ", ".join(f"k{i + 1}" for i in np.flatnonzero(~identifiable))
        out.append(
            f"{meas.source}: not identifiable from these tests: {names}. "
            + " ".join(r for r in reasons if r)
        )
    for line, axis, value in outliers:
        out.append(f"{meas.source}: line {line}: outlier residual {axis} = {value:+.1f} σ")
    for code in (Status.JOINT_LIMIT, Status.SINGULAR):
        bad = meas.line_numbers[status == int(code)]
        if len(bad):
            shown = ", ".join(str(v) for v in bad[:10]) + (" ..." if len(bad) > 10 else "")
            out.append(f"{meas.source}: test pose {code.label} on line(s) {shown}")
    return out


def identified_robot(robot: Robot, result: Identification, *, date: Date | None = None) -> Robot:
    """``robot`` with the identified stiffness of every identifiable joint and a
    ``stiffness_source`` naming the measurement file, the number of tests, the date and the RMS
    residual; a joint not identified keeps its value, and the source says so."""
    keep = ~result.identifiable | ~np.isfinite(result.stiffness)
    k = np.where(keep, robot.joint_stiffness, result.stiffness)
    when = (date or Date.today()).isoformat()
    text = (
        f"identified from {result.source} ({result.n_tests} tests, {when}, RMS residual "
        f"{result.rms_residual_mm:.3g} mm) by weighted least squares"
    )
    if keep.any():
        names = ", ".join(f"k{i + 1}" for i in np.flatnonzero(keep))
        text += f"; {names} not identifiable, kept from: {robot.stiffness_source or 'not stated'}"
    return replace(robot, joint_stiffness=k, stiffness_source=text)
