"""An intact gel cell that holds a projectile node fails (solver/contact/step.py,
holds_projectile_node).

The contact pairs projectile nodes with exposed gel faces only. A node that got inside a cell whose
six faces are all interior is never pushed out; on a narrower preview mesh the rim nodes of the
7N6's remnant rode inside the intact column along the shot line (full hard case 7n6_1500,
penetration 0.286 of an element against the gate of 0.2). Here a rigid BB is set 3 mm into an
intact block (its nose in the second layer of cells, 1.5 mm each at preview) and one cycle is run:
every cell holding a ball node deeper than 0.2 of its smallest extent must have failed, and no cell
that holds none."""
import numpy as np

from solver.contact.step import CONTAINED_DEPTH, holds_projectile_node, nodes_by_z
from solver.kernels.point_in_hex import depth_in_element
from solver.mesh.block import box
from solver.rigid.body import POS
from solver.simulation import Simulation
from test_contact_kinematic import small_bb_case

XE = np.empty((8, 3))      # scratch for a cell's corners (holds_projectile_node)


def _deepest_relative_depth(x, conn, e, nodes):
    """Largest depth of nodes inside hex e over the smallest extent of its box."""
    xe = x[conn[e]]
    size = (xe.max(axis=0) - xe.min(axis=0)).min()
    return max(depth_in_element(x[n], xe) for n in nodes) / size


def test_a_node_counts_as_held_only_beyond_the_depth_fraction():
    mesh = box(1, 1, 1, 1e-3, 1e-3, 1e-3)
    x = np.vstack([mesh.nodes, [[0.5e-3, 0.5e-3, 0.5e-3],                    # centre: 0.5 deep
                                [0.5e-3, 0.5e-3, 0.5 * CONTAINED_DEPTH * 1e-3],   # dents the bottom
                                [0.5e-3, 0.5e-3, 1.5e-3]]])                  # outside
    conn = mesh.elements
    lo, hi = x[-3:].min(axis=0), x[-3:].max(axis=0)
    for node, held in ((8, True), (9, False), (10, False)):
        assert holds_projectile_node(x, conn, 0, *nodes_by_z(x, np.array([node]), 1), x[node], x[node], XE) == held
    # three nodes, listed out of z order: sorted, the one inside is found by the cell's z span
    nodes = np.array([10, 8, 9])
    by_z = nodes_by_z(x, nodes, 3)
    assert list(by_z[0]) == [9, 8, 10]
    assert holds_projectile_node(x, conn, 0, *by_z, lo, hi, XE)
    assert not holds_projectile_node(x, conn, 0, *nodes_by_z(x, nodes[[0, 2]], 2), lo, hi, XE)
    # the nodes' box is the prefilter: a box that misses the element holds nothing
    assert not holds_projectile_node(x, conn, 0, *by_z, lo + 2e-3, hi + 2e-3, XE)


def test_intact_cells_that_hold_a_ball_node_fail_in_one_cycle():
    case = small_bb_case()
    m = case.model
    nodes = case.contact.projectile_nodes
    shift = 3e-3 - m.x[case.projectile_node_ids, 2].max()     # nose 3 mm behind the front face
    m.x[case.projectile_node_ids, 2] += shift
    case.rigid.state[POS + 2] += shift
    gel = case.gel_element_ids
    depth = np.array([_deepest_relative_depth(m.x, m.conn, e, nodes) for e in gel])
    held = gel[depth > 0.2]
    free = gel[depth == 0.0]
    assert held.size >= 2, "the ball's nose sits inside several cells"
    interior_only = [e for e in held if m.x[m.conn[e], 2].min() > 0.0]
    assert interior_only, "some of them have no face on the block's front (the contact never sees those)"

    sim = Simulation(m, contact=case.contact, rigid=case.rigid)
    sim.start()
    steps = sim.steps
    sim.advance(sim.time + 1e-15, chunk_steps=1, max_steps=1)
    assert sim.steps == steps + 1
    assert np.all(m.alive[held] < 1.0), f"intact cells still holding ball nodes: {held[m.alive[held] >= 1.0]}"
    assert np.all(m.alive[free] >= 1.0), "a cell that held no ball node failed"
