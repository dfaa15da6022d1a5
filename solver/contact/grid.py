"""Bucket grids for the contact search (uniform cells, CSR lists of ids per cell).

Two uses: a static grid of the target's faces and nodes by their *initial* positions, built
once, that restricts each step's search to the neighbourhood of the projectile; and a grid of
the candidate master faces by their *current* bounding boxes, rebuilt every step (cheap: only
the faces near the projectile), that each slave node queries.
"""
from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np


@dataclass
class StaticGrid:
    origin: np.ndarray     # (3,)
    cell: float
    dims: np.ndarray       # (3,) int64
    ptr: np.ndarray        # (ncells + 1,) int64
    ids: np.ndarray        # ids sorted by cell

    def arrays(self):
        return self.origin, self.cell, self.dims, self.ptr, self.ids


def build_static_grid(points: np.ndarray, ids: np.ndarray, cell: float) -> StaticGrid:
    """Bucket `ids` by the cell of `points` (one point per id)."""
    lo = points.min(axis=0) - 1e-9
    hi = points.max(axis=0) + 1e-9
    dims = np.maximum(1, np.ceil((hi - lo) / cell).astype(np.int64))
    ijk = np.clip(((points - lo) / cell).astype(np.int64), 0, dims - 1)
    flat = (ijk[:, 0] * dims[1] + ijk[:, 1]) * dims[2] + ijk[:, 2]
    order = np.argsort(flat, kind="stable")
    counts = np.bincount(flat, minlength=int(np.prod(dims)))
    ptr = np.zeros(len(counts) + 1, dtype=np.int64)
    np.cumsum(counts, out=ptr[1:])
    return StaticGrid(lo, float(cell), dims, ptr, np.ascontiguousarray(ids[order], dtype=np.int64))


@numba.njit(inline="always", cache=True)
def cell_range(lo, hi, origin, cell, dims):
    """Inclusive cell index ranges covering the box [lo, hi], clipped to the grid."""
    i0 = max(0, int(np.floor((lo[0] - origin[0]) / cell))); i1 = min(dims[0] - 1, int(np.floor((hi[0] - origin[0]) / cell)))
    j0 = max(0, int(np.floor((lo[1] - origin[1]) / cell))); j1 = min(dims[1] - 1, int(np.floor((hi[1] - origin[1]) / cell)))
    k0 = max(0, int(np.floor((lo[2] - origin[2]) / cell))); k1 = min(dims[2] - 1, int(np.floor((hi[2] - origin[2]) / cell)))
    return i0, i1, j0, j1, k0, k1
