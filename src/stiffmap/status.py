"""Pose status codes, carried by every result that depends on a solved pose."""

from __future__ import annotations

from enum import IntEnum

import numpy as np

__all__ = ["Status", "flag_overflow", "status_labels"]


class Status(IntEnum):
    """Why a pose is or is not usable; larger values are more severe.

    ``OK`` solved within limits; ``NEAR_SINGULAR`` solved, but the scaled Jacobian's condition
    number exceeds the near-singular threshold (``[evaluation] near_singular_cond``, default
    :data:`stiffmap.reference.stiffness.NEAR_SINGULAR_COND`): ``K`` and every index are
    computed and stand at the pose, but ``K`` grows with the square of the condition number
    there, so a path with such a point gets no value and no rank; ``SINGULAR`` solved but at
    (or within the documented tolerance of) a singularity, where ``K`` is unbounded;
    ``JOINT_LIMIT`` reachable only outside the joint limits; ``UNREACHABLE`` out of the arm's
    reach; ``NOT_CONVERGED`` the numeric solver did not meet its tolerance; ``INVALID`` the
    pose itself is not a finite rigid transform; ``OVERFLOW`` the pose solved but its index
    (or the path's aggregate of finite values) is not a finite number: the model's scale
    overflows float64.
    """

    OK = 0
    NEAR_SINGULAR = 1
    SINGULAR = 2
    JOINT_LIMIT = 3
    UNREACHABLE = 4
    NOT_CONVERGED = 5
    INVALID = 6
    OVERFLOW = 7

    @property
    def label(self) -> str:
        """Lower-case words used in tables and files, e.g. ``"joint limit"``."""
        return self.name.lower().replace("_", " ")


STATUS_LABELS = np.array([s.label for s in Status])


def status_labels(status: np.ndarray) -> np.ndarray:
    """String labels ``(...)`` of integer status codes ``(...)``."""
    return STATUS_LABELS[np.asarray(status, dtype=np.intp)]


def flag_overflow(
    value: np.ndarray, status: np.ndarray, stands: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Copies of values and statuses ``(...)`` where every value that stands but is not finite
    is NaN with the status ``OVERFLOW``: a number that is not finite is never usable.

    ``stands`` ``(...)`` bool marks the values that stand (default: status ``OK``; a pose's
    compliance-based index also stands at ``SINGULAR``).
    """
    value = np.array(value, dtype=float)
    status = np.array(status, dtype=np.int8)
    if stands is None:
        stands = status == Status.OK
    over = stands & ~np.isfinite(value)
    value[over] = np.nan
    status[over] = Status.OVERFLOW
    return value, status
