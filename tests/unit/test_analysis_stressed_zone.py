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


def test_cone_max_and_mid_section_and_depth_range():
    """Zone radius 5 mm + 0.25 z: widest at the back, 2 x 12.5 mm at mid-depth."""
    nodes, elements = quarter_model()
    vm = field(nodes, elements, lambda z: 5e-3 + 0.25 * z)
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
    vm = field(nodes, elements, lambda z: np.full_like(z, 10e-3))
    alive = np.ones(len(elements), bool)
    grow = nodes * np.array([0.5, 0.5, 0.0])          # material moved outward: x, y scaled by 1.5
    history = stressed_zone_history([0.0, 1e-4], [(np.zeros_like(nodes), vm, alive), (grow, vm, alive)],
                                    nodes, elements, np.ones(len(elements), bool), LENGTH)
    assert history.z_section == LENGTH / 2
    np.testing.assert_allclose(history.max_diameter, [20e-3, 30e-3], atol=1.5 * H)
    np.testing.assert_allclose(history.section_diameter, history.max_diameter)
    assert ratio_at_time([0, 1], [1.25, 2.5], [0, 1], [1.0, 2.0], 0.5) == pytest.approx(1.25)
