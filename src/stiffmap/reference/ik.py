"""Inverse kinematics: closed form for ortho-parallel arms with a spherical wrist, else numeric.

The closed form follows the geometry of Brandstötter, Angerer & Hofbaur (2014), "An analytical
solution of the inverse kinematics problem of industrial serial manipulators with an
ortho-parallel basis and a spherical wrist", written directly in terms of the DH rows: it
applies when ``α1, α3 = ±90°``, ``α2 = 0``, ``α4 = −α5 = ±90°``, ``a4 = a5 = a6 = 0`` and
``d5 = 0`` (``d2 + d3`` is the lateral offset). It returns all eight solutions. A robot loaded
from URDF is tested for this geometry on its axis lines and converted to DH rows of this form
(:mod:`stiffmap.model.chain`); poses are solved in DH frame 0, ``base⁻¹ · T · tool⁻¹``.
Arms of the offset-wrist family (Universal Robots' geometry) have their own closed form
(:mod:`stiffmap.reference.ik_offset_wrist`); any other arm is solved numerically
(:mod:`stiffmap.reference.ik_numeric`).

Branches are named by three words, any of which may be left out:

* shoulder ``front`` / ``back``: the arm's first link points towards / away from the wrist
  centre (seen from above);
* elbow ``up`` / ``down``: the elbow lies above / below the line from the shoulder (joint 2)
  to the wrist centre, in the arm's plane;
* wrist ``noflip`` / ``flip``: ``sin θ5 ≥ 0`` / ``< 0`` (DH angle of joint 5).

For example ``"front-up"`` allows both wrists and takes the one nearest the reference.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from stiffmap.errors import InputError
from stiffmap.model.opw import OPWGeometry
from stiffmap.model.robot import require_robot
from stiffmap.model.rotations import transform_from_dh
from stiffmap.reference.ik_common import (
    LIMIT_SLACK,
    TWO_PI,
    IKResult,
    apply_limits,
    valid_poses,
    wrap_angle,
)
from stiffmap.reference.ik_numeric import MAX_ITER, TOL_MM, TOL_RAD, solve
from stiffmap.reference.ik_offset_wrist import offset_wrist_angles
from stiffmap.reference.ik_polish import polish
from stiffmap.status import Status
from stiffmap.validate import real_array

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from stiffmap.model.robot import Robot

__all__ = [
    "BRANCHES",
    "LIMIT_SLACK",
    "TWO_PI",
    "IKResult",
    "branch_mask",
    "ik",
    "ik_all",
    "ik_numeric",
    "ik_path",
    "wrap_angle",
]

BRANCHES = tuple(
    f"{s}-{e}-{w}" for s in ("front", "back") for e in ("up", "down") for w in ("noflip", "flip")
)
"""The eight closed-form branches (``"front-up-noflip"`` …), in the order of :func:`ik_all`'s
solution axis."""
_WORDS = ({"front": 0, "back": 1}, {"up": 0, "down": 1}, {"noflip": 0, "flip": 1})

#: Geometric singularity tolerances (see :func:`ik_all`).
SHOULDER_TOL_MM = 1e-6
ELBOW_TOL = 1e-7
WRIST_TOL = 1e-9


def branch_mask(branch: str | None) -> NDArray[np.bool_]:
    """``(8,)`` True for the branches a name such as ``"front-up"`` allows (``None``: all)."""
    mask = np.ones(8, dtype=bool)
    if branch is None:
        return mask
    words = branch.replace("/", "-").replace(" ", "-").replace(",", "-").lower().split("-")
    words = [w for w in words if w]
    seen: set[int] = set()
    for word in words:
        group = next((g for g, names in enumerate(_WORDS) if word in names), None)
        if group is None or group in seen:
            raise InputError(
                "branch",
                None,
                f"cannot read {branch!r}: expected up to one each of front|back, up|down, "
                "noflip|flip (e.g. 'front-up-noflip')",
            )
        seen.add(group)
        value = _WORDS[group][word]
        for k, name in enumerate(BRANCHES):
            if name.split("-")[group] != list(_WORDS[group])[value]:
                mask[k] = False
    return mask


def _principal_solutions(robot: Robot, T: NDArray) -> tuple[NDArray, NDArray]:
    """All eight closed-form solutions (ortho-parallel or offset-wrist family), wrapped to
    (−π, π], without joint limits; a near-ideal arm's polished on its true rows
    (:func:`stiffmap.reference.ik_polish.polish`). :func:`ik` and :func:`ik_path` polish only
    the solution they select (among the ideal arm's, by the same rule).

    Returns ``q (..., 8, 6)`` and a geometric status ``(..., 8)`` (OK, SINGULAR,
    UNREACHABLE or INVALID; NOT_CONVERGED where a polish failed).
    """
    q, status, T06 = _ideal_solutions(robot, T)
    if robot.ideal is None:
        return q, status
    return polish(robot, T06, q, status)


def _in_order(A: NDArray, B: NDArray) -> NDArray:
    """``A @ B`` for ``(..., 4, 4)`` and ``(4, 4)``, each entry summed over ``k = 0, 1, 2, 3``
    in turn: a pose at a singularity (the wrist centre on the joint-1 axis, where the
    rounding picks joint 1's free angle) then rounds as in the compiled kernel, whose flange
    pose sums in this order (``engine.kernels.ik.flange_pose``)."""
    out = A[..., :, 0, None] * B[0]
    for k in range(1, 4):
        out = out + A[..., :, k, None] * B[k]
    return out


def _ideal_solutions(robot: Robot, T: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """:func:`_principal_solutions` of the ideal arm (the robot's own rows when exact), and
    the flange poses ``T06 (..., 4, 4)`` in DH frame 0 they solve."""
    g: OPWGeometry = robot.opw
    valid = valid_poses(T)
    T = np.where(valid[..., None, None], T, np.eye(4))
    # T06 = base⁻¹ · T · tool⁻¹, the flange in DH frame 0 (base⁻¹ only for a non-identity base).
    T06 = _in_order(T, np.linalg.inv(robot.tool))
    if not robot.base_is_identity:
        T06 = robot.base_inv @ T06
    if g is None:  # the offset-wrist family (stiffmap.reference.ik_offset_wrist)
        tols = dict(shoulder_tol=SHOULDER_TOL_MM, elbow_tol=ELBOW_TOL, wrist_tol=WRIST_TOL)
        theta, status = offset_wrist_angles(robot.offset_wrist, T06, **tols)
        status[~valid] = Status.INVALID
        return wrap_angle(theta - robot.theta_offset), status, T06
    R = T06[..., :3, :3]
    p = T06[..., :3, 3]
    w = np.asarray(g.w)
    pw = p - g.d6 * (R[..., 0] * w[0] + R[..., 1] * w[1] + R[..., 2] * w[2])
    px, py, pz = pw[..., 0], pw[..., 1], pw[..., 2]

    # Joint 1: the wrist centre's distance from the joint-1 axis, less the lateral offset.
    rho2 = px * px + py * py - g.b * g.b
    unreach = rho2 < -1e-12
    rho = np.sqrt(np.maximum(rho2, 0.0))
    shoulder_sing = rho < SHOULDER_TOL_MM
    phi = np.arctan2(py, px)
    beta = np.arctan2(g.s1 * g.b, rho)
    th1 = np.stack([phi + beta, phi + np.pi - beta], axis=-1)  # (..., 2): front, back

    # Joints 2, 3: a planar two-link problem in frame 1.
    c1, s1 = np.cos(th1), np.sin(th1)
    X = px[..., None] * c1 + py[..., None] * s1 - g.a1
    Y = np.broadcast_to((g.s1 * (pz - g.d1))[..., None], X.shape)
    D = (X * X + Y * Y - g.a2**2 - g.l3**2) / (2.0 * g.a2 * g.l3)
    unreach_el = np.abs(D) > 1.0 + 1e-12
    Dc = np.clip(D, -1.0, 1.0)
    elbow_sing = np.sqrt(1.0 - Dc * Dc) < ELBOW_TOL
    gam = np.arccos(Dc)
    th2p = np.arctan2(Y, X) - np.arctan2(g.l3 * np.sin(gam), g.a2 + g.l3 * np.cos(gam))
    # Elbow point E = a2 (cos θ2, sin θ2); "up" when E is above the shoulder-wrist line.
    side = np.where(g.s1 * X >= 0, 1.0, -1.0)
    up_plus = side * (-Y * np.cos(th2p) + X * np.sin(th2p)) * g.a2 >= 0
    th2m = np.arctan2(Y, X) - np.arctan2(-g.l3 * np.sin(gam), g.a2 + g.l3 * np.cos(gam))
    gam_up = np.where(up_plus, gam, -gam)
    th2 = np.stack([np.where(up_plus, th2p, th2m), np.where(up_plus, th2m, th2p)], axis=-1)
    th3 = np.stack([gam_up, -gam_up], axis=-1) - g.psi  # (..., 2 shoulders, 2 elbows)
    th1 = np.broadcast_to(th1[..., None], th2.shape)

    # Joints 4-6: ZYZ decomposition of R03ᵀ R06 Rx(−α6) = Rz(θ4) Ry(σ5 θ5) Rz(θ6).
    alpha = robot.alpha if robot.ideal is None else robot.ideal.alpha
    R03 = (
        transform_from_dh(th1, 0.0, 0.0, alpha[0])
        @ transform_from_dh(th2, 0.0, 0.0, alpha[1])
        @ transform_from_dh(th3, 0.0, 0.0, alpha[2])
    )[..., :3, :3]
    M = np.swapaxes(R03, -1, -2) @ (R @ np.asarray(g.rx_alpha6_t))[..., None, None, :, :]
    sb = np.hypot(M[..., 0, 2], M[..., 1, 2])
    bet = np.arctan2(sb, M[..., 2, 2])
    wrist_sing = sb < WRIST_TOL
    th4 = np.where(wrist_sing, 0.0, np.arctan2(M[..., 1, 2], M[..., 0, 2]))
    # θ6 from N = Ry(−β) Rz(−θ4) M = Rz(θ6), so that θ4, β, θ6 reproduce M to rounding even
    # near the singularity, where θ4 alone is ill-conditioned.
    c4, s4, cb = np.cos(th4), np.sin(th4), np.cos(bet)
    n00 = cb * (c4 * M[..., 0, 0] + s4 * M[..., 1, 0]) - sb * M[..., 2, 0]
    n10 = -s4 * M[..., 0, 0] + c4 * M[..., 1, 0]
    th6 = np.arctan2(n10, n00)
    sol_a = (th4, g.sigma5 * bet, th6)
    sol_b = (th4 + np.pi, -g.sigma5 * bet, th6 + np.pi)
    noflip, flip = (sol_a, sol_b) if g.sigma5 > 0 else (sol_b, sol_a)
    wrist = [np.stack([noflip[k], flip[k]], axis=-1) for k in range(3)]  # (..., 2, 2, 2)
    shape = wrist[0].shape
    theta = np.stack(
        [np.broadcast_to(x[..., None], shape) for x in (th1, th2, th3)] + wrist, axis=-1
    )
    q = wrap_angle(theta.reshape(*shape[:-3], 8, 6) - robot.theta_offset)

    status = np.full(q.shape[:-1], Status.OK, dtype=np.int8)
    sing = (
        shoulder_sing[..., None, None, None]
        | elbow_sing[..., :, None, None]
        | wrist_sing[..., :, :, None]
    )
    status[np.broadcast_to(sing, shape).reshape(status.shape)] = Status.SINGULAR
    bad = unreach[..., None] | unreach_el
    status[np.broadcast_to(bad[..., None, None], shape).reshape(status.shape)] = Status.UNREACHABLE
    status[~valid] = Status.INVALID
    return q, status, T06


def ik_all(
    robot: Robot, T: ArrayLike, reference: ArrayLike | None = None
) -> tuple[NDArray[np.float64], NDArray[np.int8]]:
    """All eight closed-form solutions of TCP poses ``T (..., 4, 4)``.

    Each joint is taken modulo 2π within its limits, nearest ``reference`` (``(..., 6)``,
    default the robot's home). A geometric singularity is reported when the wrist centre is
    within ``SHOULDER_TOL_MM`` of the joint-1 axis, when ``|sin|`` of the elbow's bend is below
    ``ELBOW_TOL`` (stretched or folded arm) or when ``|sin θ5| < WRIST_TOL``.

    Returns
    -------
    q
        ``(..., 8, 6)`` radians, solutions in the order of :data:`BRANCHES`; NaN where unusable.
    status
        ``(..., 8)`` :class:`~stiffmap.status.Status` codes.
    """
    if not robot.closed_form:
        raise InputError(
            "robot", robot.name, "not ortho-parallel with a spherical wrist: no closed-form IK"
        )
    T = real_array(T, "T")
    if T.shape[-2:] != (4, 4):
        raise ValueError(f"T must have shape (..., 4, 4), got {T.shape}")
    q, status = _principal_solutions(robot, T)
    ref = robot.home if reference is None else real_array(reference, "reference")
    ref = np.where(np.isfinite(ref), ref, robot.home)
    return apply_limits(robot, q, status, np.broadcast_to(ref, (*T.shape[:-2], 6)))


def _select(
    q: NDArray, status: NDArray, mask: NDArray, reference: NDArray
) -> tuple[NDArray, NDArray, NDArray]:
    """Among allowed solutions, the usable one nearest ``reference``; else the mildest failure."""
    usable = (status <= Status.SINGULAR) & mask
    dist = np.sum((q - reference[..., None, :]) ** 2, axis=-1)
    # Prefer OK over SINGULAR, then the nearest.
    key = np.where(usable, dist + np.where(status == Status.OK, 0.0, 1e6), np.inf)
    pick = np.argmin(key, axis=-1)
    any_usable = np.any(usable, axis=-1)
    fail = np.argmin(np.where(mask, status, 127), axis=-1)
    pick = np.where(any_usable, pick, fail)
    q_sel = np.take_along_axis(q, pick[..., None, None], axis=-2)[..., 0, :]
    st_sel = np.take_along_axis(status, pick[..., None], axis=-1)[..., 0]
    return q_sel, st_sel, np.where(any_usable, pick, -1).astype(np.int8)


def ik(
    robot: Robot, T: ArrayLike, branch: str | None = None, q_prev: ArrayLike | None = None
) -> IKResult:
    """Inverse kinematics of TCP poses ``T (..., 4, 4)`` (mm).

    Parameters
    ----------
    robot
        The robot; its closed form is used when its geometry allows, else :func:`ik_numeric`.
    T
        ``(..., 4, 4)`` TCP poses in the base (world) frame; the closed form solves
        ``base⁻¹ · T · tool⁻¹`` in DH frame 0.
    branch
        Branch name (see the module docstring); ``None`` allows all eight.
    q_prev
        ``(..., 6)`` reference configuration, radians: among the allowed valid solutions the
        one nearest it is taken, each joint modulo 2π nearest it. Default: the robot's home.

    Returns
    -------
    IKResult
    """
    require_robot(robot)
    if not robot.closed_form:
        return ik_numeric(robot, T, q0=q_prev, mask=None if branch is None else branch_mask(branch))
    T = real_array(T, "T")
    ref = robot.home if q_prev is None else real_array(q_prev, "q_prev")
    ref = np.broadcast_to(np.where(np.isfinite(ref), ref, robot.home), (*T.shape[:-2], 6))
    if robot.ideal is None:
        q, status = ik_all(robot, T, reference=ref)
        q_sel, st_sel, idx = _select(q, status, branch_mask(branch), ref)
        return IKResult(q=q_sel, status=st_sel, branch=idx)
    if T.shape[-2:] != (4, 4):
        raise ValueError(f"T must have shape (..., 4, 4), got {T.shape}")
    q_raw, st_raw, T06 = _ideal_solutions(robot, T)
    q, status = apply_limits(robot, q_raw, st_raw, ref)
    q_sel, st_sel, idx = _select(q, status, branch_mask(branch), ref)
    return _polish_selected(robot, T06, q_sel, st_sel, idx, ref)


def _polish_selected(
    robot: Robot, T06: NDArray, q: NDArray, status: NDArray, branch: NDArray, ref: NDArray
) -> IKResult:
    """A near-ideal arm's selected solutions ``q (..., 6)`` (of its ideal arm, chosen by the
    usual rule) polished on the true rows towards ``T06 (..., 4, 4)``, each joint then taken
    modulo 2π within the limits nearest ``ref (..., 6)``; NOT_CONVERGED or JOINT_LIMIT (branch
    −1) where that fails."""
    q_p, st_p = polish(robot, T06, q[..., None, :], status[..., None])
    q_l, st_l = apply_limits(robot, q_p, st_p, ref)
    q_l, st_l = q_l[..., 0, :], st_l[..., 0]
    lost = (status <= Status.SINGULAR) & (st_l > Status.SINGULAR)
    return IKResult(q=q_l, status=st_l, branch=np.where(lost, -1, branch).astype(np.int8))


def ik_path(
    robot: Robot, T: ArrayLike, branch: str | None = None, q_start: ArrayLike | None = None
) -> IKResult:
    """IK along paths: ``T (..., N, 4, 4)`` with the path on axis −3.

    The first point takes the allowed solution nearest ``q_start`` (default home); every later
    point stays on the allowed branches (as a controller's linear motion keeps its
    configuration) and takes the valid solution nearest the previous solved point, each joint
    modulo 2π, so joints with a range beyond ±180° do not jump.

    Returns an :class:`IKResult` with arrays of shape ``(..., N, 6)`` and ``(..., N)``.
    """
    T = real_array(T, "T")
    if T.ndim < 3:
        raise ValueError(f"T must have shape (..., N, 4, 4), got {T.shape}")
    batch, n = T.shape[:-3], T.shape[-3]
    prev = np.broadcast_to(robot.home if q_start is None else q_start, (*batch, 6)).astype(float)
    q_out = np.empty((*batch, n, 6))
    st_out = np.empty((*batch, n), dtype=np.int8)
    br_out = np.empty((*batch, n), dtype=np.int8)
    if not robot.closed_form:
        mask = None if branch is None else branch_mask(branch)
        for i in range(n):
            res = ik_numeric(robot, T[..., i, :, :], q0=prev, mask=mask)
            q_out[..., i, :], st_out[..., i], br_out[..., i] = res.q, res.status, res.branch
            prev = np.where((res.status <= Status.SINGULAR)[..., None], res.q, prev)
        return IKResult(q=q_out, status=st_out, branch=br_out)
    q_raw, st_raw, T06 = _ideal_solutions(robot, T)
    mask = branch_mask(branch)
    for i in range(n):
        q_i, st_i = apply_limits(robot, q_raw[..., i, :, :], st_raw[..., i, :], prev)
        q_sel, st_sel, idx = _select(q_i, st_i, mask, prev)
        if robot.ideal is not None:
            res = _polish_selected(robot, T06[..., i, :, :], q_sel, st_sel, idx, prev)
            q_sel, st_sel, idx = res.q, res.status, res.branch
        q_out[..., i, :], st_out[..., i], br_out[..., i] = q_sel, st_sel, idx
        prev = np.where((st_sel <= Status.SINGULAR)[..., None], q_sel, prev)
    return IKResult(q=q_out, status=st_out, branch=br_out)


def ik_numeric(
    robot: Robot,
    T: ArrayLike,
    q0: ArrayLike | None = None,
    *,
    tol_mm: float = TOL_MM,
    tol_rad: float = TOL_RAD,
    max_iter: int = MAX_ITER,
    mask: NDArray[np.bool_] | None = None,
) -> IKResult:
    """Numeric IK for any 6R DH arm: Levenberg–Marquardt from ``q0`` (``(..., 6)``, default
    home), then from fixed starts spread over joint space (:mod:`stiffmap.reference.ik_numeric`),
    keeping only solutions on the branches ``mask (8,)`` allows (:func:`branch_mask`; ``None``:
    all), each solution's branch told from its joint values
    (:func:`stiffmap.reference.ik_numeric.branch_of`).

    ``UNREACHABLE`` at once when the pose is shown out of reach
    (:func:`stiffmap.reference.ik_numeric.beyond_reach`), ``NOT_CONVERGED`` when no start
    meets ``tol_mm`` / ``tol_rad`` within ``max_iter`` steps, ``JOINT_LIMIT`` when solutions
    were found only outside the limits.
    """
    return solve(robot, T, q0, tol_mm=tol_mm, tol_rad=tol_rad, max_iter=max_iter, mask=mask)
