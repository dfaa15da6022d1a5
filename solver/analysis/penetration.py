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

import solver.kernels  # noqa: F401  (numba's cache folder, and the kernel warm-up first: solver/kernels/warmup.py)

# the six faces (as FACE_NODES, repeated here so the kernel has a constant array), outward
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
    24 tetrahedra (centroid, face centre, edge), distance to the nearest boundary triangle."""
    g = np.zeros(3)
    for a in range(8):
        g += 0.125 * xe[a]
    inside = False
    best = 1e300
    for f in range(6):
        fc = 0.25 * (xe[_FACES[f, 0]] + xe[_FACES[f, 1]] + xe[_FACES[f, 2]] + xe[_FACES[f, 3]])
        for k in range(4):
            a = xe[_FACES[f, k]]; b = xe[_FACES[f, (k + 1) % 4]]
            if not inside and _in_tet(p, g, fc, a, b):
                inside = True
            best = min(best, _distance_to_triangle(p, fc, a, b))
    if not inside:
        return 0.0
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
            depth = _depth_in_element(p, xe, vol[e])
            if depth > worst:
                worst = depth
                out_where[0] = n; out_where[1] = e
    return worst
