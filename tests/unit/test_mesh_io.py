"""meshio round trip, region names, cell-type checks, VTK ordering."""

import meshio
import numpy as np
import pytest

from solver.mesh import HexMesh, MeshError, box, graded_block, read_hex_mesh, write_hex_mesh


def two_region_box() -> HexMesh:
    mesh = box(3, 2, 2, 0.3, 0.2, 0.2, perturb=0.1, seed=2)
    mesh.region_names = ["jacket", "core", "filler"]
    mesh.element_region = np.arange(mesh.n_elements, dtype=np.int32) % 3
    mesh.element_sets = {"tip": np.array([1, 4, 9], dtype=np.int32)}
    return mesh


@pytest.mark.parametrize("suffix", [".vtu", ".xdmf"])
def test_round_trip_preserves_nodes_elements_regions_sets(tmp_path, suffix):
    mesh = two_region_box()
    path = tmp_path / f"m{suffix}"
    write_hex_mesh(path, mesh)
    back = read_hex_mesh(path)
    np.testing.assert_array_equal(back.nodes, mesh.nodes)
    np.testing.assert_array_equal(back.elements, mesh.elements)
    assert back.region_names == mesh.region_names
    np.testing.assert_array_equal(back.element_region, mesh.element_region)
    assert set(back.node_sets) == set(mesh.node_sets)
    for name, idx in mesh.node_sets.items():
        np.testing.assert_array_equal(back.node_sets[name], np.sort(idx))
    np.testing.assert_array_equal(back.element_sets["tip"], [1, 4, 9])


def test_scale_converts_units(tmp_path):
    mesh = box(1, 1, 1, 10.0, 10.0, 10.0)  # "mm"
    write_hex_mesh(tmp_path / "mm.vtu", mesh)
    back = read_hex_mesh(tmp_path / "mm.vtu", scale=1e-3)
    assert back.element_volumes().sum() == pytest.approx(1e-6)


def test_integer_regions_get_generic_names_by_preference(tmp_path):
    mesh = box(2, 1, 1, 2, 1, 1)
    path = tmp_path / "ids.vtu"
    meshio.Mesh(
        mesh.nodes, [("hexahedron", mesh.elements)],
        cell_data={"CellEntityIds": [np.array([7, 7])], "gmsh:physical": [np.array([4, 9])]},
    ).write(path)
    back = read_hex_mesh(path)
    assert back.region_names == ["region_4", "region_9"]  # gmsh:physical beats CellEntityIds
    np.testing.assert_array_equal(back.element_region, [0, 1])


def test_other_cell_types_are_named(tmp_path):
    mesh = box(1, 1, 1, 1, 1, 1)
    path = tmp_path / "mixed.vtu"
    meshio.Mesh(
        mesh.nodes,
        [
            ("hexahedron", mesh.elements),
            ("quad", mesh.elements[:, :4]),
            ("line", mesh.elements[:, :2]),
        ],
    ).write(path)
    with pytest.raises(MeshError, match=r"\['line', 'quad'\]"):
        read_hex_mesh(path)
    assert read_hex_mesh(path, skip_cell_types=("quad", "line")).n_elements == 1


def test_read_validates(tmp_path):
    mesh = box(2, 2, 2, 1, 1, 1)
    mesh.elements[3, [0, 1]] = mesh.elements[3, [1, 0]]
    path = tmp_path / "bad.vtu"
    meshio.Mesh(mesh.nodes, [("hexahedron", mesh.elements)]).write(path)
    with pytest.raises(MeshError, match="element 3"):
        read_hex_mesh(path)


def test_vtk_agrees_on_node_order(tmp_path):
    """VTK's own hex volume is positive and equal to ours: the ordering is VTK_HEXAHEDRON."""
    vtk = pytest.importorskip("vtk")
    from vtk.util.numpy_support import vtk_to_numpy

    mesh = graded_block(0.02, 0.02, 0.02, 0.004, 0.004, growth=1.3, symmetry="half")
    path = tmp_path / "block.vtu"
    write_hex_mesh(path, mesh)
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(str(path))
    sizes = vtk.vtkCellSizeFilter()
    sizes.SetInputConnection(reader.GetOutputPort())
    sizes.Update()
    volume = vtk_to_numpy(sizes.GetOutput().GetCellData().GetArray("Volume"))
    np.testing.assert_allclose(volume, mesh.element_volumes(), rtol=1e-10)
    assert np.all(volume > 0)
