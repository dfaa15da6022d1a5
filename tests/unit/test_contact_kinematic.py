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


@pytest.fixture(scope="module")
def bb_run():
    scene = parse_scene({"projectile": "bb-4.5", "impact_velocity_m_s": 179.8, "preset": "preview",
                         "block": {"length_mm": 20, "width_mm": 20, "height_mm": 20}, "end_time_ms": 0.015,
                         "outputs": {"vtkhdf": False, "vtp": False, "plots": False}})
    case = build_case(scene)
    assert case.rigid is not None, "the BB at 179.8 m/s is planned rigid"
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
    """The contact keeps a list of the target faces near the projectile and rebuilds it only when
    the motion since its build could have brought an unlisted face into reach
    (solver/contact/step.py). With no slack it is rebuilt every step, which is the direct scan
    of the static grid it replaced; the two runs must be the same to the last bit."""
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
