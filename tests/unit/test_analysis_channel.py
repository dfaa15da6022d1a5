"""Permanent channel and temporary cavity on synthetic meshes with a known channel radius."""
import numpy as np
import pytest

from solver.analysis.channel import cavity_opening, permanent_channel, temporary_cavity
from solver.analysis.geometry import depth_bins, detect_symmetry
from solver.model import element_geometry
from synthetic_mesh import block_mesh, centroids

H = 1e-3            # element size, m
HALF_WIDTH = 0.02
LENGTH = 0.04
MODELS = {
    "full": ((-HALF_WIDTH, HALF_WIDTH), (-HALF_WIDTH, HALF_WIDTH)),
    "half": ((-HALF_WIDTH, HALF_WIDTH), (0.0, HALF_WIDTH)),
    "quarter": ((0.0, HALF_WIDTH), (0.0, HALF_WIDTH)),
}


def model(symmetry):
    xr, yr = MODELS[symmetry]
    shape = (round((xr[1] - xr[0]) / H), round((yr[1] - yr[0]) / H), round(LENGTH / H))
    return block_mesh(xr, yr, (0.0, LENGTH), shape)


def test_geometry_helpers():
    nodes, elements = model("quarter")
    assert detect_symmetry(nodes) == "quarter"
    assert detect_symmetry(model("half")[0]) == "half" and detect_symmetry(model("full")[0]) == "full"
    np.testing.assert_allclose(element_geometry(nodes, elements)[0], H**3)
    np.testing.assert_allclose(depth_bins(0.25, 0.1), [0, 0.1, 0.2, 0.25])


@pytest.mark.parametrize("symmetry", ["full", "half", "quarter"])
def test_permanent_channel_radius_of_a_cone(symmetry):
    """Eroded where r < R(z) = 3 mm + 0.2 z: equivalent radius recovers R(z) within one element size."""
    nodes, elements = model(symmetry)
    c = centroids(nodes, elements)
    radius = 3e-3 + 0.2 * c[:, 2]
    alive = np.hypot(c[:, 0], c[:, 1]) >= radius
    is_gelatin = np.ones(len(elements), bool)
    z_edges = depth_bins(LENGTH, 4 * H)
    profile = permanent_channel(nodes, elements, alive, is_gelatin, z_edges)
    expected = 3e-3 + 0.2 * profile.depth
    np.testing.assert_allclose(profile.equivalent_radius, expected, atol=0.5 * H)
    assert np.all(profile.max_radius <= expected + H) and np.all(profile.max_radius >= expected - H)


def test_no_erosion_no_channel_and_bullet_elements_do_not_count():
    nodes, elements = model("half")
    c = centroids(nodes, elements)
    not_gelatin = np.hypot(c[:, 0], c[:, 1]) < 3e-3    # "bullet" elements, dead or alive, are not channel
    profile = permanent_channel(nodes, elements, alive=~not_gelatin, is_gelatin=~not_gelatin,
                                z_edges=depth_bins(LENGTH, 5 * H))
    np.testing.assert_array_equal(profile.equivalent_radius, 0.0)
    np.testing.assert_array_equal(profile.max_radius, 0.0)


def expand_radially(nodes, extra):
    """Incompressible-like cavity expansion: a node at radius r moves to sqrt(r^2 + extra^2)."""
    r = np.hypot(nodes[:, 0], nodes[:, 1])
    scale = np.where(r > 0, np.sqrt(r**2 + extra**2) / np.where(r > 0, r, 1), 1.0)
    moved = nodes.copy()
    moved[:, :2] *= scale[:, None]
    return moved - nodes


@pytest.mark.parametrize("symmetry", ["full", "quarter"])
def test_temporary_cavity_opening_of_a_known_expansion(symmetry):
    nodes, elements = model(symmetry)
    c = centroids(nodes, elements)
    r0, extra = 4e-3, 6e-3
    alive = np.hypot(c[:, 0], c[:, 1]) >= r0
    gelatin = np.ones(len(elements), bool)
    z_edges = depth_bins(LENGTH, 5 * H)
    displacement = expand_radially(nodes, extra)
    history = temporary_cavity([0.0, 1e-4], [(np.zeros_like(nodes), np.ones(len(elements), bool)),
                                              (displacement, alive)],
                               nodes, elements, gelatin, z_edges)
    np.testing.assert_array_equal(history.max_opening[0], 0.0)       # intact block: closed
    expected = np.hypot(r0, extra)
    np.testing.assert_allclose(history.max_opening[1], expected, atol=H)
    np.testing.assert_allclose(history.mean_opening[1], expected, atol=H)
    np.testing.assert_allclose(history.max_over_time, history.max_opening[1])


def test_cavity_max_opening_follows_the_widest_direction_and_ignores_the_bullet():
    nodes, elements = model("full")
    c = centroids(nodes, elements)
    r0 = 3e-3
    inside = np.hypot(c[:, 0], c[:, 1]) < r0
    is_gelatin = ~inside | (c[:, 2] > 0.02)        # a "bullet" fills the hole for z < 20 mm
    alive = ~inside | ~is_gelatin                  # gelatin inside eroded, bullet alive
    current = nodes.copy()
    current[:, 0] *= 2.0                           # stretched along x: ellipse with semi-axes 2 r0, r0
    z_edges = depth_bins(LENGTH, 5 * H)
    max_opening, mean_opening = cavity_opening(current, elements, alive, is_gelatin, z_edges, "full",
                                               n_sectors=16, axis_tol=0.25 * H)
    np.testing.assert_allclose(max_opening, 2 * r0, atol=2 * H)    # 2 x stretched element size
    assert np.all(mean_opening < max_opening - 0.5 * H) and np.all(mean_opening > r0 - H)
