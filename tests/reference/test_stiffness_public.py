"""The paper's equations by their public names: ``stiffmap.stiffness`` and the top-level names
are the reference's functions themselves (re-exported, not copied), and they compute what the
paper's formulas say, checked here with explicit inverses."""

from __future__ import annotations

import numpy as np

import stiffmap
from stiffmap import stiffness
from stiffmap.reference import stiffness as reference
from stiffmap.reference.kinematics import jacobian

TOP_LEVEL = ("cartesian_stiffness", "compliance", "deflection", "directional_stiffness",
             "paper_index", "to_si")  # fmt: skip


def test_the_public_names_are_the_references_functions() -> None:
    assert sorted(stiffness.__all__) == sorted(set(stiffness.__all__))
    assert set(stiffness.__all__) <= set(reference.__all__)
    for name in stiffness.__all__:
        assert getattr(stiffness, name) is getattr(reference, name), name
    for name in TOP_LEVEL:
        assert name in stiffmap.__all__
        assert getattr(stiffmap, name) is getattr(reference, name), name
    # Every function a user of the paper needs, the index functions among them.
    for name in ("joint_torques", "displacement_index", "min_translational_stiffness",
                 "index_values", "compliance_to_si", "condition_number"):  # fmt: skip
        assert callable(getattr(stiffness, name)), name


def test_the_equations_by_hand(nachi) -> None:
    rng = np.random.default_rng(29)
    q = nachi.home + rng.uniform(-0.4, 0.4, size=(3, 6))
    J = jacobian(nachi, q, frame="base")
    kq = nachi.joint_stiffness
    Jinv = np.linalg.inv(J)
    K_hand = np.swapaxes(Jinv, -1, -2) @ np.diag(kq) @ Jinv  # K = J⁻ᵀ Kq J⁻¹
    C_hand = J @ np.diag(1.0 / kq) @ np.swapaxes(J, -1, -2)  # C = J Kq⁻¹ Jᵀ
    K = stiffmap.cartesian_stiffness(J, kq).K
    C = stiffmap.compliance(J, kq)
    np.testing.assert_allclose(K, K_hand, rtol=1e-7, atol=1e-9 * np.abs(K_hand).max())
    np.testing.assert_allclose(C, C_hand, rtol=1e-9, atol=1e-12 * np.abs(C_hand).max())
    # E = Σ kᵢᵢ + Σ_{i≠j} |kᵢⱼ|, entry by entry.
    E = [sum(k[i, j] if i == j else abs(k[i, j]) for i in range(6) for j in range(6))
         for k in K_hand]  # fmt: skip
    np.testing.assert_allclose(stiffmap.paper_index(K), E, rtol=1e-7)
    # dX = C F, and along a force direction u the stiffness is f / (u · dX).
    F = np.array([100.0, -50.0, 30.0, 0.0, 0.0, 0.0])
    d = stiffmap.deflection(C, F)
    np.testing.assert_allclose(d.translation, (C_hand @ F)[:, :3], rtol=1e-9)
    u = F[:3] / np.linalg.norm(F[:3])
    along = d.translation @ u / np.linalg.norm(F[:3])  # mm per N along u
    np.testing.assert_allclose(stiffmap.directional_stiffness(C, u), 1.0 / along, rtol=1e-9)
    # SI: the same wrench from the same motion, with lengths in m and moments in N·m.
    dX_si = rng.normal(size=6) * [1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4]  # m, rad
    F_mm = K_hand @ (dX_si * [1e3, 1e3, 1e3, 1.0, 1.0, 1.0])  # N, N·mm
    F_si = F_mm * [1.0, 1.0, 1.0, 1e-3, 1e-3, 1e-3]
    np.testing.assert_allclose(stiffmap.to_si(K) @ dX_si, F_si, rtol=1e-6,
                               atol=1e-9 * np.abs(F_si).max())  # fmt: skip
