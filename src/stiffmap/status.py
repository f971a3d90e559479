"""Pose status codes, carried by every result that depends on a solved pose."""

from __future__ import annotations

from enum import IntEnum

import numpy as np

__all__ = ["Status", "flag_overflow", "status_labels"]


class Status(IntEnum):
    """Why a pose is or is not usable; larger values are more severe.

    ``OK`` solved within limits; ``SINGULAR`` solved but at (or within the documented
    tolerance of) a singularity, where ``K`` is unbounded; ``JOINT_LIMIT`` reachable only
    outside the joint limits; ``UNREACHABLE`` out of the arm's reach; ``NOT_CONVERGED`` the
    numeric solver did not meet its tolerance; ``INVALID`` the pose itself is not a finite
    rigid transform; ``OVERFLOW`` the pose solved but its index (or the path's aggregate of
    finite values) is not a finite number: the model's scale overflows float64.
    """

    OK = 0
    SINGULAR = 1
    JOINT_LIMIT = 2
    UNREACHABLE = 3
    NOT_CONVERGED = 4
    INVALID = 5
    OVERFLOW = 6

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
