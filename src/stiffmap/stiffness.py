"""The paper's stiffness equations by name (Wang et al. §4–6), in mm, N and rad.

The functions are NumPy, batched over any leading axes, and live in
:mod:`stiffmap.reference.stiffness` (the reference the compiled engine is tested against);
this module gives them their public name. ``J`` is the geometric Jacobian in the base frame
(:func:`stiffmap.jacobian` with ``frame="base"``, rows ``vx vy vz ωx ωy ωz``), ``kq`` the joint
stiffness ``(..., 6)`` in N·mm/rad (``Robot.joint_stiffness``).

* :func:`joint_stiffness_matrix`: ``Kq = diag(kq)``, ``(..., 6, 6)`` N·mm/rad.
* :func:`joint_torques`: ``τ = Jᵀ F`` (§4), ``(..., 6)`` N·mm from a wrench ``(..., 6)`` in N
  and N·mm, base frame.
* :func:`compliance`: ``C = J Kq⁻¹ Jᵀ`` (§5), ``(..., 6, 6)``.
* :func:`cartesian_stiffness`: ``K = J⁻ᵀ Kq J⁻¹`` (§5), ``.K (..., 6, 6)`` with the scaled
  Jacobian's ``.cond (...)`` and ``.status (...)``.
* :func:`paper_index`: ``E = Σ kᵢᵢ + Σ_{i≠j} |kᵢⱼ|`` (§6) of ``K``, ``(...)``, mixed units.
* :func:`deflection`: ``dX = C F`` (eq. 3.14), translation mm and rotation mrad, base frame.
* :func:`directional_stiffness`: ``1 / (uᵀ C_tt u)`` along a direction ``u (..., 3)``, N/mm.
* :func:`displacement_index`: ``√λ_max(C_ttᵀ C_tt)``, the worst deflection per newton, mm/N.
* :func:`min_translational_stiffness`: ``1 / λ_max(C_tt)``, N/mm.
* :func:`index_values`: any index of :data:`stiffmap.INDICES`, in its unit.
* :func:`to_si`, :func:`compliance_to_si`: ``K`` in N/m, N, N·m/rad; ``C`` in m/N, 1/N,
  rad/(N·m).

``K`` has blocks ``[[K_tt, K_tr], [K_rt, K_rr]]`` in N/mm, N, N and N·mm/rad
(:func:`translational_block`, :func:`coupling_block`, :func:`rotational_block`); ``C`` in mm/N,
1/N, rad/N and rad/(N·mm). ``K`` is NaN with ``Status.SINGULAR`` where the scaled Jacobian's
condition number (:func:`condition_number`) exceeds :data:`SINGULAR_COND`. Under a load, the
geometric stiffness (:func:`geometric_stiffness`) enters ``C`` and ``K`` as ``Kg``.
"""

from stiffmap.reference.stiffness import (
    DEFAULT_LENGTH_MM,
    NEAR_SINGULAR_COND,
    SINGULAR_COND,
    CartesianStiffness,
    Deflection,
    cartesian_stiffness,
    compliance,
    compliance_to_si,
    condition_number,
    coupling_block,
    deflection,
    directional_stiffness,
    displacement_index,
    geometric_stiffness,
    index_values,
    joint_stiffness_matrix,
    joint_torques,
    min_translational_stiffness,
    paper_index,
    rotational_block,
    to_si,
    translational_block,
)

__all__ = [
    "DEFAULT_LENGTH_MM",
    "NEAR_SINGULAR_COND",
    "SINGULAR_COND",
    "CartesianStiffness",
    "Deflection",
    "cartesian_stiffness",
    "compliance",
    "compliance_to_si",
    "condition_number",
    "coupling_block",
    "deflection",
    "directional_stiffness",
    "displacement_index",
    "geometric_stiffness",
    "index_values",
    "joint_stiffness_matrix",
    "joint_torques",
    "min_translational_stiffness",
    "paper_index",
    "rotational_block",
    "to_si",
    "translational_block",
]
