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


def _vectorised_zone(current_nodes, elements, von_mises, live_gelatin, z_section, threshold, z_range=None):
    """The numpy form stressed_zone had until session 22 (the compiled kernel replaced it for speed):
    the oracle that the kernel gives the same answer to the bit."""
    from solver.analysis.stressed_zone import HEX_EDGES

    def nodal_average(n_nodes, els, values):
        total = np.bincount(els.ravel(), weights=np.repeat(values, els.shape[1]), minlength=n_nodes)
        count = np.bincount(els.ravel(), minlength=n_nodes)
        with np.errstate(invalid="ignore", divide="ignore"):
            return total / count

    def edge_points(nodes, els, nodal):
        a = els[:, HEX_EDGES[:, 0]].ravel()
        b = els[:, HEX_EDGES[:, 1]].ravel()
        va, vb = nodal[a], nodal[b]
        crossing = (va >= threshold) != (vb >= threshold)
        a, b, va, vb = a[crossing], b[crossing], va[crossing], vb[crossing]
        t = ((threshold - va) / (vb - va))[:, None]
        corners = np.unique(els.ravel())
        return np.concatenate([nodes[a] + t * (nodes[b] - nodes[a]), nodes[corners[nodal[corners] >= threshold]]])

    live = np.flatnonzero(live_gelatin)
    n_stressed = int(np.count_nonzero(von_mises[live] >= threshold))
    if n_stressed == 0:
        return 0.0, float("nan"), 0.0, 0
    nodal = nodal_average(len(current_nodes), elements[live], von_mises[live])
    touched = live[(nodal[elements[live]] >= threshold).any(axis=1)]
    if len(touched) == 0:
        return 0.0, float("nan"), 0.0, n_stressed
    points = edge_points(current_nodes, elements[touched], nodal)
    r = np.hypot(points[:, 0], points[:, 1])
    in_range = np.ones(len(points), bool) if z_range is None else \
        (points[:, 2] >= z_range[0]) & (points[:, 2] <= z_range[1])
    max_d, depth = 0.0, float("nan")
    if in_range.any():
        i = np.flatnonzero(in_range)[np.argmax(r[in_range])]
        max_d, depth = 2.0 * float(r[i]), float(points[i, 2])
    corners_z = current_nodes[elements[touched], 2]
    cut = touched[(corners_z.min(axis=1) <= z_section) & (corners_z.max(axis=1) >= z_section)]
    section_d = 0.0
    if len(cut):
        sp = edge_points(current_nodes, elements[cut], nodal)
        section_d = 2.0 * float(np.hypot(sp[:, 0], sp[:, 1]).max()) if len(sp) else 0.0
    return max_d, depth, section_d, n_stressed


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_compiled_zone_equals_the_vectorised_form_to_the_bit(seed):
    """A distorted mesh, a rough stress field around the threshold, dead elements: the compiled pass
    gives the vectorised form's diameters, depth and count exactly, with and without a depth range."""
    rng = np.random.default_rng(seed)
    nodes, elements = quarter_model()
    moved = nodes + rng.normal(scale=0.2 * H, size=nodes.shape)
    c = centroids(nodes, elements)
    vm = DEFAULT_THRESHOLD_PA * (12e-3 / np.maximum(np.hypot(c[:, 0], c[:, 1]), 1e-4)) * rng.uniform(0.7, 1.3, len(c))
    live = rng.uniform(size=len(c)) > 0.1
    for z_range in (None, (0.01, 0.04)):
        expected = _vectorised_zone(moved, elements, vm, live, LENGTH / 2, DEFAULT_THRESHOLD_PA, z_range)
        zone = stressed_zone(moved, elements, vm, live, z_section=LENGTH / 2, z_range=z_range)
        got = (zone.max_diameter, zone.depth_of_max, zone.section_diameter, zone.stressed_elements)
        assert got[0] > 0 and got[2] > 0
        assert got == expected
