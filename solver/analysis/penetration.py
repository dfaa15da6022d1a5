"""How deep projectile nodes sit inside live gelatin: the issue #3/#8 check "no projectile node
left inside live gelatin deeper than 20 % of the local element size", measured geometrically.

The contact's own figure (pair depth over face size, solver/contact) is a proxy: it measures to
the plane of a possibly warped face and also counts pairs it decided not to push (nodes found
behind a face that just switched on). This module answers the question itself: for every live
projectile surface node, is it inside a live gel element, and if so how far is it from that
element's boundary, over the element's size (cube root of its volume)? Candidates are the live
gel elements whose current bounding box meets the projectile's, found in one pass over the
elements (numba; cheap next to a cycle).

The element's volume is the polyhedron of its faces each split into four triangles around the
face centre (24 boundary triangles, 24 tetrahedra with the element's centroid), the same face
surface the contact uses (contact/pairs.py _triangle_contact), and the depth is the distance to the
nearest of those triangles. An earlier version split the hex into five tetrahedra along face
diagonals and measured to each face's mean plane: on a face tented by the bullet's tip (one
node pushed ahead of the other three) the diagonal chosen decides whether the tent is a ridge
or a valley, and the mean plane lies well away from either, so nodes sitting on the contact
surface were reported 0.2-0.3 of an element deep (hard case short_block_exit, element 0, nodes
0.4-0.6 mm outside its front face's mean plane). The answer no longer depends on how the
element's nodes are numbered.
"""
from __future__ import annotations

import numba
import numpy as np
from numba import prange

import solver.kernels  # noqa: F401  (numba's cache folder, and the kernel warm-up first: solver/kernels/warmup.py)

# the six faces (as FACE_NODES, repeated here so the kernel has a constant array), outward
_FACES = np.array([[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]],
                  dtype=np.int64)


@numba.njit(cache=True)
def _in_tet(p, a, b, c, d) -> bool:
    """Barycentric test (Cramer's rule); degenerate tetrahedra contain nothing. Written on scalars:
    the array form's four temporaries per call were most of deepest_inside's time."""
    e10 = b[0] - a[0]; e11 = b[1] - a[1]; e12 = b[2] - a[2]
    e20 = c[0] - a[0]; e21 = c[1] - a[1]; e22 = c[2] - a[2]
    e30 = d[0] - a[0]; e31 = d[1] - a[1]; e32 = d[2] - a[2]
    r0 = p[0] - a[0]; r1 = p[1] - a[1]; r2 = p[2] - a[2]
    det = (e10 * (e21 * e32 - e22 * e31) - e11 * (e20 * e32 - e22 * e30)
           + e12 * (e20 * e31 - e21 * e30))
    if abs(det) < 1e-300:
        return False
    l1 = (r0 * (e21 * e32 - e22 * e31) - r1 * (e20 * e32 - e22 * e30)
          + r2 * (e20 * e31 - e21 * e30)) / det
    l2 = (e10 * (r1 * e32 - r2 * e31) - e11 * (r0 * e32 - r2 * e30)
          + e12 * (r0 * e31 - r1 * e30)) / det
    l3 = (e10 * (e21 * r2 - e22 * r1) - e11 * (e20 * r2 - e22 * r0)
          + e12 * (e20 * r1 - e21 * r0)) / det
    return l1 >= 0.0 and l2 >= 0.0 and l3 >= 0.0 and l1 + l2 + l3 <= 1.0


@numba.njit(inline="always", cache=True)
def _dot(u, w) -> float:
    return u[0] * w[0] + u[1] * w[1] + u[2] * w[2]


@numba.njit(cache=True)
def _distance_to_triangle(p, a, b, c) -> float:
    """Distance from p to the triangle abc (closest point by Voronoi regions: Ericson, Real-Time
    Collision Detection, 2005, section 5.1.5)."""
    ab = b - a; ac = c - a; ap = p - a
    d1 = _dot(ab, ap); d2 = _dot(ac, ap)
    if d1 <= 0.0 and d2 <= 0.0:
        q = a
    else:
        bp = p - b
        d3 = _dot(ab, bp); d4 = _dot(ac, bp)
        if d3 >= 0.0 and d4 <= d3:
            q = b
        else:
            vc = d1 * d4 - d3 * d2
            if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
                q = a + (d1 / (d1 - d3)) * ab
            else:
                cp = p - c
                d5 = _dot(ab, cp); d6 = _dot(ac, cp)
                if d6 >= 0.0 and d5 <= d6:
                    q = c
                else:
                    vb = d5 * d2 - d1 * d6
                    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
                        q = a + (d2 / (d2 - d6)) * ac
                    else:
                        va = d3 * d6 - d5 * d4
                        if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
                            q = b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b)
                        else:
                            denom = 1.0 / (va + vb + vc)
                            q = a + ab * (vb * denom) + ac * (vc * denom)
    r = p - q
    return np.sqrt(_dot(r, r))


@numba.njit(cache=True)
def _depth_in_element(p, xe, volume) -> float:
    """Depth of p inside the hex xe (8,3) over the element size, 0 if outside: inside one of the
    24 tetrahedra (centroid, face centre, edge), distance to the nearest boundary triangle. The
    distances are only taken once p is found inside (most probed nodes lie on the contact surface,
    outside)."""
    # (component by component in the order the array expressions summed them: the same bits)
    g = np.zeros(3)
    centres = np.empty((6, 3))
    for d in range(3):
        for a in range(8):
            g[d] += 0.125 * xe[a, d]
        for f in range(6):
            centres[f, d] = 0.25 * (((xe[_FACES[f, 0], d] + xe[_FACES[f, 1], d]) + xe[_FACES[f, 2], d])
                                    + xe[_FACES[f, 3], d])
    inside = False
    for f in range(6):
        for k in range(4):
            if _in_tet(p, g, centres[f], xe[_FACES[f, k]], xe[_FACES[f, (k + 1) % 4]]):
                inside = True
                break
        if inside:
            break
    if not inside:
        return 0.0
    best = 1e300
    for f in range(6):
        for k in range(4):
            best = min(best, _distance_to_triangle(p, centres[f], xe[_FACES[f, k]], xe[_FACES[f, (k + 1) % 4]]))
    return best / np.cbrt(abs(volume))


# elements per chunk of deepest_inside's parallel loop (its chunks are reduced in order, so the
# answer does not depend on the thread count)
INSIDE_CHUNK = 1024


@numba.njit(parallel=True, cache=True)
def deepest_inside(x, conn, vol, alive, gel_elements, probe_nodes, out_where):
    """Largest (depth / element size) of probe_nodes inside live gel elements (0 if none);
    out_where[0:2] receives (node, element) of the worst, -1 if none (of equal depths, the first
    in gel_elements' order). It runs at every history sample, so the pass over all gel elements is
    split over the threads and tests an element's z span before its x and y (the projectile spans
    a short stretch of the block): 2.0 ms per call serial on the 7N6 preview's 93 058 gel elements,
    994 calls per run (session 22)."""
    lo = np.full(3, 1e300); hi = np.full(3, -1e300)
    for i in range(probe_nodes.shape[0]):
        n = probe_nodes[i]
        for d in range(3):
            lo[d] = min(lo[d], x[n, d]); hi[d] = max(hi[d], x[n, d])
    n_gel = gel_elements.shape[0]
    n_chunks = (n_gel + INSIDE_CHUNK - 1) // INSIDE_CHUNK
    chunk_worst = np.zeros(n_chunks)
    chunk_node = np.full(n_chunks, -1, np.int64)
    chunk_element = np.full(n_chunks, -1, np.int64)
    for chunk in prange(n_chunks):
        xe = np.empty((8, 3))
        p = np.empty(3)
        worst = 0.0
        for q in range(chunk * INSIDE_CHUNK, min((chunk + 1) * INSIDE_CHUNK, n_gel)):
            e = gel_elements[q]
            if alive[e] <= 0.0:
                continue
            elo2 = 1e300; ehi2 = -1e300
            for a in range(8):
                z = x[conn[e, a], 2]
                elo2 = min(elo2, z); ehi2 = max(ehi2, z)
            if ehi2 < lo[2] or elo2 > hi[2]:
                continue
            elo0 = 1e300; elo1 = 1e300; ehi0 = -1e300; ehi1 = -1e300
            for a in range(8):
                n = conn[e, a]
                xe[a, 0] = x[n, 0]; xe[a, 1] = x[n, 1]; xe[a, 2] = x[n, 2]
                elo0 = min(elo0, xe[a, 0]); elo1 = min(elo1, xe[a, 1])
                ehi0 = max(ehi0, xe[a, 0]); ehi1 = max(ehi1, xe[a, 1])
            if ehi0 < lo[0] or elo0 > hi[0] or ehi1 < lo[1] or elo1 > hi[1]:
                continue
            for i in range(probe_nodes.shape[0]):
                n = probe_nodes[i]
                p[0] = x[n, 0]; p[1] = x[n, 1]; p[2] = x[n, 2]
                if p[0] < elo0 or p[0] > ehi0 or p[1] < elo1 or p[1] > ehi1 or p[2] < elo2 or p[2] > ehi2:
                    continue
                depth = _depth_in_element(p, xe, vol[e])
                if depth > worst:
                    worst = depth
                    chunk_worst[chunk] = depth
                    chunk_node[chunk] = n
                    chunk_element[chunk] = e
    worst = 0.0
    out_where[0] = -1; out_where[1] = -1
    for chunk in range(n_chunks):
        if chunk_worst[chunk] > worst:
            worst = chunk_worst[chunk]
            out_where[0] = chunk_node[chunk]; out_where[1] = chunk_element[chunk]
    return worst
