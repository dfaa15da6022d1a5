"""A projectile that breaks up: its heaviest piece is the remnant whose depth, speed and exit the
headline gives; the pieces that broke away are fragments, listed beside it (solver/analysis/fragments.py,
solver/case_recorder.py). Before, every live element counted as the bullet: in the full 7N6 at 1500 m/s
hard case a piece 625 mm past the back face of a 300 mm block made the headline's depth 925 mm."""
import numpy as np
import pytest

from solver.analysis.fragments import element_pieces, remnant_and_fragments
from solver.builder import build_case
from solver.case_recorder import CaseRecorder
from solver.scene import parse_scene


def _bar(n):
    """n unit hexes in a row along x, sharing faces: nodes (4 (n + 1)), connectivity (n, 8)."""
    conn = [[4 * i + k for k in (0, 1, 2, 3)] + [4 * (i + 1) + k for k in (0, 1, 2, 3)] for i in range(n)]
    return np.array(conn)


def test_elements_sharing_nodes_are_one_piece_and_a_gap_makes_two():
    conn = _bar(10)
    assert (element_pieces(conn, np.arange(10)) == 0).all()
    labels = element_pieces(conn, np.array([0, 1, 2, 5, 6, 7, 8, 9]))       # elements 3 and 4 gone
    assert list(labels) == [0, 0, 0, 1, 1, 1, 1, 1]
    # a chain joined only at its far end (the labels must travel the whole chain)
    assert len(set(element_pieces(conn, np.arange(10)[::-1]))) == 1
    assert len(element_pieces(conn, np.zeros(0, dtype=int))) == 0


def test_the_heaviest_piece_is_the_remnant_and_the_rest_are_fragments_heaviest_first():
    conn = _bar(10)
    live = np.array([0, 1, 3, 4, 5, 6, 8, 9])          # pieces {0,1}, {3..6}, {8,9}
    mass = np.array([1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 5.0, 0.1])
    remnant, fragments = remnant_and_fragments(conn, live, mass)
    assert list(remnant) == [8, 9]                      # 5.1 kg, against 4 and 2
    assert [list(f) for f in fragments] == [[3, 4, 5, 6], [0, 1]]


def _ball_with_its_nose_cut_off(tmp_path):
    """A deformable BB in a small block whose nose cap is cut off by eroding a slab across the ball a third of
    the way from its nose; returns the case, its recorder and the nose cap's and the tail's elements."""
    scene = parse_scene({"projectile": "bb-4.5", "impact_velocity_m_s": 180.0, "preset": "preview",
                         "block": {"length_mm": 20, "width_mm": 30, "height_mm": 30},
                         "effects": {"rigid_projectile": False, "model_extent": "full"},
                         "outputs": {"vtkhdf": False, "vtp": False, "plots": False}})
    case = build_case(scene)
    recorder = CaseRecorder(case, tmp_path, 1e-5)
    elements = case.projectile_element_ids
    z = case.model.x0[case.model.conn[elements], 2].mean(axis=1)
    cut = z.max() - 0.33 * (z.max() - z.min())
    slab = np.abs(z - cut) < 0.12 * (z.max() - z.min())
    case.model.alive[elements[slab]] = 0.0
    return case, recorder, elements[~slab & (z > cut)], elements[~slab & (z < cut)]


def test_a_fragment_past_the_back_face_is_neither_the_bullets_depth_nor_its_exit(tmp_path):
    case, recorder, nose, tail = _ball_with_its_nose_cut_off(tmp_path)
    m = case.model
    assert len(nose) and len(tail)
    # the nose cap flies 625 mm past the back face, the tail stays near the front face
    nose_nodes = np.unique(m.conn[nose])
    m.x[nose_nodes, 2] += case.block_length + 0.625
    m.v[nose_nodes] = [0.0, 0.0, 150.0]
    tail_nodes = np.unique(m.conn[tail])
    m.v[tail_nodes] = [0.0, 0.0, 20.0]

    nodes, _ = recorder._live_projectile()
    assert set(nodes) == set(tail_nodes)
    assert m.x[nodes, 2].max() < case.block_length       # the depth the histories record is the tail's
    com, vel, _, _ = recorder._projectile_state()
    assert vel[2] == pytest.approx(20.0)
    # the kinetic energy counts both pieces: what the fragment carries out is not left in the gel
    held = np.unique(m.conn[np.concatenate([nose, tail])])
    assert recorder._kinetic_energy() == pytest.approx(0.5 * float((m.mass[held] * (m.v[held] ** 2).sum(axis=1)).sum()))
    listing = recorder._fragments_headline()
    assert listing["fragment_count"] == 1
    mass_g = float((m.vol0[nose] * m.mat_params[m.material[nose], 0]).sum()) * 1e3
    assert listing["fragments"][0]["mass_g"] == pytest.approx(mass_g, rel=1e-3)
    assert listing["fragments"][0]["exited"] is True
    assert listing["fragments"][0]["exit_face"] == "back"
    assert listing["fragments"][0]["speed_m_s"] == pytest.approx(150.0)
    assert listing["fragments"][0]["depth_mm"] == pytest.approx(case.block_length * 1e3)
    assert listing["fragment_mass_fraction"] == pytest.approx(mass_g * 1e-3 / case.projectile.info.mass, rel=1e-3)


@pytest.mark.parametrize("where, exited, face", [("side", True, "side"), ("inside", False, None)])
def test_a_fragment_that_leaves_through_a_side_face_has_exited_like_the_remnant(tmp_path, where, exited, face):
    """The fragment's exit is the remnant's test (CaseRecorder._outside): past the back face or outside a
    side face. Until session 26 only the back face counted, so a piece thrown out of a side face was listed
    as still in the block while a remnant leaving the same way had exited."""
    case, recorder, nose, _tail = _ball_with_its_nose_cut_off(tmp_path)
    m = case.model
    nose_nodes = np.unique(m.conn[nose])
    # the nose cap half way down the block, either 10 mm beyond the +x side face or 5 mm inside it
    m.x[nose_nodes, 2] += 0.5 * case.block_length
    beyond = recorder.block_hi[0] + (0.010 if where == "side" else -0.005)
    m.x[nose_nodes, 0] += beyond - m.x[nose_nodes, 0].min() if where == "side" else beyond - m.x[nose_nodes, 0].max()
    assert m.x[nose_nodes, 2].max() < case.block_length         # never past the back face
    fragment = recorder._fragments_headline()["fragments"][0]
    assert fragment["exited"] is exited
    assert fragment["exit_face"] == face
