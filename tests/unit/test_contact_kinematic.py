"""The kinematic contact against a rigid projectile (solver/contact/kinematic.py) and the corner
inversion criterion it applies to the gel by the projectile (solver/erosion.py).

A rigid 4.5 mm steel BB at the calibration speed hits a small gel block (preview, quarter model)
for 15 us, stepping one cycle at a time: the contact must conserve momentum along the shot line
(the symmetry planes take only x and y reactions), never give energy (the plastic impact takes
kinetic energy; the booked contact energy stays >= 0), and keep the ball's nodes out of live gel
(the issue's gate, 0.2 of the element size)."""
import numpy as np
import pytest

from solver.analysis.penetration import deepest_inside
from solver.builder import build_case
from solver.erosion import corner_inverted
from solver.mesh.block import box
from solver.scene import parse_scene
from solver.simulation import Simulation


def test_corner_inversion_is_seen_where_the_centroid_volume_is_not():
    mesh = box(1, 1, 1, 1e-3, 1e-3, 1e-3)
    x = mesh.nodes.copy()
    conn = mesh.elements
    assert not corner_inverted(x, conn, 0)
    # a bottom corner pushed up through the top face: the element's volume stays positive
    x[conn[0, 0], 2] += 1.2e-3
    corners = x[conn[0]]
    assert corners[:, 2].mean() > 0
    assert corner_inverted(x, conn, 0)


def small_bb_case():
    """The rigid steel BB at the calibration speed before a 20 mm gel cube (preview, quarter model)."""
    scene = parse_scene({"projectile": "bb-4.5", "impact_velocity_m_s": 179.8, "preset": "preview",
                         "block": {"length_mm": 20, "width_mm": 20, "height_mm": 20}, "end_time_ms": 0.015,
                         "outputs": {"vtkhdf": False, "vtp": False, "plots": False}})
    case = build_case(scene)
    assert case.rigid is not None, "the BB at 179.8 m/s is planned rigid"
    return case


@pytest.fixture(scope="module")
def bb_run():
    case = small_bb_case()
    m = case.model
    sim = Simulation(m, contact=case.contact, rigid=case.rigid)
    sim.start()
    p0 = float((m.mass * m.v[:, 2]).sum())
    worst, contact_energy = 0.0, []
    where = np.zeros(2, np.int64)
    while sim.time < 15e-6:
        sim.advance(sim.time + 1e-15, chunk_steps=1, max_steps=1)
        worst = max(worst, deepest_inside(m.x, m.conn, m.vol, m.alive, case.gel_element_ids,
                                          case.contact.projectile_nodes, where))
        contact_energy.append(sim.audit().contact)
    return {"sim": sim, "model": m, "p0": p0, "worst": worst, "contact_energy": np.array(contact_energy)}


def test_the_contact_conserves_momentum_along_the_shot_line(bb_run):
    m = bb_run["model"]
    p1 = float((m.mass * m.v[:, 2]).sum())
    assert abs(m.v[:, 2]).max() > 0
    assert p1 == pytest.approx(bb_run["p0"], rel=1e-9)


def test_the_contact_takes_energy_and_never_gives_it(bb_run):
    e = bb_run["contact_energy"]
    assert e[-1] > 0.0
    assert e.min() > -1e-9 * abs(bb_run["sim"].initial_energy)
    assert abs(bb_run["sim"].audit().balance_error) < 0.02


def test_the_ball_stays_out_of_live_gel(bb_run):
    assert bb_run["worst"] < 0.2


def test_the_candidate_list_of_faces_finds_what_a_scan_of_every_step_finds():
    """The contact keeps a list of the target faces and nodes near the projectile and rebuilds it
    only when the motion since its build could have brought an unlisted face or node into reach
    (solver/contact/step.py). With no slack it is rebuilt every step, which is the direct scan
    of the static grids it replaced; the two runs must be the same to the last bit."""
    import dataclasses
    scene = parse_scene({"projectile": "7n6", "impact_velocity_m_s": 918.0, "yaw_deg": 0, "spin": False,
                         "preset": "preview", "block": {"length_mm": 40, "width_mm": 20, "height_mm": 20},
                         "end_time_ms": 0.04, "outputs": {"vtkhdf": False, "vtp": False, "plots": False}})
    runs = {}
    for slack in (0.0, 1.0):
        case = build_case(scene)
        contact = dataclasses.replace(case.contact, search_slack_radii=slack)
        sim = Simulation(case.model, contact=contact, rigid=case.rigid)
        sim.advance(40e-6)
        runs[slack] = (sim, case.model)
    (scan, scan_model), (listed, listed_model) = runs[0.0], runs[1.0]
    assert scan.steps == listed.steps > 50
    assert scan.contact_search_builds == scan.steps
    assert 1 <= listed.contact_search_builds < scan.steps / 3
    assert np.array_equal(scan_model.x, listed_model.x)
    assert np.array_equal(scan_model.v, listed_model.v)
    assert np.array_equal(scan_model.alive, listed_model.alive)
    assert listed_model.v[case.contact.projectile_nodes, 2].max() < 917.0   # the bullet was slowed: contact acted


def _held_pair_against_a_target_pair():
    """A rigid projectile node P held 0.2 mm behind a gel face F0 (its offset carries the whole depth:
    it came in while F0 was off) and a gel node of F0, node 0, driven 0.1 mm into a rigid projectile
    face F1 this step: the target pair lifts node 0 towards P's side, which deepens P behind F0.
    The two constraints can only both hold if F0's other nodes are thrown away from P (solver/
    contact/kinematic.py, HELD_DEPTH_SHARE). Returns (forces on the nodes, pair rows)."""
    from solver.contact.kinematic import solve_pairs
    from solver.contact.pairs import N_PAIR_COLUMNS, new_contact_state
    mm = 1e-3
    x = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],                # F0, gel, outward +z
                  [0.5, 0.5, -0.2],                                          # P, rigid, behind F0
                  [-0.5, -0.5, 0.1], [0.5, -0.5, 0.1], [0.5, 0.5, 0.1], [-0.5, 0.5, 0.1]]) * mm   # F1, rigid
    xp = x.copy()
    xp[0, 2] -= 0.1 * mm                          # node 0's free motion over the step: into F1
    n = x.shape[0]
    mass = np.full(n, 1e-6)
    constrained = np.zeros(n, np.uint8)
    constrained[4:] = 8                           # rigid-body nodes
    face_nodes = np.zeros((2, 12), np.int32)
    face_nodes[0, :4] = (0, 1, 2, 3)
    face_nodes[1, :4] = (5, 6, 7, 8)
    pairs = np.zeros((2, N_PAIR_COLUMNS))
    # P against F0 at its centre: depth on the predicted positions (F0's centre moved 0.025 mm down)
    pairs[0, :12] = (4, 0, 0.25, 0.25, 0.25, 0.25, 0.175 * mm, 0, 0, 1, 1e-6, 1 * mm)
    # node 0 against F1 at a corner's centre: 0.2 mm deep on the predicted positions, 0.1 of it this step
    pairs[1, :12] = (0, 1, 0.25, 0.25, 0.25, 0.25, 0.2 * mm, 0, 0, 1, 1e-6, 1 * mm)
    state = new_contact_state(n, 1.0, 4)
    f_ext = np.zeros((n, 3))
    dt = 1e-7
    solve_pairs(x, xp, np.zeros((n, 3)), mass, constrained, face_nodes, pairs, 2, 1, 0.0, dt, dt, state,
                np.zeros((n, 3)), f_ext, np.zeros(n, np.int64), 0, np.zeros(n, np.uint8), np.zeros(4))
    return f_ext, pairs, mass, dt


def test_a_projectile_node_inside_an_element_does_not_throw_its_face_off():
    """Hard case oblique_45 (full): such held pairs, pushed against by the target pairs on the nodes
    they share, did +1890 J of work over 180 steps and the contact created a quarter of the initial
    energy. The held pair's force is capped at what it alone needs (the release over the step), so
    the target pair gets its way and F0's other nodes take next to nothing."""
    f_ext, pairs, mass, dt = _held_pair_against_a_target_pair()
    held_force, target_force = pairs[0, 14], pairs[1, 14]
    # alone, the held pair would move F0's centre by the release of 1 m/s over the step
    alone = 1.0 * dt / pairs[0, 12]
    assert 0.0 <= held_force <= alone * (1 + 1e-12)
    # the target pair undoes node 0's approach of 0.1 mm (F = m d / dt^2, here 1e4 N) ...
    assert target_force == pytest.approx(1e-6 * 0.1e-3 / dt ** 2, rel=0.02)
    # ... and F0's other nodes, pushed by the held pair only, pick up its release speed (1 m/s) and no
    # more: without the cap the two constraints hold together only with the held pair at 1.34e4 N,
    # which throws them off at 335 m/s (F0 >= F1 + 40 N, F1 = 10 010 N + F0 / 4)
    speed_gained = np.abs(f_ext[1:4, 2]) * dt / mass[1:4]
    assert speed_gained.max() <= 1.0 + 1e-9


def test_the_list_rebuild_takes_what_a_serial_scan_of_the_grid_takes_in_its_order():
    """The candidate list's rebuild tests the grid's faces and nodes over the threads and lists them in one
    thread in the grid's order (solver/contact/step.py _listed_in_grid_order): the same entries, in the same
    order, as a plain scan of the grid cell by cell, for faces (eroded ones left out) and nodes alike."""
    from solver.contact.grid import cell_range
    from solver.contact.step import _listed_in_grid_order
    scene = parse_scene({"projectile": "7n6", "impact_velocity_m_s": 918.0, "yaw_deg": 0, "spin": False,
                         "preset": "preview", "block": {"length_mm": 40, "width_mm": 20, "height_mm": 20},
                         "end_time_ms": 0.04, "outputs": {"vtkhdf": False, "vtp": False, "plots": False}})
    case = build_case(scene)
    sim = Simulation(case.model, contact=case.contact, rigid=case.rigid)
    sim.advance(10e-6)
    m = case.model
    arrays = sim._contact_args[0]
    face_nodes, face_owner, face_other = arrays[0], arrays[1], arrays[2]
    face_grid, node_grid = arrays[3:8], arrays[8:13]
    alive = m.alive.copy()
    alive[::7] = 0.0                                  # some eroded cells: faces eroded on both sides drop out
    x = m.x

    def serial(grid, wide_lo, wide_hi, lo, hi, of_faces):
        origin, cell, dims, ptr, ids = grid
        i0, i1, j0, j1, k0, k1 = cell_range(wide_lo, wide_hi, origin, cell, dims)
        taken = []
        for a in range(i0, i1 + 1):
            for b in range(j0, j1 + 1):
                for c in range(k0, k1 + 1):
                    flat = (a * dims[1] + b) * dims[2] + c
                    for item in ids[ptr[flat]:ptr[flat + 1]]:
                        if of_faces:
                            other = face_other[item]
                            if alive[face_owner[item]] <= 0.0 and (other < 0 or alive[other] <= 0.0):
                                continue
                            corners = x[face_nodes[item, :4]]
                            if (corners.max(axis=0) < lo).any() or (corners.min(axis=0) > hi).any():
                                continue
                        elif (x[item] < lo).any() or (x[item] > hi).any():
                            continue
                        taken.append(item)
        return np.array(taken, np.int64)

    tip = x[case.contact.projectile_nodes]
    boxes = [(tip.min(axis=0) - 0.01, tip.max(axis=0) + 0.01, tip.min(axis=0) - 0.002, tip.max(axis=0) + 0.002),
             (x.min(axis=0) - 1.0, x.max(axis=0) + 1.0, x.min(axis=0), x.max(axis=0)),                # everything
             (x.max(axis=0) + 1.0, x.max(axis=0) + 2.0, x.max(axis=0) + 1.0, x.max(axis=0) + 2.0)]    # nothing
    counts = []
    for wide_lo, wide_hi, lo, hi in boxes:
        for grid, of_faces in ((face_grid, True), (node_grid, False)):
            expected = serial(grid, wide_lo, wide_hi, lo, hi, of_faces)
            out = np.full(len(grid[4]) + 1, -1, np.int64)
            count = _listed_in_grid_order(x, alive, face_nodes, face_owner, face_other, *grid, wide_lo, wide_hi,
                                          lo, hi, of_faces, out)
            np.testing.assert_array_equal(out[:count], expected)
            counts.append(count)
    assert counts[0] > 0 and counts[1] > 0 and counts[2] > counts[0] and counts[4] == counts[5] == 0
