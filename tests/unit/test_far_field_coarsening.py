"""Far-field z coarsening of the gelatin block (solver/mesh/block.py) and the tied hanging nodes
it needs (solver/kernels/ties.py, Model.tie_hanging_nodes).

Mesh: the coarsened block fills the same volume with positive elements, its slaves lie on their
edges, the estimate counts its elements exactly, the cells near the shot line keep the fine z
size, and the drawn skin has exactly the block's outer area (the interfaces are hidden).
Kinematics and forces: a uniform stress is in equilibrium on the tied mesh (the reduced force on
every interior node vanishes; without the tie transfer it does not), and a free block set moving
conserves momentum, keeps its energy balance and its slaves on their edges.
"""
import numpy as np
import pytest

from solver.mesh.block import PROTECTED_RADII, estimate_block_counts, graded_block
from solver.model import TIED_NODE, build_model
from solver.output.faces import outer_faces
from solver.reference.materials import GELATIN_PRESETS
from solver.simulation import Simulation

# 8 x 8 x 4 cm quarter block with 2 mm cells near the axis: levels 1, 2, 4 and 8 all occur
BLOCK = dict(length=0.04, width=0.16, height=0.16, fine_size=0.002, fine_radius=0.004, growth=1.5, max_size=0.02)


def _quad_area(points):
    """Area of planar quads (n, 4, 3)."""
    return 0.5 * np.linalg.norm(np.cross(points[:, 2] - points[:, 0], points[:, 3] - points[:, 1]), axis=1)


@pytest.mark.parametrize("symmetry", ["full", "half", "quarter"])
def test_the_coarsened_block_fills_the_same_volume_with_tied_hanging_nodes(symmetry):
    tensor = graded_block(**BLOCK, symmetry=symmetry)
    mesh = graded_block(**BLOCK, symmetry=symmetry, far_field_coarsening=True)
    assert mesh.n_elements < 0.7 * tensor.n_elements
    assert (mesh.n_elements, mesh.n_nodes) == estimate_block_counts(**BLOCK, symmetry=symmetry,
                                                                     far_field_coarsening=True)[:2]
    volumes = mesh.element_volumes()
    assert volumes.min() > 0
    assert volumes.sum() == pytest.approx(tensor.element_volumes().sum(), rel=1e-12)
    ties = mesh.ties
    on_edge = (1 - ties.weights)[:, None] * mesh.nodes[ties.masters[:, 0]] \
        + ties.weights[:, None] * mesh.nodes[ties.masters[:, 1]]
    np.testing.assert_allclose(on_edge, mesh.nodes[ties.slaves], atol=1e-15)
    assert ((ties.weights > 0) & (ties.weights < 1)).all()
    assert not np.isin(ties.masters, ties.slaves).any()
    used = np.zeros(mesh.n_nodes, bool)
    used[mesh.elements.ravel()] = True
    assert used.all()
    # near the shot line the cells keep the fine z size
    corners = mesh.nodes[mesh.elements]
    dz = np.ptp(corners[:, :, 2], axis=1)
    lo, hi = corners[:, :, :2].min(axis=1), corners[:, :, :2].max(axis=1)
    gap = np.where((lo <= 0) & (hi >= 0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))    # per x, y
    nearest = np.hypot(gap[:, 0], gap[:, 1])
    protected = nearest < PROTECTED_RADII * BLOCK["fine_radius"] - 1e-12
    assert protected.any() and np.allclose(dz[protected], BLOCK["fine_size"])
    assert set(np.round(dz / BLOCK["fine_size"], 9)) == {1, 2, 4, 8}
    # the drawn skin: the block's outer area, none of the interfaces
    faces, _ = outer_faces(mesh.elements, hidden=ties.hidden_faces)
    lengths = [BLOCK["length"], BLOCK["width"] / (1 if symmetry == "full" else 2),
               BLOCK["height"] / (2 if symmetry == "quarter" else 1)]
    expected = 2 * (lengths[0] * lengths[1] + lengths[0] * lengths[2] + lengths[1] * lengths[2])
    assert _quad_area(mesh.nodes[faces]).sum() == pytest.approx(expected, rel=1e-12)
    faces_all, _ = outer_faces(mesh.elements)
    assert _quad_area(mesh.nodes[faces_all]).sum() > 1.2 * expected     # what hiding removes


def test_without_coarsening_the_block_is_the_tensor_mesh():
    plain = graded_block(**BLOCK, symmetry="half")
    off = graded_block(**BLOCK, symmetry="half", far_field_coarsening=False)
    assert off.ties is None
    np.testing.assert_array_equal(off.elements, plain.elements)
    np.testing.assert_array_equal(off.nodes, plain.nodes)


def _tied_model(symmetry="full"):
    mesh = graded_block(**BLOCK, symmetry=symmetry, far_field_coarsening=True)
    gel = GELATIN_PRESETS["10pct-4C"]
    model = build_model(mesh.nodes, mesh.elements, np.zeros(mesh.n_elements, np.int32), [gel])
    total = model.mass.sum()
    model.tie_hanging_nodes(mesh.ties.slaves, mesh.ties.masters, mesh.ties.weights)
    assert model.mass.sum() == pytest.approx(total, rel=1e-13)          # the slaves' mass moved, none lost
    assert (model.mass[mesh.ties.slaves] == 0).all() and (model.constrained[mesh.ties.slaves] & TIED_NODE).all()
    return mesh, model


def _reduced_forces(model, with_ties=True):
    """Assembled nodal force of every node plus (with_ties) what its slaves pass to it."""
    from solver.kernels.ties import tie_gather
    flat = model.element_forces.reshape(-1, 3)
    force = np.zeros((model.n_nodes, 3))
    np.add.at(force, model.conn.reshape(-1), flat)
    if with_ties:
        tie_force = np.zeros((model.n_nodes, 3))
        tie_gather(model.tie_slaves, model.tie_masters, model.tie_weights, flat, model.node_slot_ptr,
                   model.node_slots, model.external_force, tie_force)
        force += tie_force
    force[model.tie_slaves] = 0.0
    return force


def test_a_uniform_stress_is_in_equilibrium_on_the_tied_mesh():
    mesh, model = _tied_model()
    stress = np.array([2e5, -1e5, -1e5, 5e4, -3e4, 2e4])          # deviatoric, xx yy zz xy yz zx [Pa]
    model.dev_stress[:] = stress
    sim = Simulation(model, max_energy_error=None)
    sim.element_pass_only(0.0)          # v = 0: the stress stays, the forces are B^T sigma
    x = model.x0
    interior = np.ones(model.n_nodes, bool)
    for axis in range(3):
        interior &= (x[:, axis] > x[:, axis].min() + 1e-9) & (x[:, axis] < x[:, axis].max() - 1e-9)
    interior[model.tie_slaves] = False
    masters = np.unique(model.tie_masters)
    scale = np.abs(model.element_forces).max()
    reduced = _reduced_forces(model)
    assert np.abs(reduced[interior]).max() < 1e-9 * scale
    unreduced = _reduced_forces(model, with_ties=False)
    assert np.abs(unreduced[np.intersect1d(np.flatnonzero(interior), masters)]).max() > 0.1 * scale


def smooth_velocity(model):
    """A smooth velocity field (a few m/s) on the masters and free nodes, the slaves interpolated
    (also used by test_subcycling.py)."""
    rng = np.random.default_rng(3)
    k = 2 * np.pi / 0.16
    x = model.x0
    model.v[:, 0] = 2.0 * np.sin(k * x[:, 2] * 2) + 0.5
    model.v[:, 1] = 1.0 * np.cos(k * x[:, 0]) * np.sin(k * x[:, 2])
    model.v[:, 2] = 3.0 * np.sin(k * x[:, 1]) + rng.uniform(-0.1, 0.1)
    s, mm, w = model.tie_slaves, model.tie_masters, model.tie_weights
    model.v[s] = (1 - w)[:, None] * model.v[mm[:, 0]] + w[:, None] * model.v[mm[:, 1]]


def test_a_free_tied_block_conserves_momentum_and_energy():
    mesh, model = _tied_model("full")
    smooth_velocity(model)
    s, mm, w = model.tie_slaves, model.tie_masters, model.tie_weights
    momentum0 = (model.mass[:, None] * model.v).sum(axis=0)
    sim = Simulation(model, max_energy_error=None)
    sim.advance(2e-4)
    assert sim.steps > 100
    assert np.isfinite(model.x).all() and np.isfinite(model.v).all()
    momentum = (model.mass[:, None] * model.v).sum(axis=0)
    scale = np.abs(model.mass[:, None] * model.v).sum()
    np.testing.assert_allclose(momentum, momentum0, atol=1e-12 * scale)
    assert abs(sim.audit().balance_error) < 1e-3
    on_edge = (1 - w)[:, None] * model.x[mm[:, 0]] + w[:, None] * model.x[mm[:, 1]]
    np.testing.assert_allclose(model.x[s], on_edge, atol=1e-15)


def test_the_contact_mass_follows_a_shedding_projectile_and_keeps_the_tied_shares():
    """The contact sees `contact_mass`: a tied node's own share, and everywhere else `mass`, also after
    a deformable projectile's eroded element took its share off the remnant (found on the V-MAX: with a
    stale copy the contact pushed the remnant's nodes with their pre-shedding mass)."""
    from solver.mesh.block import box
    from solver.reference.materials import LEAD
    gel_mesh = graded_block(**BLOCK, symmetry="quarter", far_field_coarsening=True)
    lead = box(2, 1, 1, 2e-3, 1e-3, 1e-3, origin=(0.0, 0.0, -5e-3))
    mesh = gel_mesh.merged(lead)
    gel = GELATIN_PRESETS["10pct-4C"]
    material = np.concatenate([np.zeros(gel_mesh.n_elements, np.int32), np.ones(2, np.int32)])
    model = build_model(mesh.nodes, mesh.elements, material, [gel, LEAD])
    model.tie_hanging_nodes(mesh.ties.slaves, mesh.ties.masters, mesh.ties.weights)
    lead_elements = np.flatnonzero(model.material == 1)
    lead_nodes = np.unique(model.conn[lead_elements])
    model.v[lead_nodes, 2] = 50.0
    sim = Simulation(model, max_energy_error=None, shedding_elements=lead_elements)
    sim.start()
    model.alive[lead_elements[0]] = 0.0
    before = model.mass[lead_nodes].copy()
    sim.advance(sim.time + 3 * sim.dt, chunk_steps=1)
    assert (model.mass[lead_nodes] < before).any()                     # the share was shed
    np.testing.assert_array_equal(model.contact_mass[lead_nodes], model.mass[lead_nodes])
    np.testing.assert_array_equal(model.contact_mass[model.tie_slaves], model.tie_slave_mass)
    free = np.setdiff1d(np.arange(model.n_nodes), model.tie_slaves)
    np.testing.assert_array_equal(model.contact_mass[free], model.mass[free])
