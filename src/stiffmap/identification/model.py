"""The linear elastostatic model shared by estimation and planning.

Joints are linear torsional springs, links rigid (Wang et al. §5, :mod:`stiffmap.reference.
stiffness`). A wrench ``w`` applied to the robot at the TCP (base frame, force N, moment N·mm)
loads the joints with ``τ = Jᵀ w`` and turns them by ``Δq_i = c_i τ_i``, with ``c_i = 1/k_i``
the joint compliance (rad/(N·mm)); the TCP moves by ``δ = J Δq``. So

    δ = J · diag(Jᵀ w) · c,

linear in the six compliances (Dumas, Caro, Garnier, Furet, Robotics and Computer-Integrated
Manufacturing 27 (2011) 881–888).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from stiffmap.model.robot import Robot
from stiffmap.reference.kinematics import jacobian
from stiffmap.reference.stiffness import jacobian_derivative

__all__ = ["AXES", "IdentifiabilityWarning", "design_matrix"]

AXES = ("dx", "dy", "dz", "rx", "ry", "rz")
"""The measured axes: translations (mm) then rotation-vector components (rad), base frame."""


class IdentifiabilityWarning(UserWarning):
    """Some joint's stiffness cannot be identified from the tests given (or planned)."""


def design_matrix(
    robot: Robot, q: NDArray, wrench: NDArray, dq: NDArray | None = None
) -> tuple[NDArray, NDArray, NDArray]:
    """``A (n, 6, 6)`` with ``δ[n] = A[n] @ c``, the base Jacobians ``J (n, 6, 6)`` and the
    joint torques ``τ (n, 6)``, N·mm, of test poses ``q (n, 6)`` (rad) under wrenches
    ``wrench (n, 6)`` (N, N·mm, base frame).

    With ``dq (n, 6)`` (the joint deflection of the previous iteration, rad) the torque
    includes the geometric term ``K_g Δq`` (``K_g = ∂(Jᵀ w)/∂q``, Chen & Kao).
    """
    J = jacobian(robot, q, frame="base")
    tau = np.einsum("nri,nr->ni", J, wrench)
    if dq is not None:
        Kg = np.einsum("nkri,nr->nik", jacobian_derivative(robot, q), wrench)
        tau = tau + np.einsum("nik,nk->ni", Kg, dq)
    return J * tau[:, None, :], J, tau
