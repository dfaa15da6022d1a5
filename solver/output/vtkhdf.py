"""Result file: one temporal VTKHDF UnstructuredGrid per case, written with h5py as the run goes.

Layout (VTKHDF 2.2, read by vtkHDFReader in VTK >= 9.3 / ParaView >= 5.12)::

    /VTKHDF                      attrs Version=[2,2], Type="UnstructuredGrid"
        Points, Types, Connectivity, Offsets     the mesh, stored once
        NumberOfPoints/Cells/ConnectivityIds     one entry per step (the mesh never changes)
        PointData/<name>  (nsteps*nn, 3|...)     appended per snapshot (displacement, velocity, ...)
        CellData/<name>   (nsteps*ne, ...)       appended per snapshot (von_mises, pressure, ...)
        CellData/material_id (ne,)               static: stored once, every step points at offset 0
        Steps                                    attr NSteps; Values (time, s) and the offsets
    /woundsim/scene, /woundsim/effects           JSON strings
    /woundsim/histories/<name>                   1-D, attr units; must include "time" [s]
    /woundsim/analysis/...                       nested groups of datasets, attr units
    /woundsim/provenance                         attributes (version, git commit, threads, timings)

Crash safety: a snapshot first appends the data, then extends every Steps dataset, and only then raises
the `NSteps` attribute, and the file is flushed. A process killed *between* snapshots therefore leaves a
`<final>.partial` file that vtkHDFReader opens with the snapshots written so far. HDF5 is not journaled,
so a kill *during* a write can still damage the file; the write is short next to the time between
snapshots. `close()` renames `<final>.partial` to `<final>` atomically (os.replace).
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import h5py
import numpy as np

VTK_HEXAHEDRON = 12
# the least a snapshot must carry to be drawn; the scene's `outputs.fields` may add velocity,
# pressure and plastic strain (issue #7: only the fields a scene requests are written)
REQUIRED_POINT_ARRAYS = ("displacement",)
REQUIRED_CELL_ARRAYS = ("von_mises", "alive")
STATIC_CELL_ARRAYS = ("material_id",)
DEFAULT_UNITS = {
    "displacement": "m", "velocity": "m/s", "von_mises": "Pa", "pressure": "Pa",
    "plastic_strain": "1", "alive": "1", "material_id": "1",
}
CHUNK_ROWS = 65536  # ~0.75 MB chunks for (n,3) float32: big enough to write fast, small enough to cache


def _check_array_name(name: str) -> None:
    # VTKHDF maps array names to HDF5 paths; '/' would create groups and '.' is refused by the reader.
    if not name or "/" in name or "." in name:
        raise ValueError(f"array name {name!r} may not be empty or contain '/' or '.'")


def _as_json_text(value: Any) -> str:
    return value if isinstance(value, str) else json.dumps(value, sort_keys=True, default=str)


def _growable(group: h5py.Group, name: str, dtype, row_shape=(), chunk_rows=CHUNK_ROWS,
              compression: str | None = None) -> h5py.Dataset:
    return group.create_dataset(
        name, shape=(0, *row_shape), maxshape=(None, *row_shape), dtype=dtype,
        chunks=(chunk_rows, *row_shape), compression=compression,
        shuffle=compression is not None)


def _append(dataset: h5py.Dataset, rows: np.ndarray) -> None:
    start = dataset.shape[0]
    dataset.resize(start + rows.shape[0], axis=0)
    dataset[start:] = rows


class ResultWriter:
    """Write one case's result file snapshot by snapshot.

    >>> w = ResultWriter("case.vtkhdf", nodes, elements, material_id, scene_json=scene)
    >>> w.append_snapshot(t, point_arrays={"displacement": u, "velocity": v},
    ...                   cell_arrays={"von_mises": s, "pressure": p, "plastic_strain": e, "alive": a})
    >>> w.write_histories({"time": t, "bullet_front_z": z}, units={"time": "s", "bullet_front_z": "m"})
    >>> w.close()            # case.vtkhdf.partial -> case.vtkhdf

    Floating arrays are stored as `float_dtype` (float32 by default: halves the file, and 7 digits are
    plenty for plotting); integer and boolean arrays keep an integer type. The set of arrays is fixed by
    the first snapshot, because every VTKHDF step must carry the same arrays.
    """

    def __init__(self, path: str | os.PathLike, nodes: np.ndarray, elements: np.ndarray,
                 material_id: np.ndarray, *, scene_json: Any = None, effects: Any = None,
                 float_dtype: str = "f4", compression: str | None = "gzip",
                 units: Mapping[str, str] | None = None):
        nodes = np.asarray(nodes, dtype=np.float64)
        elements = np.asarray(elements)
        material_id = np.asarray(material_id)
        if nodes.ndim != 2 or nodes.shape[1] != 3:
            raise ValueError(f"nodes must be (nn, 3), got {nodes.shape}")
        if elements.ndim != 2 or elements.shape[1] != 8:
            raise ValueError(f"elements must be (ne, 8) hexahedra, got {elements.shape}")
        if material_id.shape != (elements.shape[0],):
            raise ValueError(f"material_id must be (ne,), got {material_id.shape}")
        self.final_path = Path(path)
        self.partial_path = self.final_path.with_name(self.final_path.name + ".partial")
        self.n_points, self.n_cells = nodes.shape[0], elements.shape[0]
        self.float_dtype = np.dtype(float_dtype)
        self.compression = compression
        self.units = {**DEFAULT_UNITS, **(units or {})}
        self.n_steps = 0
        self._point_names: list[str] | None = None
        self._cell_names: list[str] | None = None

        self._file = h5py.File(self.partial_path, "w")
        self._write_mesh(nodes, elements, material_id)
        ws = self._file.create_group("woundsim")
        for name, value in (("scene", scene_json), ("effects", effects)):
            if value is not None:
                ws.create_dataset(name, data=_as_json_text(value), dtype=h5py.string_dtype())
        self._file.flush()

    # -- mesh and step bookkeeping --------------------------------------------------------------
    def _write_mesh(self, nodes, elements, material_id) -> None:
        g = self._file.create_group("VTKHDF")
        g.attrs["Version"] = np.array([2, 2], dtype=np.int64)
        kind = b"UnstructuredGrid"
        g.attrs.create("Type", kind, dtype=h5py.string_dtype("ascii", len(kind)))
        comp = dict(compression=self.compression) if self.compression else {}
        g.create_dataset("Points", data=nodes, **comp)
        g.create_dataset("Types", data=np.full(self.n_cells, VTK_HEXAHEDRON, np.uint8), **comp)
        g.create_dataset("Connectivity", data=elements.astype(np.int64).ravel(), **comp)
        g.create_dataset("Offsets", data=np.arange(0, 8 * self.n_cells + 1, 8, dtype=np.int64), **comp)
        for name in ("NumberOfPoints", "NumberOfCells", "NumberOfConnectivityIds"):
            _growable(g, name, np.int64, chunk_rows=1024)
        g.create_group("PointData")
        cd = g.create_group("CellData")
        static = cd.create_dataset("material_id", data=material_id.astype(np.int32), **comp)
        static.attrs["units"] = self.units["material_id"]

        s = g.create_group("Steps")
        s.attrs["NSteps"] = np.int64(0)
        _growable(s, "Values", np.float64, chunk_rows=1024)
        for name in ("PartOffsets", "NumberOfParts", "PointOffsets"):
            _growable(s, name, np.int64, chunk_rows=1024)
        for name in ("CellOffsets", "ConnectivityIdOffsets"):
            _growable(s, name, np.int64, row_shape=(1,), chunk_rows=1024)
        s.create_group("PointDataOffsets")
        cdo = s.create_group("CellDataOffsets")
        _growable(cdo, "material_id", np.int64, chunk_rows=1024)

    def _prepare(self, name: str, values, n_rows: int) -> np.ndarray:
        _check_array_name(name)
        a = np.asarray(values)
        if a.shape[0] != n_rows:
            raise ValueError(f"array {name!r} has {a.shape[0]} rows, expected {n_rows}")
        if a.dtype == bool:
            return a.astype(np.uint8)  # HDF5 has no bool; VTK reads uint8 fine
        if np.issubdtype(a.dtype, np.floating):
            return a.astype(self.float_dtype, copy=False)
        return a

    def _create_arrays(self, group: str, arrays: dict[str, np.ndarray], n_rows: int) -> list[str]:
        data = self._file[f"VTKHDF/{group}"]
        offsets = self._file[f"VTKHDF/Steps/{group}Offsets"]
        for name, a in arrays.items():
            if name in data:
                raise ValueError(f"array {name!r} is reserved (static) and cannot be passed per snapshot")
            ds = _growable(data, name, a.dtype, a.shape[1:], min(CHUNK_ROWS, n_rows), self.compression)
            ds.attrs["units"] = self.units.get(name, "")
            _growable(offsets, name, np.int64, chunk_rows=1024)
        return list(arrays)

    def append_snapshot(self, time_s: float, point_arrays: Mapping[str, np.ndarray],
                        cell_arrays: Mapping[str, np.ndarray]) -> int:
        """Append one snapshot (time in s); returns its step index. The file is flushed afterwards."""
        points = {k: self._prepare(k, v, self.n_points) for k, v in point_arrays.items()}
        cells = {k: self._prepare(k, v, self.n_cells) for k, v in cell_arrays.items()}
        if self._point_names is None:
            missing = [n for n in REQUIRED_POINT_ARRAYS if n not in points]
            missing += [n for n in REQUIRED_CELL_ARRAYS if n not in cells]
            if missing:
                raise ValueError(f"first snapshot lacks required arrays: {missing}")
            self._point_names = self._create_arrays("PointData", points, self.n_points)
            self._cell_names = self._create_arrays("CellData", cells, self.n_cells)
        if set(points) != set(self._point_names) or set(cells) != set(self._cell_names):
            raise ValueError("every snapshot must pass the same arrays as the first one "
                             f"(points {self._point_names}, cells {self._cell_names})")
        if self.n_steps and time_s < self._file["VTKHDF/Steps/Values"][-1]:
            raise ValueError("snapshot times must not decrease")

        g = self._file["VTKHDF"]
        s = g["Steps"]
        step = self.n_steps
        # 1) the data itself
        for name, a in points.items():
            _append(g["PointData"][name], a)
        for name, a in cells.items():
            _append(g["CellData"][name], a)
        # 2) the step's offsets: mesh reused (offset 0), arrays at step * rows, static arrays at 0
        one = np.ones(1, np.int64)
        zero = np.zeros(1, np.int64)
        _append(g["NumberOfPoints"], one * self.n_points)
        _append(g["NumberOfCells"], one * self.n_cells)
        _append(g["NumberOfConnectivityIds"], one * 8 * self.n_cells)
        for name in ("PartOffsets", "PointOffsets"):
            _append(s[name], zero)
        _append(s["NumberOfParts"], one)
        for name in ("CellOffsets", "ConnectivityIdOffsets"):
            _append(s[name], np.zeros((1, 1), np.int64))
        for name in points:
            _append(s["PointDataOffsets"][name], one * step * self.n_points)
        for name in cells:
            _append(s["CellDataOffsets"][name], one * step * self.n_cells)
        _append(s["CellDataOffsets"]["material_id"], zero)
        _append(s["Values"], np.array([time_s], np.float64))
        # 3) only now does the reader see the new step
        s.attrs["NSteps"] = np.int64(step + 1)
        self.n_steps = step + 1
        self._file.flush()
        return step

    # -- our own groups -------------------------------------------------------------------------
    def write_histories(self, histories: Mapping[str, np.ndarray], units: Mapping[str, str]) -> None:
        """Write (or overwrite) 1-D time histories under /woundsim/histories.

        `histories` must contain "time" [s]; every array must have its length and a unit in `units`.
        May be called repeatedly during the run so that a crashed run keeps its histories.
        """
        if "time" not in histories:
            raise ValueError("histories must include 'time' (s)")
        n = len(histories["time"])
        group = self._file.require_group("woundsim/histories")
        for name, values in histories.items():
            _check_array_name(name)
            a = np.asarray(values)
            if a.ndim != 1 or a.shape[0] != n:
                raise ValueError(f"history {name!r} must be 1-D with {n} samples, got {a.shape}")
            if name not in units:
                raise ValueError(f"history {name!r} has no unit")
            if name in group:
                del group[name]
            group.create_dataset(name, data=a).attrs["units"] = units[name]
        self._file.flush()

    def write_analysis(self, analysis: Mapping[str, Any], units: Mapping[str, str] | None = None) -> None:
        """Write nested dicts of arrays/scalars/strings under /woundsim/analysis.

        `units` maps slash-joined paths (e.g. "channel/radius") to unit strings, stored as attributes.
        Strings and dicts-of-non-arrays that are not numeric are stored as JSON/str datasets.
        """
        units = dict(units or {})
        root = self._file.require_group("woundsim/analysis")

        def write(group: h5py.Group, mapping: Mapping[str, Any], prefix: str) -> None:
            for key, value in mapping.items():
                _check_array_name(key)
                path = f"{prefix}{key}"
                if key in group:
                    del group[key]
                if isinstance(value, Mapping):
                    write(group.create_group(key), value, path + "/")
                    continue
                if value is None:
                    value = np.nan
                if isinstance(value, str):
                    ds = group.create_dataset(key, data=value, dtype=h5py.string_dtype())
                else:
                    ds = group.create_dataset(key, data=np.asarray(value))
                if path in units:
                    ds.attrs["units"] = units[path]

        write(root, analysis, "")
        self._file.flush()

    def write_provenance(self, provenance: Mapping[str, Any]) -> None:
        """Store provenance as attributes of /woundsim/provenance; nested values become JSON strings."""
        group = self._file.require_group("woundsim/provenance")
        for key, value in provenance.items():
            if isinstance(value, (str, int, float, np.number, bool, np.bool_)):
                group.attrs[key] = value
            else:
                group.attrs[key] = json.dumps(value, sort_keys=True, default=str)
        self._file.flush()

    def close(self) -> Path:
        """Close the file and atomically rename `<final>.partial` to `<final>`; returns the final path."""
        if self._file.id.valid:
            self._file.close()
            os.replace(self.partial_path, self.final_path)
        return self.final_path

    def __enter__(self) -> "ResultWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        # On an exception keep the .partial file (it is readable) and do not pretend the run finished.
        if exc_type is None:
            self.close()
        elif self._file.id.valid:
            self._file.close()


# -- reading back ---------------------------------------------------------------------------------
@dataclass
class ResultData:
    """What the CLI report needs from a result file (all SI)."""
    path: Path
    times: np.ndarray
    n_points: int
    n_cells: int
    point_arrays: list[str]
    cell_arrays: list[str]
    scene: Any = None
    effects: Any = None
    histories: dict[str, np.ndarray] = field(default_factory=dict)
    history_units: dict[str, str] = field(default_factory=dict)
    analysis: dict[str, Any] = field(default_factory=dict)
    analysis_units: dict[str, str] = field(default_factory=dict)
    provenance: dict[str, Any] = field(default_factory=dict)


def _decode(value: Any) -> Any:
    if isinstance(value, bytes):
        value = value.decode()
    if isinstance(value, str) and value[:1] in "{[":  # only our JSON blobs; "0.1" stays a string
        try:
            return json.loads(value)
        except ValueError:
            return value
    if isinstance(value, np.generic):
        return value.item()
    return value


def _read_group(group: h5py.Group, prefix: str, units: dict[str, str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, item in group.items():
        if isinstance(item, h5py.Group):
            out[key] = _read_group(item, f"{prefix}{key}/", units)
        else:
            out[key] = _decode(item[()]) if item.shape == () else item[()]
            if "units" in item.attrs:
                units[f"{prefix}{key}"] = _decode(item.attrs["units"])
    return out


def read_result(path: str | os.PathLike) -> ResultData:
    """Read histories, analysis, scene, effects and provenance (not the big field arrays)."""
    with h5py.File(path, "r") as f:
        steps = f["VTKHDF/Steps"]
        n_steps = int(steps.attrs["NSteps"])
        ws = f.get("woundsim", {})
        data = ResultData(
            path=Path(path), times=steps["Values"][:n_steps],
            n_points=f["VTKHDF/Points"].shape[0], n_cells=f["VTKHDF/Types"].shape[0],
            point_arrays=sorted(f["VTKHDF/PointData"]), cell_arrays=sorted(f["VTKHDF/CellData"]))
        for name in ("scene", "effects"):
            if name in ws:
                setattr(data, name, _decode(ws[name][()]))
        if "histories" in ws:
            data.histories = _read_group(ws["histories"], "", data.history_units)
        if "analysis" in ws:
            data.analysis = _read_group(ws["analysis"], "", data.analysis_units)
        if "provenance" in ws:
            data.provenance = {k: _decode(v) for k, v in ws["provenance"].attrs.items()}
    return data


def read_mesh(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reference nodes (nn,3) float64, elements (ne,8) int32 and material_id (ne,) from a result file."""
    with h5py.File(path, "r") as f:
        g = f["VTKHDF"]
        nodes = g["Points"][:]
        elements = g["Connectivity"][:].reshape(-1, 8).astype(np.int32)
        return nodes, elements, g["CellData/material_id"][:]


def read_snapshot(path: str | os.PathLike, step: int) -> tuple[float, dict[str, np.ndarray], dict[str, np.ndarray]]:
    """(time_s, point_arrays, cell_arrays) of one step, read through the Steps offsets."""
    with h5py.File(path, "r") as f:
        g = f["VTKHDF"]
        s = g["Steps"]
        n_steps = int(s.attrs["NSteps"])
        if not 0 <= step < n_steps:
            raise IndexError(f"step {step} not in [0, {n_steps})")
        nn, ne = g["Points"].shape[0], g["Types"].shape[0]

        def block(kind: str, n: int) -> dict[str, np.ndarray]:
            out = {}
            for name, ds in g[kind].items():
                start = int(s[f"{kind}Offsets"][name][step])
                out[name] = ds[start:start + n]
            return out

        return float(s["Values"][step]), block("PointData", nn), block("CellData", ne)
