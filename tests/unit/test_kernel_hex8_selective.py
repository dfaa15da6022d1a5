"""The selective-reduced hex of the metals (solver/kernels/hex8_selective.py) against the one-point
hex and the textbook identities it rests on."""
import math

import numba
import numpy as np
import pytest

from solver.kernels.hex8 import volume_gradients
from solver.kernels.hex8_selective import N_POINTS, gauss_point_gradients
from solver.materials import params as P
from solver.mesh.block import box
from solver.model import ALL_DOFS, build_model
from solver.reference.materials import LEAD, STEEL_ELASTIC, MaterialError, validate_material
from solver.simulation import Simulation

XI = np.array([-1, 1, 1, -1, -1, 1, 1, -1.0])
ETA = np.array([-1, -1, 1, 1, -1, -1, 1, 1.0])
ZETA = np.array([-1, -1, -1, -1, 1, 1, 1, 1.0])
SELECTIVE_STEEL = STEEL_ELASTIC.with_(name="steel-elastic-sr", element_formulation="selective_reduced")


def _distorted_hex(seed):
    rng = np.random.default_rng(seed)
    xe = np.stack([(XI + 1) / 2, (ETA + 1) / 2, (ZETA + 1) / 2]) * np.array([[1.0], [1.3], [0.7]])
    return np.ascontiguousarray(xe + 0.15 * rng.uniform(-1, 1, (3, 8)))


@numba.njit
def _gauss_sums(xe):
    grad = np.empty((3, 8))
    b = np.empty((3, 8))
    volume = volume_gradients(xe, b)
    det_sum = 0.0
    grad_sum = np.zeros((3, 8))
    for g in range(N_POINTS):
        det = gauss_point_gradients(xe, g, grad)
        det_sum += det
        grad_sum += det * grad
    return volume, b, det_sum, grad_sum


@pytest.mark.parametrize("seed", range(4))
def test_gauss_rule_integrates_volume_and_its_gradients_exactly(seed):
    # the pressure force (p + q) b_a is the exact mean-dilatation force only because
    # sum_g det J_g grad N_a(g) = b_a and sum_g det J_g = V for a trilinear hex
    volume, b, det_sum, grad_sum = _gauss_sums(_distorted_hex(seed))
    assert det_sum == pytest.approx(volume, rel=1e-13)
    np.testing.assert_allclose(grad_sum, b, atol=1e-14 * np.abs(b).max())


def _one_block(material, seed=3):
    mesh = box(2, 2, 2, 2e-3, 2e-3, 2e-3, perturb=0.15, seed=seed)
    return build_model(mesh.nodes, mesh.elements, np.zeros(len(mesh.elements), np.int32), [material])


def _element_pass(model, dt):
    sim = Simulation(model, max_energy_error=None)
    sim.element_pass_only(dt)
    return sim


def test_formulation_is_packed_and_validated():
    assert LEAD.element_formulation == "selective_reduced"
    one = _one_block(STEEL_ELASTIC)
    sr = _one_block(SELECTIVE_STEEL)
    assert one.mat_params[0, P.ELEMENT_FORMULATION] == P.ONE_POINT
    assert sr.mat_params[0, P.ELEMENT_FORMULATION] == P.SELECTIVE_REDUCED
    assert (one.integration_point_slot == -1).all() and one.ip_dev_stress.shape == (0, 8, 6)
    assert (sr.integration_point_slot == np.arange(sr.n_elements)).all()
    assert sr.ip_dev_stress.shape == (sr.n_elements, 8, 6)
    assert (sr.ip_temperature == SELECTIVE_STEEL.initial_temperature).all()
    with pytest.raises(MaterialError, match="element_formulation"):
        validate_material(STEEL_ELASTIC.with_(element_formulation="fully_integrated"))


def test_linear_velocity_field_gives_the_one_point_element_exactly():
    """A linear velocity field has the same gradient at every point of a trilinear hex: the
    selective-reduced element must then give the one-point element's stress, pressure, energy,
    time step and forces (whose FB hourglass force vanishes for a linear field)."""
    rng = np.random.default_rng(7)
    L = rng.uniform(-1, 1, (3, 3)) * 1e3           # 1/s
    results = []
    for material in (STEEL_ELASTIC, SELECTIVE_STEEL):
        m = _one_block(material)
        m.v[:] = m.x0 @ L.T
        sim = _element_pass(m, 1e-8)
        _element_pass(m, 1e-8)        # a second cycle: the rotation of a non-zero stress
        results.append((m, sim))
    (a, sa), (b, sb) = results
    scale = np.abs(a.dev_stress).max()
    assert scale > 0
    np.testing.assert_allclose(b.dev_stress, a.dev_stress, atol=1e-10 * scale)
    np.testing.assert_allclose(b.ip_dev_stress, np.repeat(a.dev_stress[:, None, :], 8, axis=1), atol=1e-10 * scale)
    # the nodes do not move here (element passes only), so the pressure is the round-off of V0/V - 1 times
    # K (~4e-5 Pa); it differs between the two kernels' operation orders by up to 50 %: compared at the
    # pressure of a relative volume error of 1e-14 (session 11: the one-point kernel's operation order
    # changed with the subcycling branches; exactly equal before)
    bulk = STEEL_ELASTIC.eos.bulk_modulus
    np.testing.assert_allclose(b.pressure, a.pressure, rtol=1e-12, atol=1e-14 * bulk)
    np.testing.assert_allclose(b.energy, a.energy, rtol=1e-9)
    np.testing.assert_allclose(sb.chunk_dt, sa.chunk_dt, rtol=1e-14)
    force_scale = np.abs(a.element_forces).max()
    np.testing.assert_allclose(b.element_forces, a.element_forces, atol=1e-9 * force_scale)
    assert (b.hourglass_energy == 0).all()
    assert np.abs(a.hourglass_energy).max() < 1e-12 * np.abs(a.energy * a.vol0).max()   # round-off


def test_hourglass_mode_meets_stiffness_not_viscosity():
    """An hourglass velocity pattern strains the Gauss points: the element resists it with its
    stress (power -f.v > 0 once stressed) and books no hourglass energy; the one-point element
    without hourglass control would not see it at all (its mean gradient is zero)."""
    mesh = box(1, 1, 1, 1e-3, 1e-3, 1e-3)
    m = build_model(mesh.nodes, mesh.elements, np.zeros(1, np.int32), [SELECTIVE_STEEL])
    # h_1 = (+ + - - - - + +) in x: a bending mode with zero mean gradient
    h1 = np.array([1, 1, -1, -1, -1, -1, 1, 1.0])
    m.v[m.conn[0], 0] = h1
    _element_pass(m, 1e-9)
    _element_pass(m, 1e-9)
    v = m.v[m.conn[0]]
    power = -np.sum(m.element_forces[0] * v)
    assert power > 0.0
    assert np.abs(m.ip_dev_stress).max() > 0.0
    assert m.hourglass_energy[0] == 0.0
    assert m.energy[0] > 0.0


def test_rigid_rotation_rotates_the_gauss_point_stresses():
    """90 deg rigid rotation about a skew axis (as the verify case rigid-rotation does for the
    one-point element): every Gauss point's stress becomes R s0 R^T, invariants unchanged."""
    from solver.kernels.node_pass import node_pass
    m = _one_block(SELECTIVE_STEEL, seed=5)
    s0 = np.array([100.0, -60.0, -40.0, 30.0, 10.0, -20.0]) * 1e6
    m.ip_dev_stress[:] = s0
    axis = np.array([1.0, 2.0, 3.0]) / math.sqrt(14.0)
    centre = m.x0.mean(axis=0)
    X = m.x0 - centre
    n_steps, total, dt = 400, math.pi / 2, 1e-9
    m.constrain(np.arange(m.n_nodes), ALL_DOFS)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])

    def rotation(angle):
        return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K

    sim = None
    forces = m.element_forces.reshape(-1, 3)
    for step in range(n_steps):
        sim = _element_pass(m, dt if step > 0 else 0.0)
        target = centre + X @ rotation(total * (step + 1) / n_steps).T
        m.v[:] = (target - m.x) / dt
        node_pass(m.x, m.v, m.mass, m.constrained, forces, m.node_slot_ptr, m.node_slots, m.external_force,
                  m.tie_arrays()[3], dt, dt, False, 0.0, sim.chunk_sums,
                  np.zeros(0, np.int8), np.zeros(0), 0, np.zeros(3))
    _element_pass(m, dt)

    def tensor(s):
        return np.array([[s[0], s[3], s[5]], [s[3], s[1], s[4]], [s[5], s[4], s[2]]])

    R = rotation(total)
    expected = R @ tensor(s0) @ R.T
    got = np.array([[tensor(s) for s in element] for element in m.ip_dev_stress])
    assert np.abs(got - expected).max() / np.abs(s0).max() < 1e-6
    assert (m.plastic_strain == 0).all() and (m.hourglass_energy == 0).all()


def test_folded_gauss_point_starts_the_erosion_ramp_and_keeps_forces_consistent():
    """A corner pushed in past its Gauss point (det J < 0 there, the volume still positive) cannot
    be integrated at that point: the element starts the soft erosion ramp-down (the one-point
    element's inverted-volume test, per point), and its forces stay finite and self-equilibrated."""
    from solver.erosion import FIRST_RAMP
    mesh = box(1, 1, 1, 1e-3, 1e-3, 1e-3)
    m = build_model(mesh.nodes, mesh.elements, np.zeros(1, np.int32), [SELECTIVE_STEEL])
    corner = m.conn[0, 6]                        # the node at (1, 1, 1) mm
    m.x[corner] = 0.3e-3                         # pushed in towards node 0
    m.v[m.conn[0]] = np.random.default_rng(2).uniform(-1, 1, (8, 3))
    _element_pass(m, 1e-9)
    assert m.alive[0] == FIRST_RAMP
    forces = m.element_forces[0]
    assert np.isfinite(forces).all()
    np.testing.assert_allclose(forces.sum(axis=0), 0.0, atol=1e-9 * np.abs(forces).max())
