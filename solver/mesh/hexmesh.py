"""The hexahedral mesh container shared by every mesh generator and the model builder.

Conventions (the solver kernel relies on them):

* SI units, float64 nodes ``(nn, 3)`` C-contiguous, int32 connectivity ``(ne, 8)``.
* Node order is VTK_HEXAHEDRON / LS-DYNA: nodes 0-1-2-3 form the bottom face, counter-clockwise
  seen from the top (the side of 4-7); 4-7 is the top face, node ``i + 4`` above node ``i``.
  This ordering has a positive volume.
* Local faces are numbered as in LS-DYNA: 0 bottom (0-1-2-3), 1 top (4-5-6-7), 2 (0-1-5-4),
  3 (1-2-6-5), 4 (2-3-7-6), 5 (3-0-4-7). :data:`FACE_NODES` lists them *wound so that the
  right-hand normal points out of the element*: face 0 is therefore stored as 0-3-2-1 (the
  same four nodes as 0-1-2-3, traversed the other way round).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterator, NamedTuple

import numpy as np

# Outward-wound local faces (see the module docstring for why face 0 reads 0-3-2-1).
FACE_NODES = np.array(
    [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]],
    dtype=np.int64,
)

# For each corner: the three nodes joined to it by an edge, ordered so that the corner
# tetrahedron (corner, a, b, c) has a positive signed volume in an undistorted hex. The sign
# of these 8 volumes is the sign of the Jacobian of the trilinear map at the corners.
CORNER_NEIGHBOURS = np.array(
    [[1, 3, 4], [2, 0, 5], [3, 1, 6], [0, 2, 7], [7, 5, 0], [4, 6, 1], [5, 7, 2], [6, 4, 3]],
    dtype=np.int64,
)

# Elements handled per chunk in the geometric loops: keeps the (chunk, 8, 3) gather near
# 50 MB on 10^6-element meshes instead of a few hundred MB.
_CHUNK = 1 << 18


def boundary_face_index(quads: np.ndarray) -> np.ndarray:
    """Indices (ascending) of the quads whose node set appears exactly once in `quads`.

    Vectorised: each face gets a key of its 4 sorted node indices, held exactly by two int64
    keys; one lexsort brings equal keys together. Faces shared by three or more elements
    (non-manifold) count as interior."""
    key = np.sort(quads, axis=1).astype(np.int64)
    high = (key[:, 0] << 32) | key[:, 1]
    low = (key[:, 2] << 32) | key[:, 3]
    order = np.lexsort((low, high))
    high, low = high[order], low[order]
    same_as_next = (high[1:] == high[:-1]) & (low[1:] == low[:-1])
    unique = np.ones(len(order), dtype=bool)
    unique[1:] &= ~same_as_next
    unique[:-1] &= ~same_as_next
    return np.sort(order[unique])


class MeshError(ValueError):
    """A mesh that the solver cannot run: the message names the element and the check."""


class NodeTies(NamedTuple):
    """Hanging nodes of a non-conforming mesh, each tied to the edge it lies on.

    Node ``slaves[i]`` lies on the straight edge from ``masters[i, 0]`` to ``masters[i, 1]``
    at the fraction ``weights[i]`` of its length, and moves as
    ``x_s = (1 - w) x_m0 + w x_m1`` (solver/kernels/ties.py). ``hidden_faces`` are the faces
    that only look like boundary faces because their neighbour across is split differently
    (the two sides of each interface); a surface drawing leaves them out.
    """

    slaves: np.ndarray        # (ns,) int64
    masters: np.ndarray       # (ns, 2) int64
    weights: np.ndarray       # (ns,) float64, in (0, 1)
    hidden_faces: np.ndarray  # (nh, 4) int64 node ids

    def offset(self, nodes: int) -> "NodeTies":
        return NodeTies(self.slaves + nodes, self.masters + nodes, self.weights, self.hidden_faces + nodes)


class BoundaryFaces(NamedTuple):
    """Faces that belong to exactly one element, wound with outward normals."""

    quads: np.ndarray  # (nf, 4) int32 node indices
    element: np.ndarray  # (nf,) int32 owner element
    local_face: np.ndarray  # (nf,) int8 local face id (row of FACE_NODES)


def _as_index_array(values) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(values).reshape(-1), dtype=np.int32)


@dataclass(eq=False)
class HexMesh:
    """Eight-node hexahedra with regions and named node / element sets.

    ``element_region[e]`` indexes ``region_names``; the model builder maps region names to
    materials. ``grid`` optionally carries the 1-D coordinate arrays of a structured mesh.
    """

    nodes: np.ndarray
    elements: np.ndarray
    element_region: np.ndarray | None = None
    region_names: list[str] = field(default_factory=lambda: ["solid"])
    node_sets: dict[str, np.ndarray] = field(default_factory=dict)
    element_sets: dict[str, np.ndarray] = field(default_factory=dict)
    grid: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    ties: NodeTies | None = None       # hanging nodes (solver.mesh.block's coarsened far field)

    def __post_init__(self) -> None:
        self.nodes = np.ascontiguousarray(self.nodes, dtype=np.float64).reshape(-1, 3)
        self.elements = np.ascontiguousarray(self.elements, dtype=np.int32).reshape(-1, 8)
        if self.element_region is None:
            self.element_region = np.zeros(len(self.elements), dtype=np.int32)
        self.element_region = _as_index_array(self.element_region)
        self.region_names = list(self.region_names)
        self.node_sets = {k: _as_index_array(v) for k, v in self.node_sets.items()}
        self.element_sets = {k: _as_index_array(v) for k, v in self.element_sets.items()}

    def __repr__(self) -> str:
        return (
            f"HexMesh({self.n_nodes} nodes, {self.n_elements} elements, "
            f"regions={self.region_names}, node_sets={sorted(self.node_sets)}, "
            f"element_sets={sorted(self.element_sets)})"
        )

    @property
    def n_nodes(self) -> int:
        return len(self.nodes)

    @property
    def n_elements(self) -> int:
        return len(self.elements)

    # ------------------------------------------------------------------ geometry

    def _element_coordinate_chunks(self) -> Iterator[tuple[slice, np.ndarray]]:
        for start in range(0, self.n_elements, _CHUNK):
            sl = slice(start, min(start + _CHUNK, self.n_elements))
            yield sl, self.nodes[self.elements[sl]]

    def element_volumes(self) -> np.ndarray:
        """Exact volume of each trilinear hex.

        Uses the closed form of Grandy (1997), also used by LULESH ``CalcElemVolume``: the sum
        of three triple products of diagonal and edge differences, divided by 12. It equals
        the integral of det J over the element exactly (the same value as 2x2x2 Gauss
        quadrature, which is exact because det J is at most quadratic in each coordinate),
        including for warped faces.
        """
        volumes = np.empty(self.n_elements)
        for sl, x in self._element_coordinate_chunks():
            volumes[sl] = _trilinear_volumes(x)
        return volumes

    def element_centroids(self) -> np.ndarray:
        """Mean of the 8 corner nodes of each element, (ne, 3)."""
        centroids = np.empty((self.n_elements, 3))
        for sl, x in self._element_coordinate_chunks():
            centroids[sl] = x.mean(axis=1)
        return centroids

    def corner_jacobians(self) -> np.ndarray:
        """Signed volume of the 8 corner tetrahedra of each element (ne, 8), 6x scaled.

        Each is the triple product of the three edges leaving a corner, i.e. det J of the
        trilinear map at that corner (times 8 / the parent volume); negative means the element
        is folded there.
        """
        out = np.empty((self.n_elements, 8))
        for sl, x in self._element_coordinate_chunks():
            out[sl] = _corner_triple_products(x)
        return out

    def face_areas(self) -> np.ndarray:
        """Area of the 6 faces of each element (ne, 6): half the cross product of the diagonals
        (exact for planar quads, the LS-DYNA convention for warped ones)."""
        out = np.empty((self.n_elements, 6))
        for sl, x in self._element_coordinate_chunks():
            out[sl] = _face_areas(x)
        return out

    def characteristic_lengths(self) -> np.ndarray:
        """LS-DYNA characteristic length of a solid: volume / largest face area."""
        return self.element_volumes() / self.face_areas().max(axis=1)

    # ------------------------------------------------------------------ checks

    def validate(self) -> "HexMesh":
        """Raise :class:`MeshError` naming the first offending element (and the check).

        Checks, in order: array shapes, region indices, set indices, node indices in range,
        no node repeated within an element, finite coordinates, positive corner Jacobians,
        positive volumes. Returns ``self`` so calls can be chained.
        """
        self._validate_shapes()
        self._validate_connectivity()
        self._validate_coordinates()
        self._validate_geometry()
        return self

    def _validate_shapes(self) -> None:
        if len(self.element_region) != self.n_elements:
            raise MeshError(
                f"element_region has {len(self.element_region)} entries for "
                f"{self.n_elements} elements"
            )
        bad = np.flatnonzero(
            (self.element_region < 0) | (self.element_region >= len(self.region_names))
        )
        if bad.size:
            raise MeshError(
                f"element {bad[0]}: region index {self.element_region[bad[0]]} outside "
                f"region_names (len {len(self.region_names)})"
            )
        for name, idx in self.node_sets.items():
            if idx.size and (idx.min() < 0 or idx.max() >= self.n_nodes):
                raise MeshError(f"node set {name!r}: node index out of range")
        for name, idx in self.element_sets.items():
            if idx.size and (idx.min() < 0 or idx.max() >= self.n_elements):
                raise MeshError(f"element set {name!r}: element index out of range")

    def _validate_connectivity(self) -> None:
        out_of_range = (self.elements < 0) | (self.elements >= self.n_nodes)
        bad = np.flatnonzero(out_of_range.any(axis=1))
        if bad.size:
            e = bad[0]
            raise MeshError(
                f"element {e}: node index out of range (0..{self.n_nodes - 1}): "
                f"{self.elements[e].tolist()}"
            )
        ordered = np.sort(self.elements, axis=1)
        bad = np.flatnonzero((ordered[:, 1:] == ordered[:, :-1]).any(axis=1))
        if bad.size:
            e = bad[0]
            raise MeshError(f"element {e}: repeated node in {self.elements[e].tolist()}")

    def _validate_coordinates(self) -> None:
        bad_nodes = ~np.isfinite(self.nodes).all(axis=1)
        if not bad_nodes.any():
            return
        bad = np.flatnonzero(bad_nodes[self.elements].any(axis=1))
        if bad.size:
            e = bad[0]
            node = self.elements[e][bad_nodes[self.elements[e]]][0]
            raise MeshError(
                f"element {e}: non-finite coordinates at node {node}: {self.nodes[node].tolist()}"
            )
        # Non-finite coordinates on nodes no element uses still poison reductions.
        raise MeshError(f"node {np.flatnonzero(bad_nodes)[0]}: non-finite coordinates")

    def _validate_geometry(self) -> None:
        for sl, x in self._element_coordinate_chunks():
            corners = _corner_triple_products(x)
            bad = np.flatnonzero((corners <= 0.0).any(axis=1))
            if bad.size:
                e, corner = bad[0], int(np.argmin(corners[bad[0]]))
                raise MeshError(
                    f"element {sl.start + e}: non-positive Jacobian at corner {corner} "
                    f"(corner triple product {corners[e, corner]:.3e}); "
                    f"{bad.size} such elements in this chunk"
                )
            volumes = _trilinear_volumes(x)
            bad = np.flatnonzero(~(volumes > 0.0))
            if bad.size:
                e = bad[0]
                raise MeshError(
                    f"element {sl.start + e}: non-positive volume {volumes[e]:.3e}"
                )

    # ------------------------------------------------------------------ transformations

    def transformed(self, rotation=None, translation=(0.0, 0.0, 0.0)) -> "HexMesh":
        """Copy with ``x' = R x + t``. ``R`` must have det > 0 (a reflection would invert
        every element); it is not required to be orthogonal, so scalings are allowed."""
        r = np.eye(3) if rotation is None else np.asarray(rotation, dtype=np.float64)
        if r.shape != (3, 3):
            raise ValueError(f"rotation must be 3x3, got shape {r.shape}")
        if not np.linalg.det(r) > 0.0:
            raise ValueError("rotation has det <= 0: it would invert (or flatten) the elements")
        t = np.asarray(translation, dtype=np.float64).reshape(3)
        return self.replaced(nodes=self.nodes @ r.T + t, grid=None)

    def merged(self, other: "HexMesh", prefix: str = "", other_prefix: str = "") -> "HexMesh":
        """Append ``other`` (its node and element indices offset past this mesh's).

        Regions with the same name become one region. Sets keep their names, optionally
        prefixed (``prefix`` for this mesh's, ``other_prefix`` for ``other``'s); two sets that
        end up with the same name are joined. Nodes are *not* merged: two bodies that touch
        stay separate (they interact through contact).
        """
        names = list(self.region_names)
        for name in other.region_names:
            if name not in names:
                names.append(name)
        other_to_new = np.array([names.index(n) for n in other.region_names], dtype=np.int32)
        node_sets = _prefixed(self.node_sets, prefix, 0)
        _join_sets(node_sets, _prefixed(other.node_sets, other_prefix, self.n_nodes))
        element_sets = _prefixed(self.element_sets, prefix, 0)
        _join_sets(element_sets, _prefixed(other.element_sets, other_prefix, self.n_elements))
        ties = [t for t in (self.ties, other.ties.offset(self.n_nodes) if other.ties else None) if t]
        return HexMesh(
            nodes=np.vstack([self.nodes, other.nodes]),
            elements=np.vstack([self.elements, other.elements + self.n_nodes]),
            element_region=np.concatenate(
                [self.element_region, other_to_new[other.element_region]]
            ),
            region_names=names,
            node_sets=node_sets,
            element_sets=element_sets,
            ties=None if not ties else NodeTies(*(np.concatenate(parts) for parts in zip(*ties))),
        )

    def sorted_by_region(self) -> tuple["HexMesh", np.ndarray]:
        """Reorder elements so that each region's elements are contiguous, in region-index
        order (stable within a region). Returns ``(mesh, perm)`` with
        ``mesh.elements == self.elements[perm]``; element sets are renumbered."""
        perm = np.argsort(self.element_region, kind="stable").astype(np.int32)
        new_index_of_old = np.empty_like(perm)
        new_index_of_old[perm] = np.arange(len(perm), dtype=np.int32)
        element_sets = {k: np.sort(new_index_of_old[v]) for k, v in self.element_sets.items()}
        mesh = self.replaced(
            elements=self.elements[perm],
            element_region=self.element_region[perm],
            element_sets=element_sets,
        )
        return mesh, perm

    def region_slices(self) -> dict[str, slice]:
        """Element range of each region; only meaningful after :meth:`sorted_by_region`."""
        if np.any(np.diff(self.element_region) < 0):
            raise MeshError("elements are not sorted by region; call sorted_by_region() first")
        bounds = np.searchsorted(self.element_region, np.arange(len(self.region_names) + 1))
        return {
            name: slice(int(bounds[i]), int(bounds[i + 1]))
            for i, name in enumerate(self.region_names)
        }

    def without_unused_nodes(self) -> "HexMesh":
        """Drop nodes that no element uses; node sets lose them too."""
        used = np.zeros(self.n_nodes, dtype=bool)
        used[self.elements.ravel()] = True
        if used.all():
            return self
        if self.ties is not None:
            raise MeshError("without_unused_nodes of a mesh with tied nodes is not supported")
        new_index = np.full(self.n_nodes, -1, dtype=np.int32)
        new_index[used] = np.arange(int(used.sum()), dtype=np.int32)
        node_sets = {k: new_index[v[used[v]]] for k, v in self.node_sets.items()}
        return self.replaced(
            nodes=self.nodes[used],
            elements=new_index[self.elements],
            node_sets=node_sets,
            grid=None,
        )

    # ------------------------------------------------------------------ topology

    def boundary_faces(self) -> BoundaryFaces:
        """Faces that belong to exactly one element, wound outwards, sorted by owner element.

        Vectorised: every element face gets a key of its 4 sorted node indices; one lexsort
        brings equal keys together, and faces whose key appears once are the boundary.
        Faces shared by three or more elements (non-manifold) are treated as interior.
        """
        if self.n_elements == 0:
            return BoundaryFaces(
                np.empty((0, 4), np.int32), np.empty(0, np.int32), np.empty(0, np.int8)
            )
        quads = self.elements[:, FACE_NODES].reshape(-1, 4)  # (6 ne, 4), face-major per element
        face_index = boundary_face_index(quads)
        return BoundaryFaces(
            quads=np.ascontiguousarray(quads[face_index], dtype=np.int32),
            element=(face_index // 6).astype(np.int32),
            local_face=(face_index % 6).astype(np.int8),
        )

    # ------------------------------------------------------------------ helpers

    def replaced(self, **changes) -> "HexMesh":
        """Copy with some fields changed (arrays not named are shared, dicts copied)."""
        fields = dict(
            nodes=self.nodes,
            elements=self.elements,
            element_region=self.element_region,
            region_names=list(self.region_names),
            node_sets=dict(self.node_sets),
            element_sets=dict(self.element_sets),
            grid=self.grid,
            ties=self.ties,
        )
        fields.update(changes)
        return HexMesh(**fields)


def _prefixed(sets: dict[str, np.ndarray], prefix: str, offset: int) -> dict[str, np.ndarray]:
    return {prefix + name: idx + offset for name, idx in sets.items()}


def _join_sets(into: dict[str, np.ndarray], extra: dict[str, np.ndarray]) -> None:
    for name, idx in extra.items():
        into[name] = np.concatenate([into[name], idx]) if name in into else idx


def _triple(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """a . (b x c) over the last axis."""
    return np.einsum("...i,...i->...", a, np.cross(b, c))


def _trilinear_volumes(x: np.ndarray) -> np.ndarray:
    """Exact volumes of trilinear hexes from corner coordinates x (n, 8, 3) (Grandy 1997)."""
    d = lambda i, j: x[:, i] - x[:, j]  # noqa: E731 - reads like the published formula
    v = (
        _triple(d(3, 1) + d(7, 2), d(6, 3), d(2, 0))
        + _triple(d(4, 3) + d(5, 7), d(6, 4), d(7, 0))
        + _triple(d(1, 4) + d(2, 5), d(6, 1), d(5, 0))
    )
    return v / 12.0


def _corner_triple_products(x: np.ndarray) -> np.ndarray:
    """Triple product of the three edges at each corner, x (n, 8, 3) -> (n, 8)."""
    edges = x[:, CORNER_NEIGHBOURS] - x[:, :, None, :]  # (n, 8, 3 edges, 3)
    return _triple(edges[:, :, 0], edges[:, :, 1], edges[:, :, 2])


def _face_areas(x: np.ndarray) -> np.ndarray:
    f = x[:, FACE_NODES]  # (n, 6, 4, 3)
    return 0.5 * np.linalg.norm(np.cross(f[:, :, 2] - f[:, :, 0], f[:, :, 3] - f[:, :, 1]), axis=-1)
