"""Tool-axis freedom: the turn of the tool about its own axis as a study variable.

A deposition nozzle or a spindle is symmetric about its axis, so a 6-axis robot may turn the
tool about that axis freely. With the tool orientation ``R`` of a study (default
:data:`stiffmap.paths.placement.TOOL_DOWN`), a tool angle ``γ`` gives the orientation
``R · Rz(γ)``: the tool's z axis (the nozzle) stays where it was, its x axis turns by ``γ``.

Modes (:class:`ToolAxis`):

``"none"``
    The paper's fixed orientation (``γ = 0`` at every point).
``"placement"``
    One angle per placement, the best of the candidates: the multiples of ``step`` within
    ``[lower, upper]``.
``"point"``
    One angle per point, each within ``max_change`` of the previous point's (smooth for the
    robot), chosen by dynamic programming over the candidates so that the placement's
    aggregate is the best any such sequence reaches (exact for every aggregate: sums are
    added, the min and max aggregates are carried as bottlenecks).

Both choose first the fewest failed points, then the best value, so when 0 is a candidate
(the range holds 0) a placement reachable at ``γ = 0`` stays reachable and never gets a worse
value.

In mode ``"point"`` a point's value is that of the fixed-angle run at its chosen angle. With
the closed-form IK on one shoulder–elbow branch no point depends on the previous one, so that
is exact; for robots on the numeric IK (each point seeded by the previous) it is an
approximation where the seeds would differ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from stiffmap.errors import InputError
from stiffmap.model.rotations import matrix_from_z_angle
from stiffmap.paths.placement import TOOL_DOWN
from stiffmap.status import Status, flag_overflow
from stiffmap.validate import real_array

__all__ = [
    "MODES",
    "ToolAxis",
    "choose_per_placement",
    "choose_per_point",
    "fold_points",
    "tool_rotation",
]

MODES = ("none", "placement", "point")
MAX_CANDIDATES = 3601
"""Most candidate tool angles a study may ask for (0.1° steps over a full turn)."""

_ADD, _MAX, _MIN = 0, 1, 2


@dataclass(frozen=True)
class ToolAxis:
    """How the tool angle ``γ`` is chosen; angles in degrees.

    Attributes
    ----------
    mode
        ``"none"``, ``"placement"`` or ``"point"`` (see the module docstring).
    lower, upper, step
        The candidates are the multiples of ``step`` within ``[lower, upper]``; over a full
        turn (``upper − lower = 360``) the last, which repeats the first, is left out.
    max_change
        Largest change of ``γ`` between consecutive points (mode ``"point"``).
    """

    mode: str = "none"
    lower: float = -180.0
    upper: float = 180.0
    step: float = 10.0
    max_change: float = 10.0

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise InputError("argument", "mode", f"expected one of {', '.join(MODES)}")
        for name in ("lower", "upper", "step", "max_change"):
            if not math.isfinite(getattr(self, name)):
                raise InputError("argument", name, "expected a finite number of degrees")
        if not self.lower <= self.upper <= self.lower + 360.0:
            raise InputError(
                "argument", "range", "expected [lower, upper] with lower <= upper <= lower + 360, "
                f"got [{self.lower:g}, {self.upper:g}]"
            )  # fmt: skip
        if self.step <= 0.0:
            raise InputError("argument", "step", "expected a positive number of degrees")
        if (self.upper - self.lower) / self.step + 1 > MAX_CANDIDATES:
            raise InputError(
                "argument", "step", f"expected at most {MAX_CANDIDATES} candidate angles over "
                f"'range', got a step of {self.step:g} degrees"
            )  # fmt: skip
        if self.mode != "none" and len(self.angles_deg) == 0:
            raise InputError(
                "argument", "step", "no multiple of the step lies within the range: no candidate"
            )
        if self.max_change < 0.0:
            raise InputError("argument", "max_change", "expected a number of degrees >= 0")

    @property
    def full_turn(self) -> bool:
        """True when the candidates tile the whole circle evenly (the DP then wraps round)."""
        turns = 360.0 / self.step
        return math.isclose(self.upper - self.lower, 360.0) and math.isclose(turns, round(turns))

    @property
    def angles_deg(self) -> NDArray[np.float64]:
        """``(G,)`` the candidates, degrees: the multiples of ``step`` within the range, so
        that 0 is one whenever the range holds it (``[0.0]`` in mode ``"none"``). Over a
        full turn the upper end, the lower one again, is left out."""
        if self.mode == "none":
            return np.zeros(1)
        first = math.ceil(self.lower / self.step - 1e-9)
        last = math.floor(self.upper / self.step + 1e-9)
        angles = self.step * np.arange(first, last + 1, dtype=float)
        if self.full_turn and len(angles) > 1 and math.isclose(angles[-1] - angles[0], 360.0):
            angles = angles[:-1]
        return angles

    def chosen_deg(self, choice: NDArray[np.integer]) -> NDArray[np.float64]:
        """Tool angles, degrees, of candidate indices ``choice (..., N)`` along a path,
        unwrapped over a full turn so that a step across ±180° reads as the small turn it is
        (e.g. 170, 180, 190 rather than 170, −180, −170)."""
        angles = self.angles_deg[choice]
        return np.unwrap(angles, period=360.0, axis=-1) if self.full_turn else angles

    @property
    def max_steps(self) -> int:
        """Candidates a point's angle may move from the previous point's (mode ``"point"``)."""
        return math.floor(self.max_change / self.step + 1e-9)


def tool_rotation(tool_angle: ArrayLike, orientation: ArrayLike = TOOL_DOWN) -> NDArray:
    """Tool orientations ``orientation · Rz(γ)`` ``(..., 3, 3)`` for tool angles ``γ`` ``(...)``,
    radians; ``orientation`` ``(3, 3)`` is the orientation at ``γ = 0``. A tool angle that is
    not a finite real number is an InputError."""
    gamma = real_array(tool_angle, "tool angle")
    if not np.all(np.isfinite(gamma)):
        bad = gamma[~np.isfinite(gamma)].flat[0]
        raise InputError("argument", "tool angle", f"expected a finite angle, got {bad}")
    return np.asarray(orientation, dtype=float) @ matrix_from_z_angle(gamma)


def choose_per_placement(
    value: NDArray[np.float64], n_failed: NDArray[np.int32], larger_is_better: bool
) -> NDArray[np.intp]:
    """Index of the best candidate along axis 0: the fewest failed points, then the best value.

    ``value`` and ``n_failed`` are ``(G, ...)``, one row per candidate tool angle (``value``
    NaN where a point failed); returns ``(...)``. Ties go to the lowest index.
    """
    cost = np.where(np.isnan(value), np.inf, -value if larger_is_better else value)
    order = np.lexsort((cost, n_failed), axis=0)
    return order[0]


def fold_points(
    point_value: NDArray[np.float64],
    point_status: NDArray[np.int8],
    aggregate: str,
    larger_is_better: bool,
) -> dict[str, NDArray]:
    """A path's per-point results ``(..., N)`` folded as :func:`stiffmap.engine.evaluate.
    evaluate_placements` folds them: ``value`` (NaN unless every point is OK) and ``worst``,
    the worst ``status``, ``n_failed`` and ``first_failed`` (−1 if none), each ``(...)``."""
    failed = point_status != Status.OK
    n_failed = failed.sum(axis=-1).astype(np.int32)
    fold = {"sum": np.sum, "mean": np.mean, "min": np.min, "max": np.max}[aggregate]
    clean = np.where(failed, 0.0, point_value)
    if point_value.shape[-1] == 0:
        value = np.full(point_value.shape[:-1], np.nan)
        worst = value.copy()
    else:
        worst_of = np.min if larger_is_better else np.max
        with np.errstate(over="ignore", invalid="ignore"):
            value = np.where(n_failed == 0, fold(clean, axis=-1), np.nan)
            worst = np.where(n_failed == 0, worst_of(clean, axis=-1), np.nan)
    value, status = flag_overflow(value, point_status.max(axis=-1, initial=Status.OK))
    worst[status == Status.OVERFLOW] = np.nan
    return {
        "value": value,
        "worst": worst,
        "status": status,
        "n_failed": n_failed,
        "first_failed": np.where(n_failed > 0, failed.argmax(axis=-1), -1).astype(np.int32),
    }


def _combine_rule(aggregate: str, larger_is_better: bool) -> int:
    """How a path's cost ``c = ∓value`` folds: added (sum, mean), as its maximum (the worst
    point) or as its minimum (the best point)."""
    if aggregate in ("sum", "mean"):
        return _ADD
    worst = "min" if larger_is_better else "max"
    return _MAX if aggregate == worst else _MIN


def choose_per_point(
    point_value: NDArray[np.float64],
    point_status: NDArray[np.int8],
    *,
    aggregate: str,
    larger_is_better: bool,
    max_steps: int,
    circular: bool,
) -> NDArray[np.int32]:
    """The best sequence of candidate indices along each path, by dynamic programming.

    Parameters
    ----------
    point_value, point_status
        ``(M, N, G)``: per path ``m``, point ``n`` and candidate ``g`` the index value and the
        status (NaN values where the status is not OK).
    aggregate
        How the path's values fold (``"sum"``, ``"mean"``, ``"min"``, ``"max"``).
    larger_is_better
        The index's direction.
    max_steps
        How many candidates consecutive points' choices may be apart.
    circular
        The candidates close a full turn, so the first and the last are neighbours.

    Returns
    -------
    ``(M, N)`` int32 candidate indices: fewest failed points first, then the best aggregate.
    """
    ok = point_status == Status.OK
    sign = -1.0 if larger_is_better else 1.0
    cost = np.where(ok, sign * np.nan_to_num(point_value), 0.0)
    return _smooth_choice(cost, ok, max_steps, circular, _combine_rule(aggregate, larger_is_better))


@njit(cache=True, nogil=True)
def _fold(rule, a, b):
    if rule == _ADD:
        return a + b
    if rule == _MAX:
        return max(a, b)
    return min(a, b)


@njit(cache=True, nogil=True)
def _smooth_choice(cost, ok, max_steps, circular, rule):
    """Viterbi over candidates with a bounded step; lexicographic (failures, folded cost)."""
    M, N, G = cost.shape
    choice = np.zeros((M, N), dtype=np.int32)
    if N == 0 or G == 0:
        return choice
    neutral = 0.0 if rule == _ADD else (-np.inf if rule == _MAX else np.inf)
    reach = min(max_steps, G - 1)
    back = np.zeros((N, G), dtype=np.int32)
    fails = np.empty(G)
    acc = np.empty(G)
    new_fails = np.empty(G)
    new_acc = np.empty(G)
    for m in range(M):
        for g in range(G):
            fails[g] = 0.0 if ok[m, 0, g] else 1.0
            acc[g] = cost[m, 0, g] if ok[m, 0, g] else neutral
        for n in range(1, N):
            for g in range(G):
                best_f = np.inf
                best_a = np.inf
                best_from = g
                # Offsets 0, -1, +1, -2, +2, …: on a tie the smaller turn wins.
                for k in range(2 * reach + 1):
                    off = (k + 1) // 2 * (1 if k % 2 == 0 else -1)
                    h = g + off
                    if circular:
                        h %= G
                    elif h < 0 or h >= G:
                        continue
                    if fails[h] < best_f or (fails[h] == best_f and acc[h] < best_a):
                        best_f, best_a, best_from = fails[h], acc[h], h
                if ok[m, n, g]:
                    new_fails[g] = best_f
                    new_acc[g] = _fold(rule, best_a, cost[m, n, g])
                else:
                    new_fails[g] = best_f + 1.0
                    new_acc[g] = best_a
                back[n, g] = best_from
            fails[:] = new_fails
            acc[:] = new_acc
        last = 0
        for g in range(1, G):
            if fails[g] < fails[last] or (fails[g] == fails[last] and acc[g] < acc[last]):
                last = g
        for n in range(N - 1, -1, -1):
            choice[m, n] = last
            last = back[n, last]
    return choice
