"""Every face of every element, built once at start-up, switched on by erosion.

OpenRadioss TYPE25 with solid erosion (starter i25surfi.F / engine check_surface_state.F) puts
*all* solid faces into the contact surface at start-up: a face is active when exactly one of its
two elements is alive, so interior faces switch on as the channel erodes, with no reallocation
during the run. Each face stores its two elements; its node order is outward for the first
element (`owner`), and the kernel reverses the normal when only the second (`other`) is alive.
Each face also keeps the opposite face of each of its elements (`opposite`): the contact search
measures the element's thickness behind the face with it, so that a node that came in through the
element's far side is not taken for one that penetrated this face.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from solver.mesh.hexmesh import FACE_NODES

RIGID_OWNER = -2      # a face of a rigid body's surface: always active, owner not an element
OPPOSITE_FACE = np.array([1, 0, 4, 5, 2, 3])     # local face opposite each FACE_NODES face


@dataclass
class FaceTable:
    nodes: np.ndarray     # (nf, 4) int32, outward for `owner`
    owner: np.ndarray     # (nf,) int32 element, or RIGID_OWNER
    other: np.ndarray     # (nf,) int32 element on the other side, -1 on the boundary
    body: np.ndarray      # (nf,) int32 body id (0 gelatin, 1.. projectile parts)
    opposite: np.ndarray | None = None   # (nf, 2, 4) int32 opposite face in owner / other, -1: none

    def __post_init__(self):
        if self.opposite is None:
            self.opposite = np.full((self.nodes.shape[0], 2, 4), -1, np.int32)

    @property
    def n_faces(self) -> int:
        return self.nodes.shape[0]

    def subset(self, keep: np.ndarray) -> "FaceTable":
        return FaceTable(self.nodes[keep], self.owner[keep], self.other[keep], self.body[keep], self.opposite[keep])

    def kernel_nodes(self) -> np.ndarray:
        """(nf, 12) int32 for the contact kernels: the face's 4 nodes, then the opposite face in
        the owner, then in the other element (-1 where there is none). The kernels read the
        first 4 columns as the face and the others only to measure the element's thickness."""
        return np.ascontiguousarray(np.hstack([self.nodes, self.opposite[:, 0], self.opposite[:, 1]]), dtype=np.int32)


def all_element_faces(elements: np.ndarray, element_body: np.ndarray) -> FaceTable:
    """Unique faces of the given hexes with their one or two elements (vectorised)."""
    n_elements = elements.shape[0]
    quads = elements[:, FACE_NODES].reshape(-1, 4)                 # 6 per element, outward
    opposite_quads = elements[:, FACE_NODES[OPPOSITE_FACE]].reshape(-1, 4)
    key = np.sort(quads, axis=1).astype(np.int64)
    high = (key[:, 0] << 32) | key[:, 1]
    low = (key[:, 2] << 32) | key[:, 3]
    order = np.lexsort((low, high))
    high, low = high[order], low[order]
    starts = np.ones(len(order), dtype=bool)
    starts[1:] = (high[1:] != high[:-1]) | (low[1:] != low[:-1])
    first = order[starts]                                          # one row per unique face
    group = np.cumsum(starts) - 1
    second = np.full(len(first), -1, dtype=np.int64)
    duplicate = ~starts
    second[group[duplicate]] = order[duplicate]
    owner = (first // 6).astype(np.int32)
    other = np.where(second >= 0, second // 6, -1).astype(np.int32)
    keep = np.argsort(first, kind="stable")                        # deterministic, mesh order
    face_nodes = np.ascontiguousarray(quads[first[keep]], dtype=np.int32)
    owner, other = owner[keep], other[keep]
    body = element_body[owner].astype(np.int32)
    opposite = np.full((len(keep), 2, 4), -1, np.int32)
    opposite[:, 0] = opposite_quads[first[keep]]
    second_kept = second[keep]
    has_other = second_kept >= 0
    opposite[has_other, 1] = opposite_quads[second_kept[has_other]]
    if n_elements and (other >= 0).any():
        mixed = other >= 0
        if (element_body[other[mixed]] != body[mixed]).any():
            raise ValueError("two bodies share a face: bodies must meet through contact, not shared nodes")
    return FaceTable(face_nodes, owner, other, body, opposite)


def rigid_surface_faces(quads: np.ndarray, body: int) -> FaceTable:
    n = quads.shape[0]
    return FaceTable(np.ascontiguousarray(quads, dtype=np.int32), np.full(n, RIGID_OWNER, np.int32),
                     np.full(n, -1, np.int32), np.full(n, body, np.int32))


def concatenate(tables: list[FaceTable]) -> FaceTable:
    return FaceTable(np.concatenate([t.nodes for t in tables]).astype(np.int32),
                     np.concatenate([t.owner for t in tables]).astype(np.int32),
                     np.concatenate([t.other for t in tables]).astype(np.int32),
                     np.concatenate([t.body for t in tables]).astype(np.int32),
                     np.concatenate([t.opposite for t in tables]).astype(np.int32))
