"""Reading and writing hex meshes through meshio (VTU, XDMF, Gmsh, Abaqus, Exodus, ...).

Regions: read from the first integer cell-data array among :data:`REGION_KEYS`. Region names
come, in order, from our own ``region:<name>`` indicator arrays, from Gmsh physical names
(``field_data``), else ``region_<id>``. Sets: meshio ``point_sets`` / ``cell_sets`` where the
format has them, and our ``node_set:<name>`` / ``element_set:<name>`` indicator arrays
(which is how :func:`write_hex_mesh` stores them, since VTU has no sets).
"""

from __future__ import annotations

import os
from typing import Iterable

import meshio
import numpy as np

from .hexmesh import HexMesh, MeshError

REGION_KEYS = ("material", "region", "gmsh:physical", "CellEntityIds")
_REGION_MASK = "region:"
_NODE_SET = "node_set:"
_ELEMENT_SET = "element_set:"


def read_hex_mesh(
    path: str | os.PathLike, scale: float = 1.0, skip_cell_types: Iterable[str] = ()
) -> HexMesh:
    """Read a hexahedral mesh, multiply coordinates by ``scale`` (e.g. 1e-3 for mm), validate.

    Only ``hexahedron`` cells are accepted; other cell types raise :class:`MeshError` naming
    them, unless listed in ``skip_cell_types`` (e.g. ``("quad", "line")`` for Gmsh files
    that also carry boundary elements).
    """
    m = meshio.read(path)
    skip = set(skip_cell_types)
    others = sorted({b.type for b in m.cells if b.type != "hexahedron" and b.type not in skip})
    if others:
        raise MeshError(f"{path}: only hexahedron cells are supported, found {others}")
    hex_blocks = [i for i, b in enumerate(m.cells) if b.type == "hexahedron"]
    if not hex_blocks:
        raise MeshError(f"{path}: no hexahedron cells")

    elements = np.vstack([m.cells[i].data for i in hex_blocks])
    cell_data = {
        k: np.concatenate([np.asarray(v[i]) for i in hex_blocks]) for k, v in m.cell_data.items()
    }
    region_ids, region_names = _read_regions(cell_data, m.field_data)
    mesh = HexMesh(
        nodes=np.asarray(m.points, dtype=np.float64)[:, :3] * scale,
        elements=elements,
        element_region=region_ids,
        region_names=region_names,
        node_sets=_read_node_sets(m),
        element_sets=_read_element_sets(m, cell_data, hex_blocks),
    )
    return mesh.validate()


def _read_regions(cell_data: dict, field_data: dict) -> tuple[np.ndarray | None, list[str]]:
    """Region index per element and the region names (None, one region if there is no data)."""
    key = next((k for k in REGION_KEYS if k in cell_data), None)
    if key is None:
        masks = {
            k[len(_REGION_MASK):]: v for k, v in cell_data.items() if k.startswith(_REGION_MASK)
        }
        if not masks:
            return None, ["region_0"]
        labels = np.zeros(len(next(iter(masks.values()))), dtype=np.int32)
        for i, mask in enumerate(masks.values()):
            labels[np.asarray(mask) != 0] = i
        return labels, list(masks)

    labels = np.asarray(cell_data[key]).reshape(-1)
    if not np.issubdtype(labels.dtype, np.integer):
        if not np.all(labels == np.round(labels)):
            raise MeshError(f"cell data {key!r} holds non-integer region ids")
        labels = labels.astype(np.int64)
    ids = np.unique(labels)
    names = [_region_name(int(i), labels, cell_data, field_data) for i in ids]
    return np.searchsorted(ids, labels).astype(np.int32), names


def _region_name(region_id: int, labels, cell_data: dict, field_data: dict) -> str:
    is_region = labels == region_id
    for k, mask in cell_data.items():
        if k.startswith(_REGION_MASK) and np.array_equal(np.asarray(mask) != 0, is_region):
            return k[len(_REGION_MASK):]
    for name, (tag, dim) in ((n, v[:2]) for n, v in field_data.items() if len(v) >= 2):
        if int(tag) == region_id and int(dim) == 3:
            return name
    return f"region_{region_id}"


def _read_node_sets(m: meshio.Mesh) -> dict[str, np.ndarray]:
    sets = {name: np.asarray(idx).reshape(-1) for name, idx in m.point_sets.items()}
    for k, v in m.point_data.items():
        if k.startswith(_NODE_SET):
            sets[k[len(_NODE_SET):]] = np.flatnonzero(np.asarray(v) != 0)
    return sets


def _read_element_sets(m: meshio.Mesh, cell_data: dict, hex_blocks: list[int]) -> dict:
    # meshio cell_sets index cells block by block; renumber into the stacked hex array.
    offsets = np.cumsum([0] + [len(m.cells[i].data) for i in hex_blocks])
    sets = {}
    for name, per_block in m.cell_sets.items():
        parts = [
            np.asarray(per_block[b]).reshape(-1) + offsets[pos]
            for pos, b in enumerate(hex_blocks)
            if b < len(per_block) and per_block[b] is not None
        ]
        sets[name] = np.concatenate(parts) if parts else np.empty(0, np.int32)
    for k, v in cell_data.items():
        if k.startswith(_ELEMENT_SET):
            sets[k[len(_ELEMENT_SET):]] = np.flatnonzero(np.asarray(v) != 0)
    return sets


def write_hex_mesh(path: str | os.PathLike, mesh: HexMesh, **meshio_kwargs) -> None:
    """Write ``mesh`` with meshio (format from the file extension).

    Cell data: ``region`` (int32 index into the region names) and one ``region:<name>``
    indicator per region, so names survive formats without string metadata; node and element
    sets as ``node_set:<name>`` / ``element_set:<name>`` indicator arrays (uint8).
    """
    cell_data = {"region": [mesh.element_region.astype(np.int32)]}
    for i, name in enumerate(mesh.region_names):
        cell_data[_REGION_MASK + name] = [(mesh.element_region == i).astype(np.uint8)]
    for name, idx in mesh.element_sets.items():
        mask = np.zeros(mesh.n_elements, dtype=np.uint8)
        mask[idx] = 1
        cell_data[_ELEMENT_SET + name] = [mask]
    point_data = {}
    for name, idx in mesh.node_sets.items():
        mask = np.zeros(mesh.n_nodes, dtype=np.uint8)
        mask[idx] = 1
        point_data[_NODE_SET + name] = mask
    meshio.Mesh(
        points=mesh.nodes,
        cells=[("hexahedron", mesh.elements)],
        point_data=point_data,
        cell_data=cell_data,
    ).write(path, **meshio_kwargs)
