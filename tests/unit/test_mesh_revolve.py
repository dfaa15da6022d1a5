"""Bodies of revolution (O-grid), cylinder, sphere."""

import math

import numpy as np
import pytest

from solver.mesh import Layer, Segment, cylinder, revolve, sphere

FRACTION = {"full": 1.0, "half": 0.5, "quarter": 0.25}


def polygon_area(radius, n):
    """Area of the regular n-gon inscribed in a circle: what an O-grid layer covers."""
    return 0.5 * n * radius**2 * math.sin(2 * math.pi / n)


def min_scaled_jacobian(mesh):
    from solver.mesh.hexmesh import CORNER_NEIGHBOURS

    x = mesh.nodes[mesh.elements]
    e = x[:, CORNER_NEIGHBOURS] - x[:, :, None, :]
    triple = np.einsum("...i,...i->...", e[:, :, 0], np.cross(e[:, :, 1], e[:, :, 2]))
    return (triple / np.linalg.norm(e, axis=-1).prod(axis=-1)).min()


@pytest.mark.parametrize("symmetry", ["full", "half", "quarter"])
def test_taylor_bar_volume(symmetry):
    r0, l0 = 3.2e-3, 32.4e-3
    n_circ = 48
    bar = cylinder(r0, l0, n_radial=8, n_axial=40, symmetry=symmetry, n_circ=n_circ).validate()
    volume = bar.element_volumes().sum()
    exact_polygon = FRACTION[symmetry] * polygon_area(r0, n_circ) * l0
    assert volume == pytest.approx(exact_polygon, rel=1e-12)
    assert volume < FRACTION[symmetry] * math.pi * r0**2 * l0
    assert volume == pytest.approx(FRACTION[symmetry] * math.pi * r0**2 * l0, rel=0.01)
    np.testing.assert_allclose(bar.nodes[:, 2].min(), 0.0)
    np.testing.assert_allclose(bar.nodes[:, 2].max(), l0)
    assert np.hypot(bar.nodes[:, 0], bar.nodes[:, 1]).max() == pytest.approx(r0, rel=1e-12)
    assert min_scaled_jacobian(bar) > 0.5


@pytest.mark.parametrize("n_radial", [2, 4, 8, 12])
def test_cylinder_default_resolution(n_radial):
    bar = cylinder(1.0, 1.0, n_radial=n_radial, n_axial=2).validate()
    x, y, z = bar.nodes.T
    on_x_axis = bar.nodes[(y == 0.0) & (x >= 0) & (z == 0)]
    assert len(on_x_axis) == n_radial + 1  # n_radial cells from the axis to the surface
    assert min_scaled_jacobian(bar) > 0.5


def test_surface_nodes_lie_on_the_circle_equally_spaced():
    bar = cylinder(1.0, 1.0, n_radial=6, n_axial=1, n_circ=32)
    xy = bar.nodes[bar.nodes[:, 2] == 0.0, :2]
    r = np.hypot(*xy.T)
    rim = np.sort(np.arctan2(xy[np.isclose(r, 1.0), 1], xy[np.isclose(r, 1.0), 0]))
    assert len(rim) == 32
    np.testing.assert_allclose(np.diff(rim), 2 * math.pi / 32, rtol=1e-12)


@pytest.mark.parametrize("symmetry", ["half", "quarter"])
def test_symmetry_cuts_and_sets(symmetry):
    bar = cylinder(1.0, 2.0, n_radial=5, n_axial=3, symmetry=symmetry)
    assert bar.nodes[:, 1].min() == 0.0
    np.testing.assert_array_equal(
        np.sort(bar.node_sets["sym_y"]), np.flatnonzero(bar.nodes[:, 1] == 0.0))
    if symmetry == "quarter":
        assert bar.nodes[:, 0].min() == 0.0
        np.testing.assert_array_equal(
            np.sort(bar.node_sets["sym_x"]), np.flatnonzero(bar.nodes[:, 0] == 0.0))
    else:
        assert bar.nodes[:, 0].min() == pytest.approx(-1.0) and "sym_x" not in bar.node_sets
    # The cut plane is a full face layer: boundary faces on y = 0 cover the half disc area.
    faces = bar.boundary_faces()
    x = bar.nodes[faces.quads]
    on_plane = np.all(x[:, :, 1] == 0.0, axis=1)
    normals = np.cross(x[on_plane, 2] - x[on_plane, 0], x[on_plane, 3] - x[on_plane, 1]) / 2
    assert np.all(normals[:, 1] < 0)  # outward = -y
    full = cylinder(1.0, 2.0, n_radial=5, n_axial=3)
    assert len(full.elements) * FRACTION[symmetry] == len(bar.elements)


def nose_with_cavity(symmetry="full", cavity=True):
    """A 7N6-like stack: core / jacket, then a tip where the core is an air cavity,
    then an ogive where both layers taper (the core is void there too)."""
    core, jacket = 1.5e-3, 2.0e-3
    meplat = 0.6e-3

    def ogive(z):
        return meplat + (jacket - meplat) * math.sqrt(max(0.0, 1 - ((z - 0.013) / 0.003) ** 2))

    core_void = None if cavity else "core"
    return revolve(
        [
            Segment(0.0, 0.01, 10, [Layer(core, "core"), Layer(jacket, "jacket")]),
            Segment(0.01, 0.013, 4, [Layer(core, core_void), Layer(jacket, "jacket")]),
            Segment(0.013, 0.016, 4, [Layer((core, 0.5 * meplat), None), Layer(ogive, "jacket")]),
        ],
        n_circ=16,
        symmetry=symmetry,
    )


def test_void_layer_leaves_a_hole_of_the_right_volume():
    with_cavity = nose_with_cavity().validate()
    solid = nose_with_cavity(cavity=False).validate()
    hole = solid.element_volumes().sum() - with_cavity.element_volumes().sum()
    assert hole == pytest.approx(polygon_area(1.5e-3, 16) * 0.003, rel=1e-12)
    assert with_cavity.region_names == ["core", "jacket"]
    # The cavity is closed by the core's front face: internal boundary faces appear.
    assert len(with_cavity.boundary_faces().quads) > len(solid.boundary_faces().quads)
    # Nodes that only void elements would have used are gone.
    used = np.zeros(with_cavity.n_nodes, bool)
    used[with_cavity.elements.ravel()] = True
    assert used.all()


def test_regions_and_element_sets_of_layers():
    mesh = nose_with_cavity(symmetry="quarter").validate()
    for i, name in enumerate(mesh.region_names):
        np.testing.assert_array_equal(
            mesh.element_sets[name], np.flatnonzero(mesh.element_region == i))
    core = mesh.element_sets["core"]
    assert mesh.element_centroids()[core, 2].max() < 0.01
    r = np.hypot(*mesh.nodes[:, :2].T)
    assert r.max() == pytest.approx(2.0e-3)
    tip = mesh.nodes[:, 2] == 0.016
    assert r[tip].max() == pytest.approx(0.6e-3)  # the meplat


def test_radius_discontinuity_and_bad_radii_raise():
    with pytest.raises(ValueError, match="continuous"):
        revolve([Segment(0, 1, 2, [Layer(1.0, "a")]), Segment(1, 2, 2, [Layer(0.8, "a")])], 8)
    with pytest.raises(ValueError, match="increase outwards"):
        revolve([Segment(0, 1, 2, [Layer(1.0, "a"), Layer((1.2, 0.9), "b")])], 8)
    with pytest.raises(ValueError, match="> 0"):
        revolve([Segment(0, 1, 2, [Layer((1.0, 0.0), "a")])], 8)
    with pytest.raises(ValueError, match="multiple of 8"):
        revolve([Segment(0, 1, 2, [Layer(1.0, "a")])], 12)
    with pytest.raises(ValueError, match="n_radial"):
        revolve(
            [Segment(0, 1, 2, [Layer(1.0, "a", 2)]), Segment(1, 2, 2, [Layer(1.0, "a", 3)])], 8
        )


def test_shared_nodes_between_segments():
    one = revolve([Segment(0, 2, 4, [Layer(1.0, "a", 2)])], 16)
    two = revolve(
        [Segment(0, 1, 2, [Layer(1.0, "a", 2)]), Segment(1, 2, 2, [Layer(1.0, "a", 2)])], 16
    )
    assert (one.n_nodes, one.n_elements) == (two.n_nodes, two.n_elements)
    np.testing.assert_allclose(one.nodes, two.nodes)


@pytest.mark.parametrize("n", [2, 4, 8])
def test_sphere_is_valid_even_coarse(n):
    ball = sphere(0.5, n).validate()
    assert min_scaled_jacobian(ball) > 0.5
    assert np.linalg.norm(ball.nodes, axis=1).max() == pytest.approx(0.5, rel=1e-12)
    # A closed surface: 6 faces of n_cube^2 quads.
    n_cube = 2 * max(1, round(0.53 * n))
    assert len(ball.boundary_faces().quads) == 6 * n_cube**2


def test_sphere_volume():
    exact = 4 / 3 * math.pi * 0.5**3
    fine = sphere(0.5, 12).element_volumes().sum()
    assert fine == pytest.approx(exact, rel=0.01) and fine < exact
    coarse = sphere(0.5, 4).element_volumes().sum()
    assert coarse == pytest.approx(exact, rel=0.08) and coarse < fine


@pytest.mark.parametrize("symmetry", ["half", "quarter"])
def test_sphere_symmetry(symmetry):
    full = sphere(1.0, 4)
    part = sphere(1.0, 4, symmetry=symmetry).validate()
    assert part.element_volumes().sum() == pytest.approx(
        FRACTION[symmetry] * full.element_volumes().sum(), rel=1e-12)
    assert part.nodes[:, 1].min() == 0.0 and len(part.node_sets["sym_y"]) > 0
    assert (part.nodes[:, 0].min() == 0.0) == (symmetry == "quarter")
