"""How deep projectile nodes sit inside live gelatin: the issue #3/#8 check "no projectile node
left inside live gelatin deeper than 20 % of the local element size", measured geometrically.

The contact's own figure (pair depth over face size, solver/contact) is a proxy: it measures to
the plane of a possibly warped face and also counts pairs it decided not to push (nodes found
behind a face that just switched on). This module answers the question itself: for every live
projectile surface node, is it inside a live gel element (the hex split into five tetrahedra),
and if so how far is it from that element's nearest face plane, over the element's size
(cube root of its volume)? Candidates are the live gel elements whose current bounding box
meets the projectile's, found in one pass over the elements (numba; cheap next to a cycle).
"""
from __future__ import annotations

import numba
import numpy as np

# the hex as five tetrahedra (corner ids in solver/mesh/hexmesh.py order)
_TETS = np.array([[0, 1, 3, 4], [1, 2, 3, 6], [1, 3, 4, 6], [1, 4, 5, 6], [3, 4, 6, 7]], dtype=np.int64)
# the six faces (as FACE_NODES, repeated here so the kernel has a constant array)
_FACES = np.array([[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]],
                  dtype=np.int64)


@numba.njit(cache=True)
def _in_tet(p, a, b, c, d) -> bool:
    """Barycentric test (Cramer's rule); degenerate tetrahedra contain nothing."""
    e1 = b - a; e2 = c - a; e3 = d - a; r = p - a
    det = (e1[0] * (e2[1] * e3[2] - e2[2] * e3[1]) - e1[1] * (e2[0] * e3[2] - e2[2] * e3[0])
           + e1[2] * (e2[0] * e3[1] - e2[1] * e3[0]))
    if abs(det) < 1e-300:
        return False
    l1 = (r[0] * (e2[1] * e3[2] - e2[2] * e3[1]) - r[1] * (e2[0] * e3[2] - e2[2] * e3[0])
          + r[2] * (e2[0] * e3[1] - e2[1] * e3[0])) / det
    l2 = (e1[0] * (r[1] * e3[2] - r[2] * e3[1]) - e1[1] * (r[0] * e3[2] - r[2] * e3[0])
          + e1[2] * (r[0] * e3[1] - r[1] * e3[0])) / det
    l3 = (e1[0] * (e2[1] * r[2] - e2[2] * r[1]) - e1[1] * (e2[0] * r[2] - e2[2] * r[0])
          + e1[2] * (e2[0] * r[1] - e2[1] * r[0])) / det
    return l1 >= 0.0 and l2 >= 0.0 and l3 >= 0.0 and l1 + l2 + l3 <= 1.0


@numba.njit(cache=True)
def _depth_in_element(p, xe, volume) -> float:
    """Distance from p to the nearest face plane of the hex xe (8,3), over the element size."""
    best = 1e300
    for f in range(6):
        cx = 0.0; cy = 0.0; cz = 0.0
        for k in range(4):
            cx += 0.25 * xe[_FACES[f, k], 0]; cy += 0.25 * xe[_FACES[f, k], 1]; cz += 0.25 * xe[_FACES[f, k], 2]
        d1 = xe[_FACES[f, 2]] - xe[_FACES[f, 0]]
        d2 = xe[_FACES[f, 3]] - xe[_FACES[f, 1]]
        nx = d1[1] * d2[2] - d1[2] * d2[1]; ny = d1[2] * d2[0] - d1[0] * d2[2]; nz = d1[0] * d2[1] - d1[1] * d2[0]
        norm = np.sqrt(nx * nx + ny * ny + nz * nz)
        if norm < 1e-300:
            continue
        dist = abs((p[0] - cx) * nx + (p[1] - cy) * ny + (p[2] - cz) * nz) / norm
        best = min(best, dist)
    return best / np.cbrt(abs(volume))


@numba.njit(cache=True)
def deepest_inside(x, conn, vol, alive, gel_elements, probe_nodes, out_where):
    """Largest (depth / element size) of probe_nodes inside live gel elements (0 if none);
    out_where[0:2] receives (node, element) of the worst, -1 if none."""
    lo = np.full(3, 1e300); hi = np.full(3, -1e300)
    for i in range(probe_nodes.shape[0]):
        n = probe_nodes[i]
        for d in range(3):
            lo[d] = min(lo[d], x[n, d]); hi[d] = max(hi[d], x[n, d])
    worst = 0.0
    out_where[0] = -1; out_where[1] = -1
    xe = np.empty((8, 3))
    p = np.empty(3)
    for q in range(gel_elements.shape[0]):
        e = gel_elements[q]
        if alive[e] <= 0.0:
            continue
        elo0 = 1e300; elo1 = 1e300; elo2 = 1e300; ehi0 = -1e300; ehi1 = -1e300; ehi2 = -1e300
        for a in range(8):
            n = conn[e, a]
            xe[a, 0] = x[n, 0]; xe[a, 1] = x[n, 1]; xe[a, 2] = x[n, 2]
            elo0 = min(elo0, xe[a, 0]); elo1 = min(elo1, xe[a, 1]); elo2 = min(elo2, xe[a, 2])
            ehi0 = max(ehi0, xe[a, 0]); ehi1 = max(ehi1, xe[a, 1]); ehi2 = max(ehi2, xe[a, 2])
        if ehi0 < lo[0] or elo0 > hi[0] or ehi1 < lo[1] or elo1 > hi[1] or ehi2 < lo[2] or elo2 > hi[2]:
            continue
        for i in range(probe_nodes.shape[0]):
            n = probe_nodes[i]
            p[0] = x[n, 0]; p[1] = x[n, 1]; p[2] = x[n, 2]
            if p[0] < elo0 or p[0] > ehi0 or p[1] < elo1 or p[1] > ehi1 or p[2] < elo2 or p[2] > ehi2:
                continue
            inside = False
            for t in range(5):
                if _in_tet(p, xe[_TETS[t, 0]], xe[_TETS[t, 1]], xe[_TETS[t, 2]], xe[_TETS[t, 3]]):
                    inside = True
                    break
            if not inside:
                continue
            depth = _depth_in_element(p, xe, vol[e])
            if depth > worst:
                worst = depth
                out_where[0] = n; out_where[1] = e
    return worst
