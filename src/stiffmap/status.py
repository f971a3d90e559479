"""Pose status codes, carried by every result that depends on a solved pose."""

from __future__ import annotations

from enum import IntEnum

import numpy as np

__all__ = ["Status", "status_labels"]


class Status(IntEnum):
    """Why a pose is or is not usable; larger values are more severe.

    ``OK`` solved within limits; ``SINGULAR`` solved but at (or within the documented
    tolerance of) a singularity, where ``K`` is unbounded; ``JOINT_LIMIT`` reachable only
    outside the joint limits; ``UNREACHABLE`` out of the arm's reach; ``NOT_CONVERGED`` the
    numeric solver did not meet its tolerance; ``INVALID`` the pose itself is not a finite
    rigid transform.
    """

    OK = 0
    SINGULAR = 1
    JOINT_LIMIT = 2
    UNREACHABLE = 3
    NOT_CONVERGED = 4
    INVALID = 5

    @property
    def label(self) -> str:
        """Lower-case words used in tables and files, e.g. ``"joint limit"``."""
        return self.name.lower().replace("_", " ")


STATUS_LABELS = np.array([s.label for s in Status])


def status_labels(status: np.ndarray) -> np.ndarray:
    """String labels ``(...)`` of integer status codes ``(...)``."""
    return STATUS_LABELS[np.asarray(status, dtype=np.intp)]
