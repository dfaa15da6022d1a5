"""ResultWriter / read_result: temporal VTKHDF read back by VTK's own reader, crash safety, atomic rename."""
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import vtk
from vtk.util.numpy_support import vtk_to_numpy

from solver.output.vtkhdf import ResultWriter, read_mesh, read_result, read_snapshot
from synthetic_mesh import block_mesh

NODES, ELEMENTS = block_mesh((-0.01, 0.01), (0.0, 0.01), (0.0, 0.03), (4, 2, 6))
NN, NE = len(NODES), len(ELEMENTS)
MATERIAL = (np.arange(NE) % 3).astype(np.int32)


def snapshot(step):
    """Arrays whose values encode the step, so a read-back step is identifiable."""
    point = {"displacement": NODES * 0.01 * step, "velocity": np.full((NN, 3), 10.0 * step)}
    cell = {"von_mises": np.arange(NE) + 1000.0 * step, "pressure": np.full(NE, -5.0 * step),
            "plastic_strain": np.full(NE, 0.1 * step), "alive": np.arange(NE) >= step,
            "damage": np.full(NE, step, np.float64)}
    return point, cell


def write_case(path, n_steps, close=True):
    w = ResultWriter(path, NODES, ELEMENTS, MATERIAL, scene_json={"bullet": "7N6", "L": 0.25},
                     effects={"erosion": True})
    for step in range(n_steps):
        w.append_snapshot(step * 1e-5, *snapshot(step))
    if close:
        w.close()
    return w


def vtk_reader(path):
    r = vtk.vtkHDFReader()
    r.SetFileName(str(path))
    r.UpdateInformation()
    return r


def test_three_snapshots_read_back_by_vtkhdfreader(tmp_path):
    path = tmp_path / "case.vtkhdf"
    write_case(path, 3)
    r = vtk_reader(path)
    assert r.CanReadFile(str(path))
    assert r.GetNumberOfSteps() == 3
    times = r.GetOutputInformation(0).Get(vtk.vtkStreamingDemandDrivenPipeline.TIME_STEPS())
    np.testing.assert_allclose(times, [0.0, 1e-5, 2e-5])
    r.SetStep(2)
    r.Update()
    out = r.GetOutput()
    assert out.GetNumberOfPoints() == NN and out.GetNumberOfCells() == NE
    cd, pd = out.GetCellData(), out.GetPointData()
    point, cell = snapshot(2)
    np.testing.assert_allclose(vtk_to_numpy(cd.GetArray("von_mises")), cell["von_mises"], rtol=1e-6)
    np.testing.assert_array_equal(vtk_to_numpy(cd.GetArray("alive")), cell["alive"].astype(np.uint8))
    np.testing.assert_array_equal(vtk_to_numpy(cd.GetArray("material_id")), MATERIAL)  # static array
    np.testing.assert_allclose(vtk_to_numpy(cd.GetArray("damage")), 2.0)               # extra array
    np.testing.assert_allclose(vtk_to_numpy(pd.GetArray("displacement")), point["displacement"], rtol=1e-6)
    np.testing.assert_allclose(vtk_to_numpy(out.GetPoints().GetData()), NODES)
    assert out.GetCell(0).GetCellType() == vtk.VTK_HEXAHEDRON


def test_read_snapshot_and_mesh_round_trip(tmp_path):
    path = tmp_path / "case.vtkhdf"
    write_case(path, 3)
    nodes, elements, material = read_mesh(path)
    np.testing.assert_array_equal(elements, ELEMENTS)
    np.testing.assert_array_equal(material, MATERIAL)
    time_s, point, cell = read_snapshot(path, 1)
    expected_point, expected_cell = snapshot(1)
    assert time_s == pytest.approx(1e-5)
    np.testing.assert_allclose(point["velocity"], expected_point["velocity"])
    np.testing.assert_allclose(cell["pressure"], expected_cell["pressure"])
    with pytest.raises(IndexError):
        read_snapshot(path, 3)


def test_close_renames_partial_atomically(tmp_path):
    path = tmp_path / "case.vtkhdf"
    w = write_case(path, 2, close=False)
    partial = tmp_path / "case.vtkhdf.partial"
    assert partial.exists() and not path.exists()
    assert w.close() == path
    assert path.exists() and not partial.exists()
    assert vtk_reader(path).GetNumberOfSteps() == 2


def test_crash_leaves_readable_partial_file(tmp_path):
    """A process killed without close() leaves the snapshots written so far, readable by VTK."""
    path = tmp_path / "case.vtkhdf"
    script = textwrap.dedent(f"""
        import os, sys
        sys.path[:0] = {[str(Path(__file__).parent), os.getcwd()]!r}
        from test_output_vtkhdf import write_case
        w = write_case({str(path)!r}, 2, close=False)
        w.write_histories({{"time": [0.0, 1e-5]}}, units={{"time": "s"}})
        os._exit(3)   # no close, no h5py cleanup: as abrupt as a kill between snapshots
    """)
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert result.returncode == 3, result.stderr
    partial = tmp_path / "case.vtkhdf.partial"
    assert partial.exists() and not path.exists()
    r = vtk_reader(partial)
    assert r.GetNumberOfSteps() == 2
    r.SetStep(1)
    r.Update()
    np.testing.assert_allclose(vtk_to_numpy(r.GetOutput().GetCellData().GetArray("von_mises")),
                               snapshot(1)[1]["von_mises"])
    assert read_result(partial).histories["time"].tolist() == [0.0, 1e-5]


def test_histories_analysis_provenance_round_trip(tmp_path):
    path = tmp_path / "case.vtkhdf"
    w = write_case(path, 1, close=False)
    w.write_histories({"time": np.array([0.0, 1e-5]), "bullet_front_z": np.array([0.0, 0.009])},
                      units={"time": "s", "bullet_front_z": "m"})
    w.write_histories({"time": np.array([0.0, 1e-5, 2e-5]), "bullet_front_z": np.array([0, 0.009, 0.018])},
                      units={"time": "s", "bullet_front_z": "m"})  # rewritten as the run goes on
    w.write_analysis({"channel": {"depth": np.arange(3.0), "radius": np.ones(3)}, "neck_length": 0.1,
                      "definition": "equivalent radius"}, units={"channel/radius": "m", "neck_length": "m"})
    w.write_provenance({"version": "0.1", "git_commit": "abc123", "threads": 4, "timings": {"solve_s": 12.5}})
    w.close()
    res = read_result(path)
    assert res.scene == {"bullet": "7N6", "L": 0.25} and res.effects == {"erosion": True}
    np.testing.assert_allclose(res.histories["bullet_front_z"], [0, 0.009, 0.018])
    assert res.history_units == {"time": "s", "bullet_front_z": "m"}
    np.testing.assert_allclose(res.analysis["channel"]["radius"], 1.0)
    assert res.analysis["neck_length"] == 0.1 and res.analysis["definition"] == "equivalent radius"
    assert res.analysis_units == {"channel/radius": "m", "neck_length": "m"}
    assert res.provenance["version"] == "0.1" and res.provenance["threads"] == 4
    assert res.provenance["timings"] == {"solve_s": 12.5}
    assert res.n_points == NN and res.n_cells == NE and len(res.times) == 1
    assert "material_id" in res.cell_arrays and "displacement" in res.point_arrays


def test_every_history_needs_time_and_units(tmp_path):
    w = write_case(tmp_path / "c.vtkhdf", 1, close=False)
    with pytest.raises(ValueError, match="time"):
        w.write_histories({"z": [0.0]}, units={"z": "m"})
    with pytest.raises(ValueError, match="unit"):
        w.write_histories({"time": [0.0], "z": [0.0]}, units={"time": "s"})
    w.close()


def test_bad_names_and_inconsistent_snapshots_are_refused(tmp_path):
    w = ResultWriter(tmp_path / "c.vtkhdf", NODES, ELEMENTS, MATERIAL)
    point, cell = snapshot(0)
    with pytest.raises(ValueError, match="'/' or '.'"):
        w.append_snapshot(0.0, point, {**cell, "strain.xx": np.zeros(NE)})
    with pytest.raises(ValueError, match="required"):
        w.append_snapshot(0.0, point, {k: v for k, v in cell.items() if k != "alive"})
    w.append_snapshot(0.0, point, cell)
    with pytest.raises(ValueError, match="same arrays"):
        w.append_snapshot(1e-5, point, {k: v for k, v in cell.items() if k != "damage"})
    with pytest.raises(ValueError, match="rows"):
        w.append_snapshot(1e-5, point, {**cell, "pressure": np.zeros(NE + 1)})
    w.close()
