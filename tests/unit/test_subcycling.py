"""Time subcycling (solver/kernels/subcycle.py): elements whose own stable step is 2-4x the
global one are updated every 2nd or 4th step, their nodes moved at the end of each period.

- the levels: nodes take the smallest level of their live elements, the projectile's
  neighbourhood and the metal stay at level 0, a tie group shares one level;
- every call of the time loop ends with all nodes synchronised: a block in uniform motion is
  exactly where it should be, however its nodes were stepped;
- a free tied block with a smooth velocity field conserves momentum to round-off, keeps its
  energy balance, its slaves on their edges, updates far fewer elements, and moves like the run
  without subcycling.
"""
import copy

import numpy as np
import pytest

from solver.kernels.element_pass import CHUNK as ELEMENT_CHUNK
from solver.kernels.element_pass import element_pass
from solver.kernels.schedule import spread_stride, substep_stride
from solver.kernels.subcycle import (LEVEL_MARGIN, MAX_LEVEL, SUB_DT, SUB_ELEMENT_COUNTS, SUB_MIN_STEP_FRACTION,
                                     SUB_ZONE, assign_levels, level_counts)
from solver.mesh.block import box, graded_block
from solver.model import build_model
from solver.reference.materials import GELATIN_PRESETS, LEAD
from solver.simulation import Simulation
from test_far_field_coarsening import smooth_velocity   # (tests/unit is on the path)

# the far-field test's block: 2 mm cells near the axis, columns 2-8x longer far from it
BLOCK = dict(length=0.04, width=0.16, height=0.16, fine_size=0.002, fine_radius=0.004, growth=1.5, max_size=0.02)
# a larger block with a thinner fine zone, so that most elements can take longer steps
WIDE_BLOCK = dict(length=0.06, width=0.2, height=0.2, fine_size=0.002, fine_radius=0.002, growth=1.6, max_size=0.02)
# a block of enough chunks for the spread order to differ from the plain one (4 930 elements in 10 chunks of
# the element pass)
LONG_BLOCK = dict(length=0.08, width=0.08, height=0.08, fine_size=0.001, fine_radius=0.003, growth=1.3, max_size=0.01)


def _model(with_lead=False, block=BLOCK):
    gel_mesh = graded_block(**block, symmetry="quarter", far_field_coarsening=True)
    mesh, materials = gel_mesh, [GELATIN_PRESETS["10pct-4C"]]
    material = np.zeros(gel_mesh.n_elements, np.int32)
    if with_lead:
        mesh = gel_mesh.merged(box(2, 1, 1, 2e-3, 1e-3, 1e-3, origin=(0.06, 0.06, -5e-3)))
        materials = materials + [LEAD]
        material = np.concatenate([material, np.ones(2, np.int32)])
    model = build_model(mesh.nodes, mesh.elements, material, materials)
    model.tie_hanging_nodes(mesh.ties.slaves, mesh.ties.masters, mesh.ties.weights)
    return model


def _levels(sim):
    state, elem_level, _, _, _, node_level, _ = sim._subcycle
    return state, elem_level, node_level


def _after_first_steps(with_lead=False, block=BLOCK):
    """(model, state, element levels, element stable steps, node levels) of a subcycled block run 2 us, when
    every element has a stable step."""
    model = _model(with_lead=with_lead, block=block)
    sim = Simulation(model, max_energy_error=None, subcycling=True)
    sim.start()
    sim.advance(2e-6)
    state, elem_level, node_level = _levels(sim)
    return model, state, elem_level, sim._subcycle[3], node_level


def _assign(model, state, elem_level, elem_dt, node_level, projectile_nodes, reference):
    """assign_levels on the block's arrays (returns the fraction of the stable step chosen)."""
    return assign_levels(state, elem_level, elem_dt, node_level, model.alive, model.material, model.mat_params,
                         model.conn, model.x, model.node_slot_ptr, model.node_slots, projectile_nodes,
                         model.tie_slaves, model.tie_masters, reference)


def test_levels_follow_the_elements_the_projectile_zone_the_metal_and_the_ties():
    model, state, elem_level, elem_dt, node_level = _after_first_steps(with_lead=True)
    # a "projectile" of four gel nodes near the axis: its zone (SUB_ZONE = 10 mm around their box)
    near_axis = np.flatnonzero(np.linalg.norm(model.x[:, :2], axis=1) < 1e-3)[:4]
    state[SUB_ZONE] = 0.01
    fraction = _assign(model, state, elem_level, elem_dt, node_level, near_axis.astype(np.int64),
                       state[SUB_DT] / model.time_step_safety)
    assert 0.5 <= fraction <= 1.0
    counts = level_counts(elem_level, model.alive, MAX_LEVEL)
    assert counts[0] > 0 and counts[MAX_LEVEL] > 0
    lo, hi = model.x[near_axis].min(axis=0) - 0.01, model.x[near_axis].max(axis=0) + 0.01
    inside = ((model.x >= lo) & (model.x <= hi)).all(axis=1)
    # level k only where the element's own step is at least LEVEL_MARGIN x 2^k x the reference step
    gel = model.material == 0           # (the lead is selective-reduced: level 0, its own time step)
    # (the reference step: the cycle's stable step over the safety factor, times the fraction of it chosen)
    base = fraction * state[SUB_DT] / model.time_step_safety
    ratio = np.where(gel, elem_dt, np.inf) / base
    assert (ratio[elem_level == 2] >= LEVEL_MARGIN * 4 * (1 - 1e-12)).all()
    assert (ratio[elem_level == 1] >= LEVEL_MARGIN * 2 * (1 - 1e-12)).all()
    assert (ratio[(elem_level == 0) & gel & ~inside[model.conn].any(axis=1)] < LEVEL_MARGIN * 2).all()
    # the metal, and everything within 10 mm of the four nodes' box, at level 0
    assert (elem_level[model.material == 1] == 0).all()
    assert inside.any() and (node_level[inside] == 0).all()
    assert (elem_level[inside[model.conn].any(axis=1)] == 0).all()
    # a node never has a coarser level than any of its elements; a tie group has one level
    assert (node_level[model.conn] <= elem_level[:, None]).all()
    s, mm = model.tie_slaves, model.tie_masters
    assert (node_level[s] == node_level[mm[:, 0]]).all() and (node_level[s] == node_level[mm[:, 1]]).all()


def test_a_failing_cell_stays_at_level_0():
    """A cell in its erosion ramp is updated every fine step, whatever its (scaled) stable step: its step
    grows as its force fades (solver/erosion.failing_element_time_step), and a coarse level would hold
    that fading force over several fine steps."""
    model, state, elem_level, elem_dt, node_level = _after_first_steps()
    state[SUB_ZONE] = 0.0                             # no projectile zone: only the steps decide
    args = (model, state, elem_level, elem_dt, node_level, np.zeros(0, np.int64), state[SUB_DT] / model.time_step_safety)
    _assign(*args)
    coarse = np.flatnonzero(elem_level == MAX_LEVEL)[:5]
    assert coarse.size == 5
    model.alive[coarse] = 0.5                         # failing (in place: args holds the same array)
    _assign(*args)
    assert (elem_level[coarse] == 0).all()
    assert (node_level[model.conn[coarse]] == 0).all()
    assert (np.delete(elem_level, coarse) == MAX_LEVEL).any()          # the others keep theirs


def test_the_cycle_takes_a_shorter_step_where_that_lifts_the_cells_a_level():
    """Every cell's own step 3 % short of what level 1 needs at the stable step, one cell setting that
    step: the cycle steps at the largest candidate fraction that puts them all at level 1 (2^(-2/32) =
    0.958; solver/cycle_step.py), and the levels are assigned for that shorter step."""
    model, state, elem_level, elem_dt, node_level = _after_first_steps()
    state[SUB_ZONE] = 0.0
    reference = state[SUB_DT] / model.time_step_safety
    elem_dt[:] = 0.97 * LEVEL_MARGIN * 2.0 * reference
    elem_dt[0] = reference
    fraction = _assign(model, state, elem_level, elem_dt, node_level, np.zeros(0, np.int64), reference)
    assert fraction == pytest.approx(2.0 ** (-2 / 32))
    assert elem_level[0] == 0 and (elem_level[1:] == 1).all()
    # with the stable step itself none of them could have left level 0
    assert (elem_dt[1:] / reference < LEVEL_MARGIN * 2.0).all()


def test_every_call_ends_with_the_nodes_synchronised():
    """A stress-free block in uniform motion: wherever its nodes are stepped 1, 2 or 4 steps at a
    time, after each call every node is at x0 + v t (the coarse nodes land on the cycle's end)."""
    model = _model()
    velocity = np.array([1.0, -2.0, 3.0])
    model.v[:] = velocity
    sim = Simulation(model, max_energy_error=None, subcycling=True)
    sim.start()
    for _ in range(6):
        sim.advance(sim.time + 7 * sim.dt, chunk_steps=3)
        # a node one fine step off would be |v| dt ~ 1e-6 m away; round-off forces give ~1e-13 m
        np.testing.assert_allclose(model.x, model.x0 + velocity * sim.time, rtol=0, atol=1e-3 * 3.7 * sim.dt)
    _, elem_level, _ = _levels(sim)
    assert (level_counts(elem_level, model.alive, MAX_LEVEL) > 0).all()
    assert sim.element_update_ratio < 1.0


def test_a_free_subcycled_block_conserves_momentum_and_moves_like_the_unsubcycled_one():
    runs = {}
    for subcycling in (False, True):
        model = _model(block=WIDE_BLOCK)
        smooth_velocity(model)
        momentum0 = (model.mass[:, None] * model.v).sum(axis=0)
        sim = Simulation(model, max_energy_error=None, subcycling=subcycling)
        sim.advance(2e-4)
        assert np.isfinite(model.x).all() and np.isfinite(model.v).all()
        momentum = (model.mass[:, None] * model.v).sum(axis=0)
        scale = np.abs(model.mass[:, None] * model.v).sum()
        # exact without subcycling; with it a held force's impulse on a fine node and the coarse node's
        # central-difference impulse differ by the change of the step between cycles (subcycle.py)
        np.testing.assert_allclose(momentum, momentum0, atol=(1e-4 if subcycling else 1e-12) * scale)
        assert abs(sim.audit().balance_error) < 1e-3
        s, mm, w = model.tie_slaves, model.tie_masters, model.tie_weights
        on_edge = (1 - w)[:, None] * model.x[mm[:, 0]] + w[:, None] * model.x[mm[:, 1]]
        np.testing.assert_allclose(model.x[s], on_edge, atol=1e-15)
        runs[subcycling] = (sim, model.x - model.x0, model.dev_stress.copy(), model.v.copy())
    (plain, u_plain, s_plain, v_plain), (sub, u_sub, s_sub, _) = runs[False], runs[True]
    assert sub.element_update_ratio < 0.85                # measured 0.775 (643 elements, 180 steps)
    assert sub.time == pytest.approx(plain.time, rel=0.02)
    # the same motion at the same time: the subcycled run stops only at the end of a major cycle, up
    # to 3 fine steps past the plain run's end (204.2 against 200.9 us with the calibrated gel, a
    # 1.7 % gap at its few m/s), so the plain displacements are carried on to its end time with their
    # velocities. Displacements within 1 % of their largest value, stresses within 3 % (measured:
    # 0.16 % with G 0.85 MPa, 0.27 % with the calibrated 2.55 MPa; 0.11 % and 1.3 % on the smaller
    # block; momentum 2.8e-5, balance -5e-5)
    u_plain = u_plain + v_plain * (sub.time - plain.time)
    assert np.abs(u_sub - u_plain).max() < 0.01 * np.abs(u_plain).max()
    assert np.abs(s_sub - s_plain).max() < 0.03 * np.abs(s_plain).max()


def _node_levels_by_numpy(model, elem_level, inside, max_level):
    """Every node at the smallest level of its live elements (max_level where none is live), 0 in the zone."""
    level = np.full(model.n_nodes, max_level, np.int64)
    live = model.alive > 0.0
    for a in range(8):
        np.minimum.at(level, model.conn[live, a], elem_level[live].astype(np.int64))
    level[inside] = 0
    return level


@pytest.mark.parametrize("most_finer", [False, True], ids=["few-finer-elements", "most-elements-finer"])
def test_node_levels_are_the_smallest_of_their_live_elements_either_way_they_are_found(most_finer):
    """assign_levels finds the node levels from the few elements finer than max_level where they are few (the
    7N6 standard) and from every node's element slots otherwise (the preview): both give each node exactly the
    smallest level of its live elements, 0 in the projectile's zone."""
    model, state, elem_level, elem_dt, node_level = _after_first_steps()
    near_axis = np.flatnonzero(np.linalg.norm(model.x[:, :2], axis=1) < 1e-3)[:4].astype(np.int64)
    state[SUB_ZONE] = 0.004
    reference = state[SUB_DT] / model.time_step_safety
    if most_finer:
        # every cell's own step 3x the reference step: level 1 at the stable step, which the cycle must keep
        elem_dt[:] = LEVEL_MARGIN * 3.0 * reference
        state[SUB_MIN_STEP_FRACTION] = 1.0
    else:
        elem_dt[:] = LEVEL_MARGIN * 8.0 * reference       # every cell outside the zone at MAX_LEVEL
    model.alive[::37] = 0.0                           # some eroded cells, which the nodes ignore
    _assign(model, state, elem_level, elem_dt, node_level, near_axis, reference)
    live = model.alive > 0.0
    finer = int(((elem_level < MAX_LEVEL) & live).sum())
    assert (2 * finer >= model.n_nodes) == most_finer          # the branch this parameter is meant to take
    lo, hi = model.x[near_axis].min(axis=0) - 0.004, model.x[near_axis].max(axis=0) + 0.004
    inside = ((model.x >= lo) & (model.x <= hi)).all(axis=1)
    expected = _node_levels_by_numpy(model, elem_level, inside, MAX_LEVEL)
    tied = np.zeros(model.n_nodes, bool)
    tied[model.tie_slaves] = True
    tied[model.tie_masters.ravel()] = True
    assert inside.any() and (~tied).sum() > 0.5 * model.n_nodes
    np.testing.assert_array_equal(node_level[~tied], expected[~tied])
    # (a tie group takes the smallest level of its members: never coarser than any of them alone)
    assert (node_level[tied] <= expected[tied]).all()


def test_a_substep_updating_few_cells_spreads_its_chunks_over_the_threads():
    """substep_stride: the spread order where the levels an element pass updates hold fewer than half of the
    live cells counted at the cycle's start (the 7N6 standard's phase 2: 42 870 of 372 783), else the plain one."""
    standard = np.array([37253.0, 5629.0, 329913.0])      # its element counts at 0.15 ms
    preview = np.array([4507.0, 32990.0, 10.0])            # the preview's (session 32)
    h = spread_stride(739)
    assert h != 1
    assert [substep_stride(739, standard, phase) for phase in range(4)] == [1, h, h, h]
    assert [substep_stride(739, preview, phase) for phase in range(4)] == [1, h, 1, h]


def test_the_element_pass_gives_the_same_result_in_either_chunk_order():
    """The element pass of a substep that updates few cells visits its chunks in the spread order; every
    chunk's results are stored by chunk (the step and the erosions reduced in chunk order by the time loop),
    so the outcome is the plain order's to the bit."""
    model, state, elem_level, elem_dt, node_level = _after_first_steps(block=LONG_BLOCK)
    near_axis = np.flatnonzero(np.linalg.norm(model.x[:, :2], axis=1) < 1e-3)[:4].astype(np.int64)
    state[SUB_ZONE] = 0.004
    reference = state[SUB_DT] / model.time_step_safety
    elem_dt[:] = LEVEL_MARGIN * 8.0 * reference            # every cell outside the zone at MAX_LEVEL
    _assign(model, state, elem_level, elem_dt, node_level, near_axis, reference)
    counts = level_counts(elem_level, model.alive, MAX_LEVEL)
    state[SUB_ELEMENT_COUNTS:SUB_ELEMENT_COUNTS + MAX_LEVEL + 1] = counts
    n_chunks = -(-model.n_elements // ELEMENT_CHUNK)
    phase = 2                                  # the elements of levels 0 and 1 updated
    assert substep_stride(n_chunks, counts.astype(np.float64), phase) != 1
    assert substep_stride(n_chunks, np.array([1.0, 0.0, 0.0]), phase) == 1     # the counts of the plain run
    model.v[:, 2] += 1.0e-3 * np.sin(300.0 * model.x[:, 2])     # some strain for the pass to take
    outcomes = []
    for order in ("spread", "plain"):
        m = copy.deepcopy(model)
        sub = tuple(a.copy() for a in (state, elem_level, np.zeros(m.n_elements), elem_dt,
                                       np.repeat(m.x[None], MAX_LEVEL, axis=0), node_level, np.full(m.n_nodes, 1e-8)))
        if order == "plain":                   # counts that make every level count as updated
            sub[0][SUB_ELEMENT_COUNTS:SUB_ELEMENT_COUNTS + MAX_LEVEL + 1] = (1.0, 0.0, 0.0)
        chunk_dt, chunk_element, chunk_died = np.zeros(n_chunks), np.zeros(n_chunks, np.int64), np.zeros(n_chunks, np.int64)
        element_pass(m.x, m.v, m.conn, m.material, m.mat_params, m.vol0, m.length0, m.vol, m.dev_stress, m.pressure,
                     m.plastic_strain, m.energy, m.temperature, m.alive, m.bulk_visc_energy, m.hourglass_energy,
                     m.element_forces, m.hourglass_previous, m.bulk_visc_previous, 1e-8, m.hourglass_coef,
                     m.q_quadratic, m.q_linear, chunk_dt, chunk_element, chunk_died, m.integration_point_arrays(),
                     sub, phase, 2e-8)
        outcomes.append((m.dev_stress, m.pressure, m.plastic_strain, m.energy, m.vol, m.alive, m.element_forces,
                         m.hourglass_previous, m.bulk_visc_previous, sub[2], sub[3], chunk_dt, chunk_element,
                         chunk_died))
    updated = (elem_level <= 1) & (model.alive > 0)
    assert 0 < updated.sum() < 0.5 * model.n_elements
    assert np.abs(outcomes[0][0][updated]).max() > 0.0      # the updated cells took a stress
    for spread, plain in zip(*outcomes):
        np.testing.assert_array_equal(spread, plain)
