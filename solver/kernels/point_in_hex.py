"""How deep a point lies inside a hexahedron [m] (serial numba).

Shared by the analysis (solver/analysis/penetration.py: the issue #3/#8 check that no projectile
node is left deep inside live gelatin) and the contact (solver/contact/step.py: an intact gel cell
that holds a projectile node fails). The element's volume is the polyhedron of its faces each split
into four triangles around the face centre (24 boundary triangles, 24 tetrahedra with the
centroid), the same face surface the contact uses (contact/pairs.py _triangle_contact); the depth
is the distance to the nearest of those triangles (why not five tetrahedra and mean face planes:
solver/analysis/penetration.py)."""
import numba
import numpy as np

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
def depth_in_element(p, xe) -> float:
    """Depth of p inside the hex xe (8,3) [m], 0 if outside: inside one of the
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
    return best
