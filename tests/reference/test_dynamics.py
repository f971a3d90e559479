"""The mass matrix by the composite-rigid-body algorithm and the natural frequencies of rigid
links on joint springs: against pinocchio's CRBA on vendor URDFs, against the kinetic energy
of the links' own motion (finite differences of their poses), against SciPy's generalised
symmetric eigensolver."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from stiffmap.errors import InputError
from stiffmap.model.inertia import LinkInertias, inertia_tensor
from stiffmap.model.robot import Robot
from stiffmap.model.urdf import read_urdf_chain, robot_from_urdf
from stiffmap.reference import dynamics as dyn
from stiffmap.reference.kinematics import fk, jacobian
from stiffmap.reference.loads import ToolLoad

VENDOR = Path(__file__).parent.parent / "data" / "vendor"
#: The vendor URDFs that give every moving link an <inertial> (xacro's own output).
WITH_INERTIA = {
    "abb-irb1200": "abb_irb1200_support/urdf/irb1200_5_90.expected.urdf",
    "abb-irb120": "abb_irb120_support/urdf/irb120_3_58.expected.urdf",
    "kawasaki-rs007n": "khi_rs_description/urdf/rs007n.expected.urdf",
    "staubli-rx160": "staubli_rx160_support/urdf/rx160.expected.urdf",
    "ur3e": "ur_description/urdf/ur3e.expected.urdf",
    "ur5e": "ur_description/urdf/ur5e.expected.urdf",
    "doosan-m1013": "dsr_description2/xacro/m1013.expected.urdf",
    "kinova-gen3": "kortex_description/robots/gen3_6dof.expected.urdf",
}
K_NM = [4.0e5, 3.5e5, 2.0e5, 6.0e4, 5.0e4, 3.0e4]  # N·m/rad, test values


def _pinocchio_crba(path: Path, q: np.ndarray) -> np.ndarray:
    """pinocchio's CRBA of the URDF at URDF joint values ``q (n, 6)`` (continuous joints as
    pinocchio's unit-circle pairs), both triangles filled."""
    pin = pytest.importorskip("pinocchio", reason="pinocchio (PyPI 'pin') is not installed")
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    out = []
    for row in q:
        M = pin.crba(model, data, pin.integrate(model, pin.neutral(model), row))
        out.append(np.triu(M) + np.triu(M, 1).T)
    return np.array(out), [model.names[i] for i in range(1, model.njoints)]


def _uniform(n: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-np.pi, np.pi, (n, 6))


@pytest.mark.parametrize("key", WITH_INERTIA)
def test_the_chain_mass_matrix_equals_pinocchios_crba(key: str) -> None:
    path = VENDOR / WITH_INERTIA[key]
    loaded = read_urdf_chain(path)
    assert loaded.inertias is not None, loaded.inertia_problem
    q = _uniform(12, seed=31)
    want, names = _pinocchio_crba(path, q)
    assert tuple(names) == loaded.chain.joint_names
    got = dyn.chain_mass_matrix(loaded.chain, loaded.inertias, q)
    scale = np.abs(want).max(axis=(-2, -1), keepdims=True)
    assert np.abs(got - want).max() <= 1e-9 * scale.min()
    assert np.all(np.linalg.eigvalsh(got) > 0.0)


def test_fixed_links_with_inertia_fold_as_pinocchio_folds_them(tmp_path: Path) -> None:
    # A mass on a fixed child off the path (beside link 3) and on the tool flange (on it).
    text = (VENDOR / WITH_INERTIA["abb-irb120"]).read_text()
    extra = """
  <link name="sensor"><inertial><origin xyz="0.02 -0.05 0.1" rpy="0.3 -0.2 0.7"/>
    <mass value="1.5"/><inertia ixx="0.004" ixy="0.0005" ixz="-0.0002" iyy="0.003"
    iyz="0.0001" izz="0.005"/></inertial></link>
  <joint name="sensor_mount" type="fixed"><parent link="link_3"/><child link="sensor"/>
    <origin xyz="0.1 0.05 -0.02" rpy="0.1 0.5 -0.4"/></joint>
</robot>"""
    text = text.replace("</robot>", extra)
    text = text.replace(
        '<link name="tool0"/>',
        '<link name="tool0"><inertial><origin xyz="0 0.01 0.08" rpy="0 0 0"/>'
        '<mass value="2.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" '
        'izz="0.002"/></inertial></link>',
    )
    assert (
        text.count("<inertial>")
        == (VENDOR / WITH_INERTIA["abb-irb120"]).read_text().count("<inertial>") + 2
    )
    path = tmp_path / "irb120-extra.urdf"
    path.write_text(text)
    loaded = read_urdf_chain(path)
    plain = read_urdf_chain(VENDOR / WITH_INERTIA["abb-irb120"])
    np.testing.assert_allclose(loaded.inertias.mass - plain.inertias.mass, [0, 0, 1.5, 0, 0, 2.0])
    q = _uniform(8, seed=32)
    want, _ = _pinocchio_crba(path, q)
    got = dyn.chain_mass_matrix(loaded.chain, loaded.inertias, q)
    assert np.abs(got - want).max() <= 1e-9 * np.abs(want).max()


@pytest.mark.parametrize("key", WITH_INERTIA)
def test_the_robots_mass_matrix_is_the_chains_in_dh_joint_variables(key: str) -> None:
    path = VENDOR / WITH_INERTIA[key]
    robot = robot_from_urdf(path, stiffness=K_NM)
    loaded = read_urdf_chain(path)
    form = loaded.chain.to_dh()
    q_urdf = _uniform(10, seed=33)
    S = np.diag(robot.controller_sign)  # URDF joint values = sign · q
    want = S @ dyn.chain_mass_matrix(loaded.chain, loaded.inertias, q_urdf) @ S
    got = dyn.mass_matrix(robot, q_urdf * robot.controller_sign)
    # Exact DH models agree to rounding; an idealised one (Kinova: rounded twists) moves the
    # frames by form.deviation_mm, and the centres with them.
    tol = 1e-9 + 1e-2 * form.deviation_mm
    assert np.abs(got - want).max() <= tol * np.abs(want).max()


def _kinetic_energy_by_differences(robot: Robot, q: np.ndarray, qd: np.ndarray, load, h=1e-6):
    """Σ ½ m |v_c|² + ½ ωᵀ I ω over the links (and the load's point mass), J: the centres'
    velocities and the links' angular velocities by central differences of their poses along
    ``q + t q̇`` (nothing of the algorithm under test)."""
    inertia = robot.inertia
    Fp, Fm = fk(robot, q + h * qd, frames=True), fk(robot, q - h * qd, frames=True)
    F = fk(robot, q, frames=True)
    energy = 0.0
    for k in range(6):
        c = [G[k + 1, :3, :3] @ inertia.com[k] + G[k + 1, :3, 3] for G in (Fp, Fm)]
        v = (c[0] - c[1]) / (2 * h) * 1e-3  # m/s
        W = (Fp[k + 1, :3, :3] - Fm[k + 1, :3, :3]) / (2 * h) @ F[k + 1, :3, :3].T
        w = np.array([W[2, 1], W[0, 2], W[1, 0]])
        I_world = F[k + 1, :3, :3] @ inertia.inertia[k] @ F[k + 1, :3, :3].T
        energy += 0.5 * inertia.mass[k] * v @ v + 0.5 * w @ I_world @ w
    if load is not None:
        c = [G[7, :3, :3] @ np.asarray(load.cog) + G[7, :3, 3] for G in (Fp, Fm)]
        v = (c[0] - c[1]) / (2 * h) * 1e-3
        energy += 0.5 * load.mass_kg * v @ v
    return energy


@pytest.mark.parametrize("key", ["staubli-rx160", "ur5e", "doosan-m1013"])
def test_the_mass_matrix_gives_the_links_kinetic_energy(key: str) -> None:
    robot = robot_from_urdf(VENDOR / WITH_INERTIA[key], stiffness=K_NM)
    load = ToolLoad(mass_kg=12.0, cog=(30.0, -20.0, 150.0))
    rng = np.random.default_rng(34)
    q = rng.uniform(-np.pi, np.pi, (6, 6))
    qd = rng.normal(size=(6, 6))
    for with_load in (None, load):
        M = dyn.mass_matrix(robot, q, with_load)
        for k in range(len(q)):
            want = _kinetic_energy_by_differences(robot, q[k], qd[k], with_load)
            assert 0.5 * qd[k] @ M[k] @ qd[k] == pytest.approx(want, rel=1e-8)
    assert np.all(dyn.mass_matrix(robot, q, load) - dyn.mass_matrix(robot, q) != 0.0)


def test_the_tool_inertia_adds_its_rotational_energy() -> None:
    robot = robot_from_urdf(VENDOR / WITH_INERTIA["ur5e"], stiffness=K_NM)
    q = _uniform(4, seed=35)
    I_tool = inertia_tensor(0.02, 0.03, 0.015, 0.001, -0.002, 0.0005)
    extra = dyn.mass_matrix(robot, q, tool_inertia=I_tool) - dyn.mass_matrix(robot, q)
    Jw = jacobian(robot, q)[:, 3:, :]  # the tool turns with the TCP's angular velocity
    R = fk(robot, q)[:, :3, :3]
    want = np.swapaxes(Jw, -1, -2) @ R @ I_tool @ np.swapaxes(R, -1, -2) @ Jw
    np.testing.assert_allclose(extra, want, atol=1e-12)


# ---------------------------------------------------------------------------- modes
@pytest.mark.parametrize("key", ["abb-irb1200", "kawasaki-rs007n", "ur3e"])
def test_natural_frequencies_equal_scipys_generalised_eigenproblem(key: str) -> None:
    robot = robot_from_urdf(VENDOR / WITH_INERTIA[key], stiffness=K_NM)
    q = np.random.default_rng(36).uniform(*np.clip(robot.joint_limits.T, -3, 3), (10, 6))
    load = ToolLoad(mass_kg=5.0, cog=(0.0, 0.0, 80.0))
    modes = dyn.natural_modes(robot, q, load)
    M = dyn.mass_matrix(robot, q, load)
    Kq = np.diag(robot.joint_stiffness * 1e-3)  # N·m/rad
    J = jacobian(robot, q)
    for k in range(len(q)):
        lam, V = scipy.linalg.eigh(Kq, M[k])
        np.testing.assert_allclose(modes.frequency_hz[k], np.sqrt(lam) / (2 * np.pi), rtol=1e-9)
        v = modes.shapes[k]
        np.testing.assert_allclose(
            Kq @ v, M[k] @ v * (2 * np.pi * modes.frequency_hz[k]) ** 2, atol=1e-9 * Kq.max()
        )
        # The lowest mode's shape is SciPy's up to scale and sign; its TCP direction is J v.
        v1 = V[:, 0] / np.linalg.norm(V[:, 0])
        assert abs(v1 @ v[:, 0]) == pytest.approx(1.0, abs=1e-9)
        t = (J[k] @ V[:, 0])[:3]
        assert abs(modes.first_direction[k] @ t) / np.linalg.norm(t) == pytest.approx(1.0)
    assert np.all(modes.first_hz > 1.0) and np.all(modes.first_hz < 1e3)
    # Stiffer joints, higher frequencies: f scales with √k.
    stiffer = replace(robot, joint_stiffness=4.0 * robot.joint_stiffness)
    np.testing.assert_allclose(dyn.natural_modes(stiffer, q, load).first_hz, 2 * modes.first_hz)
    # A heavier tool lowers f₁.
    heavy = dyn.natural_modes(robot, q, ToolLoad(mass_kg=50.0, cog=(0.0, 0.0, 80.0)))
    assert np.all(heavy.first_hz < modes.first_hz)


def test_a_mode_without_inertia_has_an_infinite_frequency() -> None:
    # Two joints carry nothing: M is singular, SciPy's eigh(K, M) would fail.
    M = np.diag([2.0, 1.0, 0.5, 0.1, 0.0, 0.0])
    J = np.eye(6)
    modes = dyn.modes_from_matrices(np.full(6, 1e6), M, J)  # 1000 N·m/rad
    want = np.sqrt(1e3 / np.array([2.0, 1.0, 0.5, 0.1])) / (2 * np.pi)
    np.testing.assert_allclose(modes.frequency_hz[:4], want, rtol=1e-12)
    assert np.all(np.isinf(modes.frequency_hz[4:]))
    np.testing.assert_allclose(modes.first_direction, [1.0, 0.0, 0.0])


def test_frequency_in_a_direction_picks_the_lowest_mode_moving_along_it() -> None:
    M = np.diag([4.0, 1.0, 2.0, 1.0, 1.0, 1.0])  # mode along x lowest, then z, then y
    modes = dyn.modes_from_matrices(np.full(6, 1e6), M, np.eye(6))
    f = modes.frequency_hz
    assert dyn.frequency_in_direction(modes, [1.0, 0.0, 0.0]) == f[0]
    assert dyn.frequency_in_direction(modes, [0.0, 0.0, -3.0]) == f[1]
    assert dyn.frequency_in_direction(modes, [0.0, 1.0, 0.0]) == f[2]
    # 45° between x and z: both count (cos 45° ≥ 0.5); 80° from x only z does.
    assert dyn.frequency_in_direction(modes, [1.0, 0.0, 1.0]) == f[0]
    tilt = np.radians(80.0)
    assert dyn.frequency_in_direction(modes, [np.cos(tilt), 0.0, np.sin(tilt)]) == f[1]
    with pytest.raises(InputError, match="direction"):
        dyn.frequency_in_direction(modes, [0.0, 0.0, 0.0])


def test_a_robot_without_inertias_is_refused_in_one_line(tmp_path: Path) -> None:
    robot = Robot.preset("nachi-sc300f-02")
    assert robot.inertia is None
    with pytest.raises(InputError, match="has no link inertias") as info:
        dyn.natural_modes(robot, robot.home)
    assert "\n" not in str(info.value)
    kuka = robot_from_urdf(
        VENDOR / "kuka_kr10_support/urdf/kr10r1100sixx.expected.urdf", stiffness=K_NM
    )
    assert kuka.inertia is None and "inertia" not in kuka.notes  # the file gives none
    # One link without its <inertial>: the notes say which.
    text = (VENDOR / WITH_INERTIA["ur5e"]).read_text()
    start = text.index("<inertial>", text.index('<link name="forearm_link"'))
    end = text.index("</inertial>", start) + len("</inertial>")
    path = tmp_path / "ur5e-partial.urdf"
    path.write_text(text[:start] + text[end:])
    partial = robot_from_urdf(path, stiffness=K_NM)
    assert partial.inertia is None
    assert "No link inertias: no <inertial> mass on the links turned by joint 3." in partial.notes


def test_link_inertias_refuse_an_unphysical_body() -> None:
    ok = LinkInertias(np.ones(6), np.zeros((6, 3)), np.tile(np.eye(3), (6, 1, 1)))
    bad = np.array(ok.inertia)
    bad[2] = np.diag([1.0, 1.0, 3.0])  # 3 > 1 + 1
    with pytest.raises(ValueError, match="link 3: the principal moments break the triangle"):
        LinkInertias(ok.mass, ok.com, bad)
    with pytest.raises(ValueError, match="link 1: mass -1 kg"):
        LinkInertias(np.r_[-1.0, np.ones(5)], ok.com, ok.inertia)
