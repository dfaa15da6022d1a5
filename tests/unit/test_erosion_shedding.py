"""A deformable projectile's eroded element takes its mass share off the nodes it shared with the
live remnant (solver/erosion.shed_eroded_mass, applied by Simulation before each run of cycles):
momentum and kinetic energy leave with it and are booked as eroded energy, so the balance holds;
nodes no live element holds keep their mass and fly on as fragments."""
import numpy as np
import pytest

from solver.mesh.block import box
from solver.model import build_model
from solver.reference.materials import LEAD
from solver.simulation import Simulation

SPEED = 100.0


def _moving_bar(shedding: bool):
    """Two 1 mm lead cubes side by side along x (sharing four nodes), all moving at SPEED along z;
    the first one eroded."""
    mesh = box(2, 1, 1, 2e-3, 1e-3, 1e-3)
    m = build_model(mesh.nodes, mesh.elements, np.zeros(2, np.int32), [LEAD])
    m.v[:, 2] = SPEED
    sim = Simulation(m, max_energy_error=None, shedding_elements=np.arange(2) if shedding else None)
    sim.start()
    m.alive[0] = 0.0
    return m, sim


def test_the_eroded_share_leaves_the_shared_nodes_with_its_kinetic_energy():
    m, sim = _moving_bar(True)
    mass_before = m.mass.copy()
    share = LEAD.density * m.vol0[0] / 8.0
    shared = np.intersect1d(m.conn[0], m.conn[1])
    only_first = np.setdiff1d(m.conn[0], m.conn[1])
    assert len(shared) == 4 and len(only_first) == 4
    sim.advance(sim.time + 3 * sim.dt, chunk_steps=1)
    np.testing.assert_allclose(m.mass[shared], mass_before[shared] - share, rtol=1e-12)
    np.testing.assert_allclose(m.mass[only_first], mass_before[only_first], rtol=0)   # free fragment nodes
    assert sim.shed_mass == pytest.approx(4 * share, rel=1e-12)
    assert sim.shed_kinetic == pytest.approx(0.5 * 4 * share * SPEED ** 2, rel=1e-6)
    audit = sim.audit()
    assert abs(audit.balance_error) < 1e-6, audit        # what left is booked, nothing is lost
    sim.advance(sim.time + 3 * sim.dt, chunk_steps=1)
    assert sim.shed_mass == pytest.approx(4 * share, rel=1e-12)      # each element is taken once


def test_without_shedding_the_nodes_keep_their_mass():
    m, sim = _moving_bar(False)
    mass_before = m.mass.copy()
    sim.advance(sim.time + 3 * sim.dt, chunk_steps=1)
    np.testing.assert_array_equal(m.mass, mass_before)
    assert sim.shed_mass == 0.0 and sim.shed_kinetic == 0.0
