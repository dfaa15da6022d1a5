"""Browser files: skin / section extraction and .vtp files read back with vtkXMLPolyDataReader."""
import json

import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy

from solver.output.faces import outer_faces, section_faces
from solver.output.vtkhdf import ResultWriter
from solver.output.vtp import BrowserExporter, export_browser_files
from synthetic_mesh import block_mesh, centroids


def enclosed_volume(nodes, faces):
    """Divergence theorem on the quads (split into two triangles): positive only if normals point out."""
    p = nodes[faces]
    tri = [(p[:, 0], p[:, 1], p[:, 2]), (p[:, 0], p[:, 2], p[:, 3])]
    return sum(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() for a, b, c in tri) / 6.0


def test_outer_faces_of_block_and_with_an_eroded_inner_element():
    nodes, elements = block_mesh((0, 3), (0, 3), (0, 3), (3, 3, 3))
    faces, owners = outer_faces(elements)
    assert len(faces) == 6 * 9
    np.testing.assert_allclose(enclosed_volume(nodes, faces), 27.0)
    alive = np.ones(len(elements), bool)
    alive[13] = False  # the centre element: its 6 neighbours now show a face into the hole
    faces, owners = outer_faces(elements, alive)
    assert len(faces) == 6 * 9 + 6
    assert not np.isin(13, owners)
    np.testing.assert_allclose(enclosed_volume(nodes, faces), 26.0)  # hole faces point into the hole


def test_section_faces_full_half_and_quarter_models():
    # full model: the node plane y=0 cuts the block; take the faces from the y>0 side only
    nodes, elements = block_mesh((-2, 2), (-2, 2), (0, 5), (4, 4, 5))
    faces, owners = section_faces(nodes, elements)
    assert len(faces) == 4 * 5
    assert np.all(nodes[faces][:, :, 1] == 0.0)
    assert np.all(centroids(nodes, elements)[owners, 1] > 0)
    # half and quarter models: the y=0 symmetry plane; dead elements drop out
    for x_range in ((-2, 2), (0, 2)):
        nodes, elements = block_mesh(x_range, (0, 2), (0, 5), (4, 2, 5))
        alive = centroids(nodes, elements)[:, 2] > 1.0
        faces, owners = section_faces(nodes, elements, alive)
        assert len(faces) == 4 * 4 and alive[owners].all()


def read_vtp(path):
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(str(path))
    r.Update()
    return r.GetOutput()


def test_browser_snapshot_files_and_manifest(tmp_path):
    nodes, elements = block_mesh((0, 0.02), (0, 0.01), (0, 0.05), (4, 2, 10))  # quarter model, metres
    ne = len(elements)
    material = np.where(centroids(nodes, elements)[:, 2] < 0.005, 2, 1).astype(np.int32)
    exporter = BrowserExporter(tmp_path, nodes, elements, material, material_names={1: "gelatin", 2: "bullet"})
    alive = np.ones(ne, bool)
    alive[:3] = False
    displacement = np.zeros_like(nodes)
    displacement[:, 2] = 0.001  # everything moved 1 mm along the shot line
    von_mises = np.linspace(0, 0.3e6, ne)
    entry = exporter.add_snapshot(2e-5, displacement, alive, von_mises,
                                  extra_cell_arrays={"plastic_strain": (np.full(ne, 0.5), "1")})

    expected_faces, owners = outer_faces(elements, alive)
    surface = read_vtp(tmp_path / entry["surface"])
    assert surface.GetNumberOfCells() == len(expected_faces) == entry["surface_cells"]
    cd = surface.GetCellData()
    np.testing.assert_allclose(vtk_to_numpy(cd.GetArray("von_mises_MPa")), von_mises[owners] * 1e-6, rtol=1e-6)
    np.testing.assert_array_equal(vtk_to_numpy(cd.GetArray("material_id")), material[owners])
    np.testing.assert_allclose(vtk_to_numpy(cd.GetArray("plastic_strain")), 0.5)
    z_mm = vtk_to_numpy(surface.GetPoints().GetData())[:, 2]
    assert z_mm.min() == np.float32(1.0) and z_mm.max() == np.float32(51.0)  # mm, displaced

    section = read_vtp(tmp_path / entry["section"])
    assert section.GetNumberOfCells() == 4 * 10 - 3  # elements 0-2 (i=j=0, k=0..2) are dead and on y=0
    np.testing.assert_allclose(vtk_to_numpy(section.GetPoints().GetData())[:, 1], 0.0)

    header = (tmp_path / entry["surface"]).read_bytes()[:2000]
    assert b'compressor="vtkZLibDataCompressor"' in header and b'format="appended"' in header
    assert b'Int64' not in header  # vtk.js reads Int64 as 32-bit; we write Int32 ids

    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["times_ms"] == [0.02]
    assert manifest["snapshots"][0]["surface"] == "surface_0000.vtp"
    assert manifest["symmetry"] == "quarter"
    vm_range = manifest["cell_arrays"]["von_mises_MPa"]
    assert vm_range["units"] == "MPa"
    assert vm_range["min"] == np.float32(von_mises[3] * 1e-6) and vm_range["max"] == np.float32(0.3)
    np.testing.assert_allclose(manifest["bounds_mm"], [0, 20, 0, 10, 1, 51], atol=1e-4)
    assert manifest["materials"] == {"1": "gelatin", "2": "bullet"}


def test_export_browser_files_from_result_file(tmp_path):
    nodes, elements = block_mesh((-0.01, 0.01), (0, 0.01), (0, 0.02), (4, 2, 4))
    ne = len(elements)
    w = ResultWriter(tmp_path / "case.vtkhdf", nodes, elements, np.ones(ne, np.int32))
    for step in range(2):
        w.append_snapshot(step * 1e-4, {"displacement": np.zeros_like(nodes), "velocity": np.zeros_like(nodes)},
                          {"von_mises": np.full(ne, 1e5 * (step + 1)), "pressure": np.zeros(ne),
                           "plastic_strain": np.zeros(ne), "alive": np.arange(ne) >= step})
    w.close()
    manifest = json.loads(export_browser_files(tmp_path / "case.vtkhdf", tmp_path / "web").read_text())
    assert manifest["times_ms"] == [0.0, 0.1] and manifest["symmetry"] == "half"
    assert manifest["cell_arrays"]["von_mises_MPa"]["max"] == np.float32(0.2)
    assert read_vtp(tmp_path / "web" / "section_0001.vtp").GetNumberOfCells() == 4 * 4 - 1
