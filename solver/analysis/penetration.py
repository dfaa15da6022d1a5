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
from solver.kernels.point_in_hex import depth_in_element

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
                depth = depth_in_element(p, xe) / np.cbrt(abs(vol[e]))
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
