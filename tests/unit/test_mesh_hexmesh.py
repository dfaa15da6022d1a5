"""HexMesh: volumes, Jacobian checks, validation errors, topology and reordering."""

import numpy as np
import pytest

from solver.mesh import FACE_NODES, HexMesh, MeshError, box
from solver.mesh.hexmesh import CORNER_NEIGHBOURS

UNIT_CUBE = np.array(
    [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]],
    dtype=float,
)


def single_hex(nodes=UNIT_CUBE) -> HexMesh:
    return HexMesh(nodes=nodes, elements=np.arange(8)[None, :])


def gauss_volumes(mesh: HexMesh) -> np.ndarray:
    """Independent reference: 2x2x2 Gauss quadrature of det J (exact for trilinear hexes)."""
    signs = np.array(
        [[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1],
         [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]], dtype=float)
    x = mesh.nodes[mesh.elements]
    g = 1 / np.sqrt(3)
    total = np.zeros(mesh.n_elements)
    for xi in (-g, g):
        for eta in (-g, g):
            for zeta in (-g, g):
                p = np.array([xi, eta, zeta])
                # dN_a/dp_k = s_ak/8 * prod_{l != k} (1 + s_al p_l)
                dn = np.empty((8, 3))
                for k in range(3):
                    others = [l for l in range(3) if l != k]
                    dn[:, k] = signs[:, k] / 8 * np.prod(1 + signs[:, others] * p[others], axis=1)
                jac = np.einsum("eai,ak->eik", x, dn)
                total += np.linalg.det(jac)
    return total


def test_unit_cube_volume_corners_and_length():
    mesh = single_hex()
    assert mesh.element_volumes() == pytest.approx([1.0])
    np.testing.assert_allclose(mesh.corner_jacobians(), 1.0)
    assert mesh.characteristic_lengths() == pytest.approx([1.0])
    np.testing.assert_allclose(mesh.element_centroids(), [[0.5, 0.5, 0.5]])
    mesh.validate()


def test_characteristic_length_is_volume_over_largest_face():
    nodes = UNIT_CUBE * [2.0, 3.0, 0.5]
    assert single_hex(nodes).characteristic_lengths() == pytest.approx([3.0 / 6.0])


def test_closed_form_volume_matches_gauss_on_distorted_hexes():
    mesh = box(4, 3, 5, 1.0, 2.0, 0.7, perturb=0.24, seed=3)
    np.testing.assert_allclose(mesh.element_volumes(), gauss_volumes(mesh), rtol=1e-12)
    assert mesh.element_volumes().sum() == pytest.approx(1.4, rel=1e-12)


def test_volume_exact_for_warped_hex():
    nodes = UNIT_CUBE.copy()
    nodes[6] += [0.2, -0.1, 0.3]  # warps three faces
    mesh = single_hex(nodes)
    np.testing.assert_allclose(mesh.element_volumes(), gauss_volumes(mesh), rtol=1e-13)


def test_corner_neighbour_table_follows_edges():
    edges = {tuple(sorted(e)) for e in [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6),
                                        (6, 7), (7, 4), (0, 4), (1, 5), (2, 6), (3, 7)]}
    for corner, neighbours in enumerate(CORNER_NEIGHBOURS):
        assert all(tuple(sorted((corner, n))) in edges for n in neighbours)


@pytest.mark.parametrize("a, b", [(0, 1), (2, 6), (3, 5)])
def test_swapped_nodes_raise_naming_element(a, b):
    mesh = box(3, 3, 3, 1, 1, 1)
    mesh.elements[13, [a, b]] = mesh.elements[13, [b, a]]
    with pytest.raises(MeshError, match=r"element 13: non-positive Jacobian"):
        mesh.validate()


def test_mirrored_element_raises():
    mesh = single_hex(UNIT_CUBE * [1, 1, -1])  # bottom face now above the top face
    with pytest.raises(MeshError, match=r"element 0: non-positive Jacobian"):
        mesh.validate()


def test_nan_coordinate_raises_naming_element():
    mesh = box(2, 2, 2, 1, 1, 1)
    corner_node = 0  # used only by element 0
    mesh.nodes[corner_node, 1] = np.nan
    with pytest.raises(MeshError, match=r"element 0: non-finite coordinates at node 0"):
        mesh.validate()


def test_out_of_range_and_repeated_nodes_raise():
    mesh = box(2, 2, 2, 1, 1, 1)
    mesh.elements[5, 3] = mesh.n_nodes
    with pytest.raises(MeshError, match=r"element 5: node index out of range"):
        mesh.validate()
    mesh = box(2, 2, 2, 1, 1, 1)
    mesh.elements[6, 7] = mesh.elements[6, 0]
    with pytest.raises(MeshError, match=r"element 6: repeated node"):
        mesh.validate()


def test_bad_region_index_raises():
    mesh = box(2, 1, 1, 1, 1, 1)
    mesh.element_region[1] = 3
    with pytest.raises(MeshError, match=r"element 1: region index 3"):
        mesh.validate()


def test_meshes_default_dtypes_and_layout():
    mesh = single_hex(UNIT_CUBE.astype(np.float32).tolist())
    assert mesh.nodes.dtype == np.float64 and mesh.nodes.flags.c_contiguous
    assert mesh.elements.dtype == np.int32 and mesh.element_region.dtype == np.int32


@pytest.mark.parametrize("n", [1, 2, 5])
def test_boundary_faces_of_box(n):
    mesh = box(n, n, n, 2.0, 2.0, 2.0, perturb=0.2 if n > 1 else 0.0, seed=1)
    faces = mesh.boundary_faces()
    assert faces.quads.shape == (6 * n * n, 4)
    assert faces.quads.dtype == np.int32
    np.testing.assert_array_equal(
        faces.quads, mesh.elements[faces.element[:, None], FACE_NODES[faces.local_face]]
    )
    x = mesh.nodes[faces.quads]
    normal = np.cross(x[:, 2] - x[:, 0], x[:, 3] - x[:, 1]) / 2  # area-weighted
    centre = x.mean(axis=1)
    outward = centre - mesh.element_centroids()[faces.element]
    assert np.all(np.einsum("ij,ij->i", normal, outward) > 0)
    # A closed outward surface: area vectors cancel, and the divergence theorem returns
    # the box volume (exact for these planar outer faces).
    np.testing.assert_allclose(normal.sum(axis=0), 0.0, atol=1e-12)
    assert np.einsum("ij,ij->", centre, normal) / 3 == pytest.approx(8.0, rel=1e-12)
    # Every boundary face lies on one of the six planes.
    on_plane = np.isclose(x, 0.0) | np.isclose(x, 2.0)
    assert np.all(on_plane.all(axis=1).any(axis=1))


def test_boundary_faces_see_internal_holes():
    mesh = box(3, 3, 3, 1, 1, 1)
    keep = np.ones(27, bool)
    keep[13] = False  # the centre element: its 6 faces become boundary
    holed = HexMesh(nodes=mesh.nodes, elements=mesh.elements[keep])
    assert len(holed.boundary_faces().quads) == 6 * 9 + 6


def two_region_mesh() -> HexMesh:
    mesh = box(4, 2, 1, 4, 2, 1)
    mesh.region_names = ["gelatin", "core", "jacket"]
    mesh.element_region = np.array([2, 0, 1, 0, 2, 1, 1, 0], dtype=np.int32)
    mesh.element_sets = {"picked": np.array([0, 2, 7], dtype=np.int32)}
    return mesh


def test_sorted_by_region_permutation_is_consistent():
    mesh = two_region_mesh()
    sorted_mesh, perm = mesh.sorted_by_region()
    np.testing.assert_array_equal(sorted_mesh.elements, mesh.elements[perm])
    np.testing.assert_array_equal(sorted_mesh.element_region, mesh.element_region[perm])
    assert np.all(np.diff(sorted_mesh.element_region) >= 0)
    np.testing.assert_array_equal(np.sort(perm), np.arange(mesh.n_elements))
    # Sets follow their elements.
    picked = sorted_mesh.element_sets["picked"]
    np.testing.assert_array_equal(np.sort(perm[picked]), [0, 2, 7])
    slices = sorted_mesh.region_slices()
    assert slices == {"gelatin": slice(0, 3), "core": slice(3, 6), "jacket": slice(6, 8)}
    with pytest.raises(MeshError):
        mesh.region_slices()


def test_merged_offsets_indices_and_joins_regions_and_sets():
    a = box(1, 1, 1, 1, 1, 1, region="gelatin")
    a.node_sets = {"front": np.array([0, 1])}
    b = box(2, 1, 1, 1, 1, 1, origin=(0, 0, 2), region="core")
    b.region_names = ["jacket", "gelatin"]
    b.element_region = np.array([0, 1], dtype=np.int32)
    b.node_sets = {"front": np.array([3]), "tip": np.array([5])}
    m = a.merged(b, other_prefix="")
    assert m.n_nodes == a.n_nodes + b.n_nodes and m.n_elements == 3
    assert m.region_names == ["gelatin", "jacket"]
    np.testing.assert_array_equal(m.element_region, [0, 1, 0])
    np.testing.assert_array_equal(m.elements[1:], b.elements + a.n_nodes)
    np.testing.assert_array_equal(m.node_sets["front"], [0, 1, 3 + a.n_nodes])
    prefixed = a.merged(b, prefix="block.", other_prefix="bullet.")
    assert set(prefixed.node_sets) == {"block.front", "bullet.front", "bullet.tip"}
    prefixed.validate()


def test_transformed_rotates_and_rejects_reflections():
    mesh = box(2, 2, 2, 1, 2, 3, perturb=0.1)
    c, s = np.cos(0.3), np.sin(0.3)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    moved = mesh.transformed(rot, (1.0, 2.0, 3.0))
    np.testing.assert_allclose(moved.nodes, mesh.nodes @ rot.T + [1, 2, 3])
    np.testing.assert_allclose(moved.element_volumes(), mesh.element_volumes(), rtol=1e-12)
    moved.validate()
    with pytest.raises(ValueError, match="det"):
        mesh.transformed(np.diag([1.0, 1.0, -1.0]))


def test_without_unused_nodes_renumbers_sets():
    mesh = box(2, 1, 1, 2, 1, 1)
    mesh.node_sets = {"all": np.arange(mesh.n_nodes)}
    half = HexMesh(nodes=mesh.nodes, elements=mesh.elements[1:], node_sets=mesh.node_sets)
    trimmed = half.without_unused_nodes()
    assert trimmed.n_nodes == 8 and len(trimmed.node_sets["all"]) == 8
    assert np.all(trimmed.nodes[:, 0] >= 1.0)
    trimmed.validate()
