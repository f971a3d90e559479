"""Frames as a robot controller takes them: a KUKA BASE/TOOL frame, an ABB work object.

A frame is a position (mm) and a rotation. Controllers spell the rotation differently:

* **ZYX Euler angles** ``(A, B, C)`` in degrees, ``R = Rz(A) · Ry(B) · Rx(C)`` (rotations
  about the moving z, then y, then x axis): the A, B, C of a KUKA frame (``$BASE``,
  ``$TOOL``), with B in [−90°, 90°].
* **Unit quaternion** ``(q1, q2, q3, q4) = (w, x, y, z)``, scalar first, as an ABB work object's
  ``uframe.rot`` or a tool's ``tframe.rot``; the sign is chosen so that ``q1 >= 0``.

The part frame of a placement (:func:`placement_frame`) is the path's local frame in the
robot's base frame: origin at the placement's position, turned by the placement's angle
about the vertical. Program the path in that frame and it runs where the study put it. The
frames are in the base frame stiffmap uses (the robot's ``base``, by default its DH frame 0
with the origin on the joint-1 axis); a controller whose base frame sits elsewhere (at the
floor, say) needs that offset added.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stiffmap.model.rotations import scipy_rotation
from stiffmap.paths.placement import Placement

__all__ = ["CONVENTION", "ControllerFrame", "frame_from_matrix", "placement_frame"]

CONVENTION = (
    "position x, y, z in mm in the robot's base frame; rotation as ZYX Euler angles "
    "a, b, c in degrees, R = Rz(a)·Ry(b)·Rx(c) (KUKA A, B, C), and as a unit quaternion "
    "(q1, q2, q3, q4) = (w, x, y, z), scalar first, q1 >= 0 (ABB)"
)


@dataclass(frozen=True)
class ControllerFrame:
    """A frame in the units a robot controller takes.

    Attributes
    ----------
    x, y, z
        Origin, mm.
    a, b, c
        ZYX Euler angles, degrees: ``R = Rz(a) · Ry(b) · Rx(c)``.
    quaternion
        ``(w, x, y, z)``, unit, ``w >= 0``.
    """

    x: float
    y: float
    z: float
    a: float
    b: float
    c: float
    quaternion: tuple[float, float, float, float]

    @property
    def matrix(self) -> NDArray[np.float64]:
        """The frame as a ``(4, 4)`` homogeneous transform (from the quaternion)."""
        w, x, y, z = self.quaternion
        T = np.eye(4)
        T[:3, :3] = scipy_rotation().from_quat([x, y, z, w]).as_matrix()
        T[:3, 3] = (self.x, self.y, self.z)
        return T

    def to_dict(self) -> dict[str, Any]:
        """Plain numbers for JSON, with the convention spelled out."""
        return {
            "x_mm": self.x,
            "y_mm": self.y,
            "z_mm": self.z,
            "a_deg": self.a,
            "b_deg": self.b,
            "c_deg": self.c,
            "quaternion_wxyz": list(self.quaternion),
            "convention": CONVENTION,
        }


def frame_from_matrix(T: ArrayLike) -> ControllerFrame:
    """The controller frame of a ``(4, 4)`` homogeneous transform (a proper rotation)."""
    T = np.asarray(T, dtype=float)
    rotation = scipy_rotation().from_matrix(T[:3, :3])
    a, b, c = rotation.as_euler("ZYX", degrees=True)
    x, y, z, w = rotation.as_quat(canonical=True)
    return ControllerFrame(
        x=float(T[0, 3]),
        y=float(T[1, 3]),
        z=float(T[2, 3]),
        a=float(a),
        b=float(b),
        c=float(c),
        quaternion=(float(w), float(x), float(y), float(z)),
    )


def placement_frame(position: ArrayLike, angle_deg: float) -> ControllerFrame:
    """The part frame of a placement: origin ``position`` ``(3,)`` mm, turned by
    ``angle_deg`` about the vertical (counter-clockwise seen from above)."""
    return frame_from_matrix(Placement.from_degrees(np.asarray(position), angle_deg).T_base_path)
