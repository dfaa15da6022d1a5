"""Hexahedral meshes for woundsim: the container, generators and file I/O.

Pure numpy; SI units; the shot line is the z axis and the bullet travels in +z.
See :mod:`solver.mesh.hexmesh` for the node-ordering and face conventions.
"""

from .block import (
    box,
    estimate_block_counts,
    graded_block,
    graded_cell_runs,
    runs_to_coordinates,
    structured_hex_mesh,
)
from .hexmesh import FACE_NODES, BoundaryFaces, HexMesh, MeshError
from .io import read_hex_mesh, write_hex_mesh
from .revolve import Layer, Segment, cut_to_symmetry, cylinder, revolve, sphere

__all__ = [
    "FACE_NODES",
    "BoundaryFaces",
    "HexMesh",
    "Layer",
    "MeshError",
    "Segment",
    "box",
    "cut_to_symmetry",
    "cylinder",
    "estimate_block_counts",
    "graded_block",
    "graded_cell_runs",
    "read_hex_mesh",
    "revolve",
    "runs_to_coordinates",
    "sphere",
    "structured_hex_mesh",
    "write_hex_mesh",
]
