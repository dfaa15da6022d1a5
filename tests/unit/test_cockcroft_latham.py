"""Cockcroft-Latham failure (Material.erosion_cockcroft_latham, solver/erosion.py, applied per Gauss
point in solver/kernels/hex8_selective.py): the damage D = integral of max(sigma_1, 0) d eps_p / W_c
grows in stretched metal and not in compressed metal, and the element starts to fail at D = 1."""
import math

import numba
import numpy as np
import pytest

from solver.erosion import largest_principal_stress
from solver.mesh.block import box
from solver.model import X_DOF, Y_DOF, Z_DOF, build_model
from solver.reference.materials import LEAD, STEEL_ELASTIC, JohnsonCook, MaterialError, validate_material
from solver.simulation import Simulation

# lead without rate and thermal terms, so the flow stress is A + B eps_p and the failure strain of
# uniaxial tension has a closed form: W(eps) = A eps + B eps^2 / 2 = W_c
A, B, WC = 24e6, 40e6, 40e6
PLAIN_LEAD = LEAD.with_(name="lead-plain-cl", erosion_plastic_strain=None, erosion_cockcroft_latham=WC,
                        strength=JohnsonCook(A=A, B=B, n=1.0, C=0.0, m=0.0, reference_strain_rate=1.0,
                                             room_temperature=293.0, melt_temperature=760.0))
TENSION_FAILURE_STRAIN = (-A + math.sqrt(A * A + 2.0 * B * WC)) / B      # 0.936


@numba.njit
def _largest(s, p):
    return largest_principal_stress(s[0], s[1], s[2], s[3], s[4], s[5], p)


@pytest.mark.parametrize("seed", range(6))
def test_largest_principal_stress_is_the_largest_eigenvalue(seed):
    rng = np.random.default_rng(seed)
    sigma = rng.normal(size=(3, 3)) * 1e8
    sigma = 0.5 * (sigma + sigma.T)
    if seed == 4:                                  # repeated eigenvalues: uniaxial, the Lode angle's ends
        sigma = np.diag([3e8, -1e8, -1e8])
    if seed == 5:
        sigma = np.diag([1e8, 1e8, -2e8])
    p = -np.trace(sigma) / 3.0
    s = sigma + p * np.eye(3)
    got = _largest(np.array([s[0, 0], s[1, 1], s[2, 2], s[0, 1], s[1, 2], s[2, 0]]), p)
    assert got == pytest.approx(np.linalg.eigvalsh(sigma).max(), abs=1e-6 * np.abs(sigma).max())
    assert _largest(np.zeros(6), 5e6) == -5e6      # hydrostatic: sigma_1 = -p


def _stretched_cube(speed, material=PLAIN_LEAD):
    """A 1 mm cube of PLAIN_LEAD pulled (speed > 0) or pushed along z at a constant end speed, its
    sides free (the x = 0 and y = 0 faces are symmetry planes): uniaxial stress. The cube starts in the
    isochoric flow of that stretch (the plastic flow it settles into), so that the end's start does not
    ring the cube's volume: a cube at rest rings with lateral stresses of ~10 MPa for tens of
    microseconds, which the criterion rightly counts."""
    mesh = box(1, 1, 1, 1e-3, 1e-3, 1e-3)
    m = build_model(mesh.nodes, mesh.elements, np.zeros(1, np.int32), [material])
    x = m.x0
    m.constrain(np.flatnonzero(x[:, 2] < 1e-9), Z_DOF)
    m.constrain(np.flatnonzero(x[:, 2] > 1e-3 - 1e-9), Z_DOF, velocity=(0.0, 0.0, speed))
    m.constrain(np.flatnonzero(x[:, 0] < 1e-9), X_DOF)
    m.constrain(np.flatnonzero(x[:, 1] < 1e-9), Y_DOF)
    rate = speed / 1e-3
    m.set_velocity(np.arange(m.n_nodes), np.stack([-0.5 * rate * x[:, 0], -0.5 * rate * x[:, 1], rate * x[:, 2]], 1))
    return m, Simulation(m, max_energy_error=None)


def test_stretched_lead_fails_where_the_tensile_plastic_work_reaches_the_critical_value():
    m, sim = _stretched_cube(10.0)                 # 10^4 1/s
    sim.start()
    while m.alive[0] >= 1.0 and sim.time < 2e-4:
        sim.advance(sim.time + sim.dt, max_steps=1, chunk_steps=1)
    assert m.alive[0] < 1.0, f"did not fail by eps_p = {m.plastic_strain[0]:.3f}"
    # the ramp-down started on the step where D reached 1: eps_p within one step's strain of the
    # closed form (the elastic part and the finite step make up the difference)
    assert m.plastic_strain[0] == pytest.approx(TENSION_FAILURE_STRAIN, rel=0.02)
    assert m.ip_damage[0].mean() == pytest.approx(1.0, abs=0.02)


def test_compressed_lead_flows_without_damage():
    m, sim = _stretched_cube(-10.0)
    sim.advance(0.6e-4)                            # eps_p ~ 0.9 in compression, past the tensile failure strain
    assert m.plastic_strain[0] > TENSION_FAILURE_STRAIN * 0.8
    assert m.alive[0] == 1.0
    # sigma_1 = 0 in uniaxial compression; what is counted is the lateral ringing of the explicit
    # cube (+-0.2 MPa, under 0.5 % of the flow stress): measured 0.007, against 1 at this strain in tension
    assert np.abs(m.ip_damage).max() < 0.02


def test_without_the_criterion_the_damage_is_not_kept():
    m, sim = _stretched_cube(10.0, PLAIN_LEAD.with_(name="lead-no-cl", erosion_cockcroft_latham=None))
    sim.advance(1.2e-4)
    assert m.alive[0] == 1.0 and (m.ip_damage == 0.0).all()


@pytest.mark.parametrize("change, message", [
    ({"erosion_cockcroft_latham": 0.0}, "erosion_cockcroft_latham"),
    ({"erosion_cockcroft_latham": math.nan}, "erosion_cockcroft_latham"),
])
def test_the_critical_work_is_validated(change, message):
    with pytest.raises(MaterialError, match=message):
        validate_material(PLAIN_LEAD.with_(name="bad", **change))


def test_the_library_carries_the_published_cockcroft_latham_sets():
    from solver.materials import params as P
    from solver.materials.params import pack_material
    from solver.reference.materials import LIBRARY
    for name, work in (("lead-flores-johnson", 175e6), ("brass-flores-johnson", 914e6)):
        mat = LIBRARY[name]
        assert mat.erosion_cockcroft_latham == work and mat.erosion_plastic_strain is None
        assert pack_material(mat)[P.EROSION_CL_WORK] == work
    assert pack_material(LIBRARY["lead"])[P.EROSION_CL_WORK] == 0.0      # the library bullets' lead: strain only


def test_the_criterion_needs_gauss_points():
    with pytest.raises(MaterialError, match="selective_reduced"):
        validate_material(STEEL_ELASTIC.with_(name="bad", erosion_cockcroft_latham=100e6))
