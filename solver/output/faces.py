"""Face topology of hexahedral meshes: the outer skin of the alive elements and the shot-plane section.

Vectorised with sorted face keys (no Python loops over elements), so it handles 10^6 elements in seconds.
"""
from __future__ import annotations

import numpy as np

from solver.mesh.hexmesh import FACE_NODES as HEX_FACES, boundary_face_index  # outward-wound local faces


def _faces_of(elements: np.ndarray, element_ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All faces of the given elements: (6k, 4) node ids and the (6k,) owning element ids."""
    faces = elements[element_ids][:, HEX_FACES].reshape(-1, 4)
    owners = np.repeat(element_ids, 6)
    return faces, owners


def outer_faces(elements: np.ndarray, alive: np.ndarray | None = None,
                hidden: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Faces that belong to exactly one alive element: the skin of the alive part of the mesh.

    Returns (faces (nf, 4) in outward order, owner element index (nf,)). An eroded element opens the
    faces of its alive neighbours, so the wound channel wall is part of this skin. `hidden` (nh, 4):
    faces left out although they have one element, the interior interfaces of a non-conforming mesh
    (solver.mesh.hexmesh.NodeTies.hidden_faces; their neighbour across is split differently).
    """
    ids = np.arange(len(elements)) if alive is None else np.flatnonzero(np.asarray(alive, bool))
    faces, owners = _faces_of(np.asarray(elements, np.int64), ids)
    if len(faces) == 0:
        return faces.reshape(0, 4), owners
    keep = boundary_face_index(faces)   # element order: neighbouring faces stay together on disk
    if hidden is not None and len(hidden):
        keep = keep[~_in_face_set(faces[keep], np.asarray(hidden, np.int64))]
    return faces[keep], owners[keep]


def _in_face_set(faces: np.ndarray, face_set: np.ndarray) -> np.ndarray:
    """Mask of the faces whose four nodes (in any order) are those of a face in face_set."""
    def keys(q):
        k = np.sort(q, axis=1)
        return np.rec.fromarrays([k[:, 0], k[:, 1], k[:, 2], k[:, 3]])
    return np.isin(keys(faces), keys(face_set))


def section_faces(reference_nodes: np.ndarray, elements: np.ndarray, alive: np.ndarray | None = None,
                  plane_y: float = 0.0, rel_tol: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """Faces of alive elements lying in the plane y = plane_y, taken from the elements on the y > plane side.

    For half and quarter models this is the y = 0 symmetry plane; for a full model it is the node plane
    y = 0 seen from its y > 0 side (one face per position, no duplicates). Uses reference coordinates,
    so the section follows the material as it deforms. Returns (faces (nf, 4), owner element (nf,)).
    """
    elements = np.asarray(elements, np.int64)
    ids = np.arange(len(elements)) if alive is None else np.flatnonzero(np.asarray(alive, bool))
    tol = rel_tol * float(np.ptp(reference_nodes, axis=0).max() or 1.0)
    on_plane = np.abs(reference_nodes[:, 1] - plane_y) <= tol
    faces, owners = _faces_of(elements, ids)
    in_plane = on_plane[faces].all(axis=1)
    centroid_y = reference_nodes[elements[owners[in_plane]], 1].mean(axis=1)
    faces, owners = faces[in_plane], owners[in_plane]
    above = centroid_y > plane_y
    return faces[above], owners[above]
