"""Stressed-zone diameters on synthetic von Mises fields with a known radius above the threshold."""
import numpy as np
import pytest

from solver.analysis.stressed_zone import (DEFAULT_THRESHOLD_PA, GELATIN_YIELD_STRESS_PA, ratio_at_time,
                                           stressed_zone, stressed_zone_history)
from synthetic_mesh import block_mesh, centroids

H = 1e-3
LENGTH = 0.06


def quarter_model():
    return block_mesh((0, 0.03), (0, 0.03), (0, LENGTH), (30, 30, round(LENGTH / H)))


def field(nodes, elements, radius_of_z):
    """von Mises 2x threshold where r < radius(z), 0.5x threshold elsewhere."""
    c = centroids(nodes, elements)
    inside = np.hypot(c[:, 0], c[:, 1]) < radius_of_z(c[:, 2])
    return np.where(inside, 2.0, 0.5) * DEFAULT_THRESHOLD_PA


def test_default_threshold_is_tied_to_gelatin_yield():
    assert GELATIN_YIELD_STRESS_PA == 0.22e6
    assert 0.8 * GELATIN_YIELD_STRESS_PA <= DEFAULT_THRESHOLD_PA < GELATIN_YIELD_STRESS_PA


def test_cylinder_of_known_radius_gives_its_diameter():
    nodes, elements = quarter_model()
    vm = field(nodes, elements, lambda z: np.full_like(z, 12e-3))
    zone = stressed_zone(nodes, elements, vm, np.ones(len(elements), bool), z_section=LENGTH / 2)
    assert zone.max_diameter == pytest.approx(24e-3, abs=H)
    assert zone.section_diameter == pytest.approx(24e-3, abs=H)


def smooth_field(nodes, elements, radius_of_z):
    """von Mises = threshold x radius(z) / r: the zone's edge is exactly the surface r = radius(z)."""
    c = centroids(nodes, elements)
    r = np.maximum(np.hypot(c[:, 0], c[:, 1]), 1e-4)
    return DEFAULT_THRESHOLD_PA * radius_of_z(c[:, 2]) / r


def test_cone_max_and_mid_section_and_depth_range():
    """Zone radius 5 mm + 0.25 z: widest at the back, 2 x 12.5 mm at mid-depth."""
    nodes, elements = quarter_model()
    vm = smooth_field(nodes, elements, lambda z: 5e-3 + 0.25 * z)
    live = np.ones(len(elements), bool)
    zone = stressed_zone(nodes, elements, vm, live, z_section=LENGTH / 2)
    assert zone.max_diameter == pytest.approx(2 * (5e-3 + 0.25 * LENGTH), abs=H)
    assert zone.depth_of_max == pytest.approx(LENGTH, abs=2 * H)
    assert zone.section_diameter == pytest.approx(2 * (5e-3 + 0.25 * LENGTH / 2), abs=H)
    inside = stressed_zone(nodes, elements, vm, live, z_section=LENGTH / 2, z_range=(0.0, 0.04))
    assert inside.max_diameter == pytest.approx(2 * (5e-3 + 0.25 * 0.04), abs=H)


def test_dead_and_bullet_elements_and_below_threshold_are_ignored():
    nodes, elements = quarter_model()
    c = centroids(nodes, elements)
    vm = field(nodes, elements, lambda z: np.full_like(z, 12e-3))
    live_gelatin = np.hypot(c[:, 0], c[:, 1]) < 6e-3   # only the inner part is live gelatin
    zone = stressed_zone(nodes, elements, vm, live_gelatin, z_section=LENGTH / 2)
    assert zone.max_diameter == pytest.approx(12e-3, abs=H)
    quiet = stressed_zone(nodes, elements, np.full(len(elements), 0.1e6), np.ones(len(elements), bool), 0.03)
    assert quiet.max_diameter == 0.0 and quiet.section_diameter == 0.0 and quiet.stressed_elements == 0


def test_history_uses_current_positions_and_ratio_at_time():
    nodes, elements = quarter_model()
    vm = smooth_field(nodes, elements, lambda z: np.full_like(z, 10e-3))
    alive = np.ones(len(elements), bool)
    grow = nodes * np.array([0.5, 0.5, 0.0])          # material moved outward: x, y scaled by 1.5
    history = stressed_zone_history([0.0, 1e-4], [(np.zeros_like(nodes), vm, alive), (grow, vm, alive)],
                                    nodes, elements, np.ones(len(elements), bool), LENGTH)
    assert history.z_section == LENGTH / 2
    np.testing.assert_allclose(history.max_diameter, [20e-3, 30e-3], atol=1.5 * H)
    np.testing.assert_allclose(history.section_diameter, history.max_diameter)
    assert ratio_at_time([0, 1], [1.25, 2.5], [0, 1], [1.0, 2.0], 0.5) == pytest.approx(1.25)


@pytest.mark.parametrize("radius", [9.3e-3, 9.55e-3, 9.8e-3, 10.05e-3, 12.7e-3])
def test_smooth_field_gives_its_iso_radius_to_a_fraction_of_an_element(radius):
    """von Mises = threshold x radius / r (a cavity-expansion-like decay): the zone's edge is the
    circle r = radius wherever it lies between the grid lines; the old centroid measure moved in
    steps of one element (1 mm here), the iso-surface must follow within 0.25 element."""
    nodes, elements = quarter_model()
    vm = smooth_field(nodes, elements, lambda z: np.full_like(z, radius))
    zone = stressed_zone(nodes, elements, vm, np.ones(len(elements), bool), z_section=LENGTH / 2)
    assert zone.max_diameter == pytest.approx(2 * radius, abs=0.5 * H)
    assert zone.section_diameter == pytest.approx(2 * radius, abs=0.5 * H)


def test_zone_edge_moves_continuously_with_the_field():
    # a 0.25-element change of the zone's radius moves the measured diameter by about twice that, in
    # the right direction (no one-ring steps)
    nodes, elements = quarter_model()
    live = np.ones(len(elements), bool)
    diameters = [stressed_zone(nodes, elements, smooth_field(nodes, elements, lambda z: np.full_like(z, radius)),
                               live, LENGTH / 2).max_diameter
                 for radius in (10.0e-3, 10.25e-3, 10.5e-3, 10.75e-3, 11.0e-3)]
    steps = np.diff(diameters)
    assert (steps > 0.2 * H).all() and (steps < 0.8 * H).all(), steps
