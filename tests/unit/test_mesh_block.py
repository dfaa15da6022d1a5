"""Graded gelatin block, 1-D spacing, uniform box."""

import math
import time

import numpy as np
import pytest

from solver.mesh import (
    box,
    estimate_block_counts,
    graded_block,
    graded_cell_runs,
    runs_to_coordinates,
)

BLOCK = dict(length=0.12, width=0.08, height=0.06, fine_size=0.002, fine_radius=0.01,
             growth=1.2, max_size=0.008)


def axis_spacing(extent, fine, fine_extent, growth, max_size):
    runs = graded_cell_runs(extent, fine, fine_extent, growth, max_size)
    return np.diff(runs_to_coordinates(runs, extent))


@pytest.mark.parametrize("symmetry", ["full", "half", "quarter"])
def test_counts_agree_with_estimate(symmetry):
    mesh = graded_block(**BLOCK, depth_growth=1.1, depth_fine_length=0.05, symmetry=symmetry)
    n_el, n_nodes, min_size = estimate_block_counts(
        **BLOCK, depth_growth=1.1, depth_fine_length=0.05, symmetry=symmetry
    )
    assert (mesh.n_elements, mesh.n_nodes) == (n_el, n_nodes)
    sizes = np.concatenate([np.diff(g) for g in mesh.grid])
    assert min_size == pytest.approx(sizes.min())
    xs, ys, zs = mesh.grid
    assert n_el == (len(xs) - 1) * (len(ys) - 1) * (len(zs) - 1)


def test_estimate_is_cheap_for_absurd_requests():
    start = time.perf_counter()
    n_el, n_nodes, min_size = estimate_block_counts(1.0, 1.0, 1.0, 1e-7, 0.5, growth=1.0)
    assert time.perf_counter() - start < 0.1
    assert n_el == pytest.approx(1e21, rel=1e-6) and min_size == pytest.approx(1e-7)


def test_transverse_spacing_is_fine_then_geometric_then_capped():
    h = axis_spacing(0.04, 0.002, 0.01, 1.2, 0.008)
    np.testing.assert_allclose(h[:5], 0.002)  # 5 fine cells cover exactly 0.01
    grown = h[5:]
    ratios = grown[1:] / grown[:-1]
    assert grown[0] == pytest.approx(0.0024)
    # Growth by 1.2 until the cap, then capped cells; the last two may share a sliver.
    k = np.argmax(grown >= 0.008 - 1e-12)
    np.testing.assert_allclose(ratios[: k - 1], 1.2)
    assert np.all(h <= 0.008 + 1e-12)
    assert h.sum() == pytest.approx(0.04, abs=1e-15)


@pytest.mark.parametrize("extent", [0.0101, 0.0299, 0.031, 0.05, 0.0713])
def test_no_sliver_and_edge_hit_exactly(extent):
    coords = runs_to_coordinates(graded_cell_runs(extent, 0.002, 0.01, 1.15, 0.006), extent)
    h = np.diff(coords)
    assert coords[0] == 0.0 and coords[-1] == extent
    assert np.all(h > 0)
    assert h[-1] >= 0.5 * h[-2] * (1 - 1e-12)
    assert np.all(h <= 0.006 * (1 + 1e-12))


def test_uniform_axis_when_fine_region_covers_everything():
    h = axis_spacing(0.0105, 0.002, 1.0, 1.2, None)  # 5 cells + 0.0005 sliver
    assert h.sum() == pytest.approx(0.0105)
    np.testing.assert_allclose(h[:4], 0.002)
    np.testing.assert_allclose(h[4:], 0.00125)  # sliver shared with the cell before


def test_depth_spacing_fine_then_growing():
    mesh = graded_block(0.1, 0.02, 0.02, 0.002, 0.004, depth_growth=1.1, depth_fine_length=0.03)
    hz = np.diff(mesh.grid[2])
    np.testing.assert_allclose(hz[:15], 0.002)
    assert hz[15] == pytest.approx(0.0022)
    assert mesh.grid[2][-1] == 0.1
    uniform = graded_block(0.1, 0.02, 0.02, 0.002, 0.004)
    np.testing.assert_allclose(np.diff(uniform.grid[2]), 0.002)


@pytest.mark.parametrize("symmetry", ["full", "half", "quarter"])
def test_node_planes_on_shot_line_and_extents(symmetry):
    mesh = graded_block(**BLOCK, symmetry=symmetry)
    xs, ys, zs = mesh.grid
    assert 0.0 in xs and 0.0 in ys
    lo_x = -0.04 if symmetry == "full" or symmetry == "half" else 0.0
    lo_y = -0.03 if symmetry == "full" else 0.0
    np.testing.assert_array_equal(mesh.nodes.min(axis=0), [lo_x, lo_y, 0.0])
    np.testing.assert_array_equal(mesh.nodes.max(axis=0), [0.04, 0.03, 0.12])
    if symmetry == "full":  # mirrored spacing
        np.testing.assert_array_equal(xs, -xs[::-1])
        np.testing.assert_array_equal(ys, -ys[::-1])
    assert mesh.element_volumes().sum() == pytest.approx(
        (0.04 - lo_x) * (0.03 - lo_y) * 0.12, rel=1e-12)
    mesh.validate()


@pytest.mark.parametrize(
    "symmetry, expected",
    [
        ("full", {"side_xmin", "side_xmax", "side_ymin", "side_ymax"}),
        ("half", {"side_xmin", "side_xmax", "side_ymax", "sym_y"}),
        ("quarter", {"side_xmax", "side_ymax", "sym_x", "sym_y"}),
    ],
)
def test_node_sets_per_symmetry(symmetry, expected):
    mesh = graded_block(**BLOCK, symmetry=symmetry)
    assert set(mesh.node_sets) == expected | {"front", "back"}
    planes = {"front": (2, 0.0), "back": (2, 0.12), "side_xmin": (0, -0.04),
              "side_xmax": (0, 0.04), "side_ymin": (1, -0.03), "side_ymax": (1, 0.03),
              "sym_x": (0, 0.0), "sym_y": (1, 0.0)}
    for name, idx in mesh.node_sets.items():
        axis, value = planes[name]
        on_plane = np.flatnonzero(mesh.nodes[:, axis] == value)
        np.testing.assert_array_equal(np.sort(idx), on_plane, err_msg=name)


def test_shot_line_core_set():
    mesh = graded_block(**BLOCK, symmetry="half")
    c = mesh.element_centroids()
    core = mesh.element_sets["shot_line_core"]
    r = np.hypot(c[:, 0], c[:, 1])
    assert np.all(r[core] <= 0.01)
    assert np.sum(r <= 0.01) == len(core) > 0


def test_element_ordering_has_positive_volume_and_bottom_is_z_low():
    mesh = graded_block(**BLOCK, symmetry="quarter")
    x = mesh.nodes[mesh.elements]
    assert np.all(x[:, 4:, 2] > x[:, :4, 2])
    assert np.all(mesh.element_volumes() > 0)


def test_box_perturbation_keeps_planes_and_volume():
    mesh = box(5, 4, 3, 0.5, 0.4, 0.3, origin=(1.0, -1.0, 0.0), perturb=0.2, seed=7)
    mesh.validate()
    assert mesh.element_volumes().sum() == pytest.approx(0.06, rel=1e-12)
    np.testing.assert_allclose(mesh.nodes[mesh.node_sets["xmin"], 0], 1.0)
    np.testing.assert_allclose(mesh.nodes[mesh.node_sets["ymax"], 1], -0.6)
    interior = np.ones(mesh.n_nodes, bool)
    for idx in mesh.node_sets.values():
        interior[idx] = False
    unperturbed = box(5, 4, 3, 0.5, 0.4, 0.3, origin=(1.0, -1.0, 0.0))
    moved = np.abs(mesh.nodes - unperturbed.nodes)[interior]
    assert moved.max() > 0.01 and np.all(moved <= 0.2 * 0.1 + 1e-15)
    again = box(5, 4, 3, 0.5, 0.4, 0.3, origin=(1.0, -1.0, 0.0), perturb=0.2, seed=7)
    np.testing.assert_array_equal(mesh.nodes, again.nodes)


def test_bad_arguments_raise():
    with pytest.raises(ValueError):
        graded_block(**BLOCK, symmetry="eighth")
    with pytest.raises(ValueError):
        graded_cell_runs(1.0, 0.1, 0.2, growth=0.9)
    with pytest.raises(ValueError):
        box(2, 2, 2, 1, 1, 1, perturb=0.6)
    with pytest.raises(ValueError, match="growing cells"):
        estimate_block_counts(1.0, 1.0, 1.0, 1e-6, 1e-6, growth=1.0 + 1e-9)
