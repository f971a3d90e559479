"""The evaluation pipeline pose → IK → J → K → index, compiled and as a NumPy reference.

The compiled functions (``*_compiled``, :func:`evaluate_poses`, :func:`evaluate_placements`)
run Numba kernels (:mod:`stiffmap._kernels`) in parallel over the poses, in chunks so that
memory beyond the inputs and outputs stays bounded. Their ``*_reference`` twins build the same
results from :mod:`stiffmap.ik`, :mod:`stiffmap.kinematics` and :mod:`stiffmap.stiffness`; the
tests hold the two to the same statuses and to 1e-9 relative in every value.

Indices (:data:`INDEX_NAMES`), all evaluated in the base frame, mm–N–rad units:

``"paper"``
    Wang et al.'s ``E = Σ kᵢᵢ + Σ_{i≠j} |kᵢⱼ|`` of ``K = J⁻ᵀ Kq J⁻¹`` (mixed units), larger is
    stiffer (:func:`stiffmap.stiffness.paper_index`).
``"displacement"``
    ``√λ_max(C_ttᵀ C_tt)`` of the compliance ``C = J Kq⁻¹ Jᵀ``, mm/N, smaller is stiffer
    (:func:`stiffmap.stiffness.displacement_index`).
``"min_stiffness"``
    ``1 / λ_max(C_tt)``, N/mm, larger is stiffer
    (:func:`stiffmap.stiffness.min_translational_stiffness`).
``"deflection"``
    ``|translation of C F|``, mm, under the wrench ``F`` of a :class:`~stiffmap.loads.ToolLoad`
    at the solved pose; smaller is better (:func:`stiffmap.stiffness.deflection`).

With ``geometric=True`` (needs a load) the load's geometric stiffness ``K_g``
(:func:`stiffmap.stiffness.geometric_stiffness`) enters as ``K = J⁻ᵀ (Kq − K_g) J⁻¹`` and
``C = J (Kq − K_g)⁻¹ Jᵀ``.

Status of a pose: the IK status, raised to SINGULAR where the scaled Jacobian's condition
number exceeds :data:`stiffmap.stiffness.SINGULAR_COND` (the rule of
:func:`stiffmap.stiffness.cartesian_stiffness`, with its default length
:data:`~stiffmap.stiffness.DEFAULT_LENGTH_MM`).
Values are NaN where the status is worse than SINGULAR; at SINGULAR the paper index is NaN
(``K`` is unbounded) while the compliance-based indices are finite.

When the branch allows one shoulder and one elbow (``"front-up"``, the study's default) the
compiled pipeline skips what cannot change a result: the choice between the two wrists (same
status, and the same ``K`` and ``C``, the flip negating one Jacobian column) and the angles of
joints whose range spans a full turn (they always fit their limits). Whether a joint fits does
not depend on the reference configuration within the limits, so along a path no point then
depends on the previous one; values and statuses are those of the reference.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING

import numpy as np

from stiffmap import _kernels as kern
from stiffmap import stiffness
from stiffmap.errors import InputError
from stiffmap.ik import LIMIT_SLACK, IKResult, branch_mask, ik, ik_path
from stiffmap.kinematics import fk, jacobian
from stiffmap.loads import ToolLoad
from stiffmap.placement import TOOL_DOWN, place_points, tcp_poses
from stiffmap.status import Status

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from stiffmap.robot import Robot

__all__ = [
    "AGGREGATES",
    "INDEX_NAMES",
    "PlacementResult",
    "evaluate_placements",
    "evaluate_placements_reference",
    "evaluate_poses",
    "evaluate_poses_reference",
    "fk_compiled",
    "ik_compiled",
    "jacobian_compiled",
]

#: Index name → (kernel code, larger is better).
_INDICES = {
    "paper": (kern.PAPER, True),
    "displacement": (kern.DISPLACEMENT, False),
    "min_stiffness": (kern.MIN_STIFFNESS, True),
    "deflection": (kern.DEFLECTION, False),
}
INDEX_NAMES = tuple(_INDICES)
"""The index names :func:`evaluate_poses` and :func:`evaluate_placements` accept."""

_AGGREGATES = {"sum": kern.AGG_SUM, "mean": kern.AGG_MEAN, "min": kern.AGG_MIN, "max": kern.AGG_MAX}
AGGREGATES = tuple(_AGGREGATES)
"""How :func:`evaluate_placements` folds the values along a path."""

CHUNK_POSES = 1 << 16
"""Poses per kernel call: bounds the temporary copies of non-contiguous inputs (8 MB)."""

CHUNK_PLACEMENTS = 1 << 14
"""Placements per kernel call of :func:`evaluate_placements` (each runs the whole path)."""

PARALLEL_MIN = 2048
"""Below this many pose evaluations per call a kernel runs on the calling thread: starting the
worker threads costs more than it saves (and much more on a busy machine)."""

_PACKED: weakref.WeakKeyDictionary[Robot, NDArray[np.float64]] = weakref.WeakKeyDictionary()


def _packed(robot: Robot) -> NDArray[np.float64]:
    """The robot packed for the kernels, cached per (immutable) robot."""
    p = _PACKED.get(robot)
    if p is None:
        p = kern.pack_robot(robot)
        _PACKED[robot] = p
    return p


def _as_q(q: ArrayLike) -> NDArray[np.float64]:
    q = np.asarray(q, dtype=float)
    if q.shape[-1:] != (6,):
        raise ValueError(f"q must have shape (..., 6), got {q.shape}")
    return q


def _as_poses(T: ArrayLike) -> NDArray[np.float64]:
    T = np.asarray(T, dtype=float)
    if T.shape[-2:] != (4, 4):
        raise ValueError(f"T must have shape (..., 4, 4), got {T.shape}")
    return T


def _kernel_array(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a`` as a C-contiguous, writable float64 array (a copy only when needed), so that every
    call meets the kernels' one compiled signature."""
    if a.flags.c_contiguous and a.flags.writeable and a.dtype == np.float64:
        return a
    return np.array(a, dtype=np.float64, order="C")


def _chunks(n: int, size: int) -> range:
    return range(0, n, size)


def _launch(
    stripe: Callable[..., None], batch: Callable[..., None], work: int, *args: object
) -> None:
    """Run a kernel serially (its one stripe ``(0, 1)``) or its parallel driver."""
    if work < PARALLEL_MIN:
        stripe(*args, 0, 1)
    else:
        batch(*args)


# ---------------------------------------------------------------------- kinematics
def fk_compiled(robot: Robot, q: ArrayLike, frames: bool = False) -> NDArray[np.float64]:
    """Forward kinematics, compiled; same result as :func:`stiffmap.kinematics.fk`.

    Parameters
    ----------
    robot
        The robot.
    q
        ``(..., 6)`` DH joint variables, radians.
    frames
        If true, return every frame instead of the TCP only.

    Returns
    -------
    ``(..., 4, 4)`` TCP pose ``T_base_tcp`` (mm); with ``frames=True`` ``(..., 8, 4, 4)``: the
    base (identity), frames 1–6 of the DH chain, then the TCP.
    """
    q = _as_q(q)
    batch = q.shape[:-1]
    flat = q.reshape(-1, 6)
    n_frames = 8 if frames else 1
    out = np.empty((flat.shape[0], n_frames, 4, 4))
    P = _packed(robot)
    for lo in _chunks(flat.shape[0], CHUNK_POSES):
        q_c = _kernel_array(flat[lo : lo + CHUNK_POSES])
        _launch(kern.fk_stripe, kern.fk_batch, len(q_c), P, q_c, out[lo:])
    return out.reshape(*batch, 8, 4, 4) if frames else out.reshape(*batch, 4, 4)


def jacobian_compiled(robot: Robot, q: ArrayLike) -> NDArray[np.float64]:
    """Geometric Jacobian of the TCP in the base frame, compiled.

    Same result as :func:`stiffmap.kinematics.jacobian` with ``frame="base"``.

    Parameters
    ----------
    robot
        The robot.
    q
        ``(..., 6)`` DH joint variables, radians.

    Returns
    -------
    ``(..., 6, 6)``, rows ``(vx, vy, vz, ωx, ωy, ωz)``: translational rows mm/rad, rotational
    rows rad/rad.
    """
    q = _as_q(q)
    flat = q.reshape(-1, 6)
    out = np.empty((flat.shape[0], 6, 6))
    P = _packed(robot)
    for lo in _chunks(flat.shape[0], CHUNK_POSES):
        q_c = _kernel_array(flat[lo : lo + CHUNK_POSES])
        _launch(kern.jacobian_stripe, kern.jacobian_batch, len(q_c), P, q_c, out[lo:])
    return out.reshape(*q.shape[:-1], 6, 6)


def ik_compiled(
    robot: Robot,
    T: ArrayLike,
    branch: str | None = None,
    q_prev: ArrayLike | None = None,
) -> IKResult:
    """Inverse kinematics of TCP poses, compiled; same result as :func:`stiffmap.ik.ik`.

    The closed form for ortho-parallel arms with a spherical wrist: the eight solutions in the
    order of :data:`stiffmap.ik.BRANCHES`, each joint modulo 2π within its limits (plus
    :data:`~stiffmap.ik.LIMIT_SLACK`) nearest the reference, then among the allowed usable
    solutions OK before SINGULAR and the nearest; with none usable, the mildest allowed status.
    A robot without the closed form goes to :func:`stiffmap.ik.ik` (numeric, NumPy).

    Parameters
    ----------
    robot
        The robot.
    T
        ``(..., 4, 4)`` TCP poses ``T_base_tcp`` (mm).
    branch
        Branch name such as ``"front-up"`` (:func:`stiffmap.ik.branch_mask`); ``None`` allows
        all eight.
    q_prev
        Reference configuration ``(..., 6)`` broadcast against the batch, radians; NaN entries
        and ``None`` mean the robot's home.

    Returns
    -------
    IKResult
        ``q (..., 6)`` rad (NaN where unusable), ``status (...)`` and ``branch (...)`` int8.
    """
    if not robot.closed_form:
        return ik(robot, T, branch=branch, q_prev=q_prev)
    T = _as_poses(T)
    batch = T.shape[:-2]
    mask = branch_mask(branch)
    flat = T.reshape(-1, 4, 4)
    n = flat.shape[0]
    if q_prev is None:
        ref = robot.home.reshape(1, 6).copy()
        shared = True
    else:
        r = np.asarray(q_prev, dtype=float)
        r = np.where(np.isfinite(r), r, robot.home)
        shared = r.shape[:-1] == () or all(s == 1 for s in r.shape[:-1])
        ref = r.reshape(1, 6) if shared else np.broadcast_to(r, (*batch, 6)).reshape(-1, 6)
    q = np.empty((n, 6))
    status = np.empty(n, dtype=np.int8)
    br = np.empty(n, dtype=np.int8)
    P = _packed(robot)
    for lo in _chunks(n, CHUNK_POSES):
        hi = min(n, lo + CHUNK_POSES)
        ref_c = ref if shared else _kernel_array(ref[lo:hi])
        T_c = _kernel_array(flat[lo:hi])
        out = (q[lo:hi], status[lo:hi], br[lo:hi])
        _launch(kern.ik_stripe, kern.ik_batch, hi - lo, P, T_c, mask, ref_c, *out)
    return IKResult(q=q.reshape(*batch, 6), status=status.reshape(batch), branch=br.reshape(batch))


# ---------------------------------------------------------------------- indices at poses
def _check_index(index: str, load: ToolLoad | None, geometric: bool) -> tuple[int, bool]:
    if index not in _INDICES:
        raise InputError(
            "argument", "index", f"expected one of {', '.join(INDEX_NAMES)}, got {index!r}"
        )
    if load is not None and not isinstance(load, ToolLoad):
        raise InputError("argument", "load", f"expected a ToolLoad or None, got {load!r}")
    if load is None and index == "deflection":
        raise InputError("argument", "load", "the 'deflection' index needs a load (ToolLoad)")
    if load is None and geometric:
        raise InputError("argument", "load", "geometric=True needs a load (ToolLoad)")
    return _INDICES[index]


def _selection(
    robot: Robot, branch: str | None
) -> tuple[NDArray[np.bool_], NDArray[np.bool_], bool]:
    """Branch mask, the joints whose angles the stiffness pipeline needs, and whether its
    shortcut applies (one shoulder and one elbow allowed, home within the limits: then only
    joints whose range is under a full turn need their angle; see ``_kernels.choose_any``)."""
    mask = branch_mask(branch)
    one_config = int(mask.reshape(4, 2).any(axis=1).sum()) == 1
    fast = one_config and bool(robot.within_limits(robot.home))
    if not fast:
        return mask, np.ones(6, dtype=bool), False
    span = robot.joint_limits[:, 1] - robot.joint_limits[:, 0] + 2.0 * LIMIT_SLACK
    return mask, span < kern.FULL_TURN, True


def _kernel_args(load: ToolLoad | None) -> tuple[NDArray[np.float64], float, float]:
    """Load vector, 1/length and condition threshold of the stiffness rule."""
    return kern.pack_load(load), 1.0 / stiffness.DEFAULT_LENGTH_MM, float(stiffness.SINGULAR_COND)


def evaluate_poses(
    robot: Robot,
    T: ArrayLike,
    *,
    index: str = "paper",
    branch: str | None = None,
    load: ToolLoad | None = None,
    geometric: bool = False,
) -> tuple[NDArray[np.float64], NDArray[np.int8]]:
    """A stiffness index at TCP poses: IK, Jacobian, stiffness and index in one compiled pass.

    Parameters
    ----------
    robot
        The robot.
    T
        ``(..., 4, 4)`` TCP poses ``T_base_tcp`` (mm).
    index
        One of :data:`INDEX_NAMES` (see the module docstring for units and direction).
    branch
        IK branch (:func:`stiffmap.ik.branch_mask`); the allowed solution nearest the robot's
        home is taken. ``None`` allows all eight. Robots without the closed form take the
        numeric IK from home and need ``branch=None``.
    load
        The tool load; needed by ``"deflection"`` and by ``geometric=True``, ignored otherwise.
    geometric
        Include the load's geometric stiffness ``K_g``.

    Returns
    -------
    values
        ``(...)`` the index (unit of the index); NaN where ``status`` is worse than SINGULAR,
        and for ``"paper"`` also at SINGULAR.
    status
        ``(...)`` int8 :class:`~stiffmap.status.Status`: the IK status, raised to SINGULAR by
        the condition-number rule of :func:`stiffmap.stiffness.cartesian_stiffness`.
    """
    kind, _ = _check_index(index, load, geometric)
    T = _as_poses(T)
    batch = T.shape[:-2]
    flat = T.reshape(-1, 4, 4)
    n = flat.shape[0]
    P = _packed(robot)
    load_v, inv_length, max_cond = _kernel_args(load)
    values = np.empty(n)
    status = np.empty(n, dtype=np.int8)
    if robot.closed_form:
        mask, need, fast = _selection(robot, branch)
        for lo in _chunks(n, CHUNK_POSES):
            hi = min(n, lo + CHUNK_POSES)
            _launch(
                kern.evaluate_stripe,
                kern.evaluate_batch,
                hi - lo,
                P,
                _kernel_array(flat[lo:hi]),
                mask,
                need,
                fast,
                kind,
                geometric,
                load_v,
                inv_length,
                max_cond,
                values[lo:hi],
                status[lo:hi],
            )
    else:
        for lo in _chunks(n, CHUNK_POSES):
            hi = min(n, lo + CHUNK_POSES)
            res = ik(robot, flat[lo:hi], branch=branch)
            _launch(
                kern.evaluate_q_stripe,
                kern.evaluate_q_batch,
                hi - lo,
                P,
                _kernel_array(res.q),
                res.status,
                kind,
                geometric,
                load_v,
                inv_length,
                max_cond,
                values[lo:hi],
                status[lo:hi],
            )
    return values.reshape(batch), status.reshape(batch)


def _reference_values(
    robot: Robot,
    q: NDArray[np.float64],
    ik_status: NDArray[np.int8],
    index: str,
    load: ToolLoad | None,
    geometric: bool,
) -> tuple[NDArray[np.float64], NDArray[np.int8]]:
    """Index and status at solved joints ``q (..., 6)`` with the NumPy modules."""
    usable = ik_status <= Status.SINGULAR
    qu = q[usable]
    kq = robot.joint_stiffness
    J = jacobian(robot, qu, frame="base")
    Kg = stiffness.geometric_stiffness(robot, qu, load) if geometric else None
    stiff = stiffness.cartesian_stiffness(J, kq, Kg)
    if index == "paper":
        v = stiffness.paper_index(stiff.K)
    else:
        C = stiffness.compliance(J, kq, Kg)
        if index == "displacement":
            v = stiffness.displacement_index(C)
        elif index == "min_stiffness":
            v = stiffness.min_translational_stiffness(C)
        else:
            assert load is not None
            v = stiffness.deflection(C, load.wrench(fk(robot, qu))).translation_norm
    status = ik_status.astype(np.int8)
    status[usable] = np.maximum(status[usable], stiff.status)
    values = np.full(q.shape[:-1], np.nan)
    values[usable] = v
    bad = status >= Status.SINGULAR if index == "paper" else status > Status.SINGULAR
    values[bad] = np.nan
    return values, status


def evaluate_poses_reference(
    robot: Robot,
    T: ArrayLike,
    *,
    index: str = "paper",
    branch: str | None = None,
    load: ToolLoad | None = None,
    geometric: bool = False,
) -> tuple[NDArray[np.float64], NDArray[np.int8]]:
    """:func:`evaluate_poses` built from the NumPy modules (``ik.ik``, ``kinematics.jacobian``,
    ``stiffness.*``); same parameters and results. For tests and benchmarks."""
    _check_index(index, load, geometric)
    T = _as_poses(T)
    res = ik(robot, T, branch=branch)
    return _reference_values(robot, res.q, res.status, index, load, geometric)


# ---------------------------------------------------------------------- placements
@dataclass(frozen=True, eq=False)
class PlacementResult:
    """The index of a path at every placement ``(position p, angle a)``.

    Attributes
    ----------
    value
        ``(P, A)`` the points' values folded by the aggregate (unit of the index; the sum of a
        per-point unit for ``"sum"``); NaN unless every point is OK.
    worst
        ``(P, A)`` the worst point's value (the minimum for larger-is-better indices, else the
        maximum); NaN unless every point is OK.
    status
        ``(P, A)`` int8, the worst status along the path.
    n_failed
        ``(P, A)`` int32, number of points whose status is not OK.
    first_failed
        ``(P, A)`` int32, index of the first such point, −1 if none.
    point_value, point_status
        ``(P, A, N)`` per-point values and int8 statuses when asked for (``per_point=True``),
        else ``None``.
    """

    value: NDArray[np.float64]
    worst: NDArray[np.float64]
    status: NDArray[np.int8]
    n_failed: NDArray[np.int32]
    first_failed: NDArray[np.int32]
    point_value: NDArray[np.float64] | None = None
    point_status: NDArray[np.int8] | None = None


def _finite(value: ArrayLike, name: str, ndim: int) -> NDArray[np.float64]:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError("argument", name, f"expected numbers, got {value!r}") from None
    if arr.ndim != ndim:
        raise InputError("argument", name, f"expected {ndim} dimension(s), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError("argument", name, "expected finite numbers, got NaN or inf")
    return arr


def _placement_inputs(
    points: ArrayLike,
    positions: ArrayLike,
    angles: ArrayLike,
    rotation: ArrayLike,
    aggregate: str,
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    pts = _finite(points, "points", 2)
    pos = _finite(positions, "positions", 2)
    ang = _finite(angles, "angles", 1)
    rot = _finite(rotation, "rotation", 2)
    if pts.shape[1] != 3 or pts.shape[0] == 0:
        raise InputError("argument", "points", f"expected shape (N, 3), N ≥ 1, got {pts.shape}")
    if pos.shape[1] != 3:
        raise InputError("argument", "positions", f"expected shape (P, 3), got {pos.shape}")
    if rot.shape != (3, 3):
        raise InputError("argument", "rotation", f"expected shape (3, 3), got {rot.shape}")
    if not (np.allclose(rot.T @ rot, np.eye(3), atol=1e-9) and np.linalg.det(rot) > 0.0):
        raise InputError("argument", "rotation", "expected a rotation matrix (orthonormal, det +1)")
    if aggregate not in _AGGREGATES:
        raise InputError(
            "argument", "aggregate", f"expected one of {', '.join(AGGREGATES)}, got {aggregate!r}"
        )
    return pts, pos, ang, rot


def evaluate_placements(
    robot: Robot,
    points: ArrayLike,
    positions: ArrayLike,
    angles: ArrayLike,
    *,
    index: str = "paper",
    branch: str | None = "front-up",
    load: ToolLoad | None = None,
    rotation: ArrayLike = TOOL_DOWN,
    aggregate: str = "sum",
    per_point: bool = False,
    geometric: bool = False,
) -> PlacementResult:
    """The index of a path at every placement, compiled: the study's core.

    Placement ``(p, a)`` puts the path at ``positions[p]`` turned by ``angles[a]`` about the
    vertical axis through it, ``x_base = position + Rz(angle) · x_local``
    (:func:`stiffmap.placement.place_points`), with the tool orientation ``rotation`` at every
    point. IK follows the path as :func:`stiffmap.ik.ik_path`: the first point takes the
    allowed solution nearest home, each later one the allowed solution nearest the previous
    usable one, each joint modulo 2π. Then the index at every point, as
    :func:`evaluate_poses`. Poses are generated inside the kernel, parallel over placements and
    sequential along the path, so memory is the outputs only. Robots without the closed form
    run the NumPy reference, a chunk of positions at a time.

    Parameters
    ----------
    robot
        The robot.
    points
        ``(N, 3)`` the path's turning points in its local frame, mm.
    positions
        ``(P, 3)`` where the path's origin goes, base frame, mm.
    angles
        ``(A,)`` turns about the vertical, radians, counter-clockwise seen from above.
    index
        One of :data:`INDEX_NAMES`.
    branch
        IK branch kept along the path (default shoulder front, elbow up, either wrist).
    load
        Tool load; needed by ``"deflection"`` and ``geometric=True``.
    rotation
        ``(3, 3)`` tool orientation in the base frame (default
        :data:`stiffmap.placement.TOOL_DOWN`).
    aggregate
        How the values along the path are folded: ``"sum"``, ``"mean"``, ``"min"``, ``"max"``.
    per_point
        Also return every point's value and status.
    geometric
        Include the load's geometric stiffness ``K_g``.

    Returns
    -------
    PlacementResult
        Arrays of shape ``(P, A)`` (and ``(P, A, N)`` per point).
    """
    kind, larger = _check_index(index, load, geometric)
    pts, pos, ang, rot = _placement_inputs(points, positions, angles, rotation, aggregate)
    if not robot.closed_form:
        options = dict(index=index, branch=branch, load=load, rotation=rot,
                       aggregate=aggregate, per_point=per_point, geometric=geometric)  # fmt: skip
        # At least one chunk, so that no positions give empty arrays of the right shapes.
        parts = [
            evaluate_placements_reference(
                robot, pts, pos[lo : lo + CHUNK_PLACEMENTS], ang, **options
            )
            for lo in range(0, max(len(pos), 1), CHUNK_PLACEMENTS)
        ]
        joined = {
            f.name: np.concatenate([getattr(r, f.name) for r in parts], axis=0)
            for f in fields(PlacementResult)
            if getattr(parts[0], f.name) is not None
        }
        return PlacementResult(**joined)
    n_pos, n_ang, n_pts = len(pos), len(ang), len(pts)
    pairs = n_pos * n_ang
    value = np.empty(pairs)
    worst = np.empty(pairs)
    status = np.empty(pairs, dtype=np.int8)
    n_failed = np.empty(pairs, dtype=np.int32)
    first_failed = np.empty(pairs, dtype=np.int32)
    if per_point:
        point_value = np.empty((pairs, n_pts))
        point_status = np.empty((pairs, n_pts), dtype=np.int8)
    else:
        point_value = np.empty((1, 0))
        point_status = np.empty((1, 0), dtype=np.int8)
    P = _packed(robot)
    load_v, inv_length, max_cond = _kernel_args(load)
    mask, need, fast = _selection(robot, branch)
    cos_a, sin_a = np.cos(ang), np.sin(ang)
    for lo in _chunks(pairs, CHUNK_PLACEMENTS):
        hi = min(pairs, lo + CHUNK_PLACEMENTS)
        _launch(
            kern.placements_stripe,
            kern.placements_batch,
            (hi - lo) * n_pts,
            P,
            _kernel_array(pts),
            _kernel_array(pos),
            cos_a,
            sin_a,
            _kernel_array(rot),
            mask,
            need,
            fast,
            kind,
            geometric,
            load_v,
            inv_length,
            max_cond,
            _AGGREGATES[aggregate],
            larger,
            lo,
            hi,
            value,
            worst,
            status,
            n_failed,
            first_failed,
            point_value,
            point_status,
        )
    shape = (n_pos, n_ang)
    return PlacementResult(
        value=value.reshape(shape),
        worst=worst.reshape(shape),
        status=status.reshape(shape),
        n_failed=n_failed.reshape(shape),
        first_failed=first_failed.reshape(shape),
        point_value=point_value.reshape(*shape, n_pts) if per_point else None,
        point_status=point_status.reshape(*shape, n_pts) if per_point else None,
    )


def evaluate_placements_reference(
    robot: Robot,
    points: ArrayLike,
    positions: ArrayLike,
    angles: ArrayLike,
    *,
    index: str = "paper",
    branch: str | None = "front-up",
    load: ToolLoad | None = None,
    rotation: ArrayLike = TOOL_DOWN,
    aggregate: str = "sum",
    per_point: bool = False,
    geometric: bool = False,
) -> PlacementResult:
    """:func:`evaluate_placements` from the NumPy modules (``placement.place_points``,
    ``placement.tcp_poses``, ``ik.ik_path``, ``stiffness.*``); it materialises the
    ``(P, A, N, 4, 4)`` poses, so keep inputs small. Same parameters and results."""
    _, larger = _check_index(index, load, geometric)
    pts, pos, ang, rot = _placement_inputs(points, positions, angles, rotation, aggregate)
    base = place_points(pts, pos[:, None, :], ang[None, :])  # (P, A, N, 3)
    res = ik_path(robot, tcp_poses(base, rot), branch=branch)
    values, status = _reference_values(robot, res.q, res.status, index, load, geometric)
    fold = {"sum": np.sum, "mean": np.mean, "min": np.min, "max": np.max}[aggregate]
    all_ok = np.all(status == Status.OK, axis=-1)
    failed = status != Status.OK
    n_failed = failed.sum(axis=-1).astype(np.int32)
    with np.errstate(invalid="ignore"):
        value = np.where(all_ok, fold(values, axis=-1), np.nan)
        worst = np.where(all_ok, (np.min if larger else np.max)(values, axis=-1), np.nan)
    return PlacementResult(
        value=value,
        worst=worst,
        status=status.max(axis=-1).astype(np.int8),
        n_failed=n_failed,
        first_failed=np.where(n_failed > 0, np.argmax(failed, axis=-1), -1).astype(np.int32),
        point_value=values if per_point else None,
        point_status=status if per_point else None,
    )
