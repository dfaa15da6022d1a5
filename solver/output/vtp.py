"""Browser files: per snapshot a surface `.vtp` and a shot-plane section `.vtp`, plus `manifest.json`.

vtk.js reads only PolyData (no VTKHDF, no .vtu), supports only the zlib compressor and reads Int64 as
32-bit, so files are written with vtkXMLPolyDataWriter, zlib, appended raw binary and Int32 ids.
Everything here is in browser units: points in mm (displaced to the current positions), von Mises in
MPa, times in ms. Files per snapshot::

    surface_0003.vtp   faces belonging to exactly one alive element (block skin, channel wall, bullet)
    section_0003.vtp   the shot plane y = 0 (symmetry plane of half/quarter models)
    manifest.json      times, files, array ranges, bounds, units; rewritten after every snapshot
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Mapping

import numpy as np
# the four classes this module needs, from their own modules: `import vtk` loads every VTK module
# (1.4 s of a case's start on the 2-core VM, against 0.3 s for these)
from vtkmodules.util.numpy_support import numpy_to_vtk
from vtkmodules.vtkCommonCore import vtkPoints
from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData
from vtkmodules.vtkIOXML import vtkXMLPolyDataWriter

from solver.analysis.geometry import detect_symmetry
from solver.output.faces import outer_faces, section_faces

MM_PER_M = 1e3
MPA_PER_PA = 1e-6
MAX_VTKJS_ID = 2**31 - 1


def polydata_from_quads(points: np.ndarray, faces: np.ndarray,
                        cell_arrays: Mapping[str, np.ndarray]) -> vtkPolyData:
    """PolyData of the quads `faces` (indices into `points`); only the points used are kept."""
    used, local = np.unique(faces, return_inverse=True)
    if len(used) > MAX_VTKJS_ID or local.size > MAX_VTKJS_ID:
        raise ValueError("too many points/ids for vtk.js (32-bit ids)")
    pts = vtkPoints()
    pts.SetData(numpy_to_vtk(np.ascontiguousarray(points[used], np.float32), deep=True))
    # 32-bit cell storage makes the XML writer emit Int32 connectivity/offsets (vtk.js-safe).
    offsets = numpy_to_vtk(np.arange(0, 4 * len(faces) + 1, 4, dtype=np.int32), deep=True)
    connectivity = numpy_to_vtk(local.reshape(-1).astype(np.int32), deep=True)
    polys = vtkCellArray()
    polys.SetData(offsets, connectivity)
    poly = vtkPolyData()
    poly.SetPoints(pts)
    poly.SetPolys(polys)
    for set_empty in (poly.SetVerts, poly.SetLines, poly.SetStrips):
        empty = vtkCellArray()
        empty.Use32BitStorage()
        set_empty(empty)
    for name, values in cell_arrays.items():
        arr = numpy_to_vtk(np.ascontiguousarray(values), deep=True)
        arr.SetName(name)
        poly.GetCellData().AddArray(arr)
    return poly


def write_vtp(path: str | os.PathLike, poly: vtkPolyData) -> None:
    """Write `poly` as vtk.js-readable XML PolyData (zlib, appended raw, Int32 ids), atomically."""
    tmp = Path(str(path) + ".tmp")
    writer = vtkXMLPolyDataWriter()
    writer.SetFileName(str(tmp))
    writer.SetInputData(poly)
    writer.SetCompressorTypeToZLib()
    writer.SetDataModeToAppended()
    writer.EncodeAppendedDataOff()
    writer.SetIdTypeToInt32()
    if not writer.Write():
        raise OSError(f"vtkXMLPolyDataWriter failed for {path}")
    os.replace(tmp, path)


class BrowserExporter:
    """Write the browser files of one case, snapshot by snapshot (during the run or afterwards).

    Every alive element is drawn (gelatin and bullet); the `material_id` cell array, with the names in
    the manifest, lets the viewer tell them apart.
    """

    def __init__(self, out_dir: str | os.PathLike, nodes: np.ndarray, elements: np.ndarray,
                 material_id: np.ndarray, symmetry: str | None = None, material_names: Mapping[int, str] | None = None,
                 hidden_faces: np.ndarray | None = None):
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.nodes = np.asarray(nodes, np.float64)
        self.elements = np.asarray(elements)
        self.material_id = np.asarray(material_id, np.int32)
        self.symmetry = symmetry or detect_symmetry(self.nodes)
        self.material_names = {int(k): v for k, v in (material_names or {}).items()}
        self.hidden_faces = hidden_faces      # interior faces of a non-conforming mesh (outer_faces)
        self.snapshots: list[dict] = []
        self.ranges: dict[str, list[float]] = {}
        self.bounds_mm: list[float] | None = None
        self.units: dict[str, str] = {}

    def add_snapshot(self, time_s: float, displacement: np.ndarray, alive: np.ndarray,
                     von_mises_pa: np.ndarray, extra_cell_arrays: Mapping[str, tuple[np.ndarray, str]] | None = None) -> dict:
        """Write surface and section of one snapshot and refresh the manifest; returns the manifest entry.

        `extra_cell_arrays` maps a name to (per-element values, unit), already in browser units.
        """
        index = len(self.snapshots)
        current_mm = (self.nodes + np.asarray(displacement)) * MM_PER_M
        per_element = {
            "von_mises_MPa": (np.asarray(von_mises_pa, np.float32) * MPA_PER_PA, "MPa"),
            "material_id": (self.material_id, "1"),
        }
        for name, (values, unit) in (extra_cell_arrays or {}).items():
            per_element[name] = (np.asarray(values), unit)
        entry = {"index": index, "time_ms": float(time_s) * 1e3, "ranges": {}}
        for kind, (faces, owners) in (("surface", outer_faces(self.elements, alive, self.hidden_faces)),
                                      ("section", section_faces(self.nodes, self.elements, alive))):
            arrays = {name: values[owners] for name, (values, _) in per_element.items()}
            name = f"{kind}_{index:04d}.vtp"
            write_vtp(self.out_dir / name, polydata_from_quads(current_mm, faces, arrays))
            entry[kind] = name
            entry[f"{kind}_cells"] = int(len(faces))
            if kind == "surface" and len(faces):
                self._grow_bounds(current_mm[np.unique(faces)])
        for name, (values, _) in per_element.items():
            alive_values = values[np.asarray(alive, bool)]
            if alive_values.size:
                lo, hi = float(alive_values.min()), float(alive_values.max())
                entry["ranges"][name] = [lo, hi]
                old = self.ranges.get(name, [lo, hi])
                self.ranges[name] = [min(old[0], lo), max(old[1], hi)]
        self.units = {name: unit for name, (_, unit) in per_element.items()}
        self.snapshots.append(entry)
        self._write_manifest()
        return entry

    def _grow_bounds(self, pts_mm: np.ndarray) -> None:
        lo, hi = pts_mm.min(axis=0), pts_mm.max(axis=0)
        if self.bounds_mm is not None:
            old = np.array(self.bounds_mm).reshape(3, 2)
            lo, hi = np.minimum(lo, old[:, 0]), np.maximum(hi, old[:, 1])
        self.bounds_mm = [float(v) for pair in zip(lo, hi) for v in pair]

    def manifest(self) -> dict:
        return {
            "format": "woundsim-browser-1",
            "units": {"length": "mm", "time": "ms", "von_mises_MPa": "MPa"},
            "symmetry": self.symmetry,  # the viewer mirrors half/quarter models across y=0 (and x=0)
            "shot_line": {"axis": "z", "direction": "+z", "front_face_z_mm": 0.0},
            "bounds_mm": self.bounds_mm,  # [xmin, xmax, ymin, ymax, zmin, zmax] over all snapshots
            "times_ms": [s["time_ms"] for s in self.snapshots],
            "snapshots": self.snapshots,
            "cell_arrays": {name: {"units": self.units[name], "min": lo, "max": hi}
                            for name, (lo, hi) in self.ranges.items()},
            "materials": {str(k): v for k, v in self.material_names.items()},
        }

    def _write_manifest(self) -> None:
        path = self.out_dir / "manifest.json"
        tmp = path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(self.manifest(), indent=1))
        os.replace(tmp, path)  # the browser may poll the manifest while the run goes on


def export_browser_files(result_path: str | os.PathLike, out_dir: str | os.PathLike,
                         steps: list[int] | None = None) -> Path:
    """Write the browser files of a finished (or .partial) VTKHDF result; returns the manifest path."""
    import h5py

    from solver.output.vtkhdf import read_mesh, read_snapshot

    nodes, elements, material_id = read_mesh(result_path)
    exporter = BrowserExporter(out_dir, nodes, elements, material_id)
    with h5py.File(result_path, "r") as f:
        n_steps = int(f["VTKHDF/Steps"].attrs["NSteps"])
    for step in (range(n_steps) if steps is None else steps):
        time_s, point_arrays, cell_arrays = read_snapshot(result_path, step)
        exporter.add_snapshot(time_s, point_arrays["displacement"], cell_arrays["alive"].astype(bool),
                              cell_arrays["von_mises"])
    return Path(out_dir) / "manifest.json"
