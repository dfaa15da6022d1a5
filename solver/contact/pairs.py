"""Eroding contact, node to segment, both ways (projectile nodes against the target's faces
and target nodes against the projectile's faces): face states, geometry and the pair search.

Per step (serial, so the force assembly is deterministic; the contact zone is small):
 1. the projectile's current bounding box, widened by a margin, selects the target faces and
    nodes to look at through the static grid of their initial positions;
 2. faces are active when exactly one of their elements is alive (TYPE25 erosion logic);
    rigid-body faces always are; a gel face behind an element in its erosion ramp is too
    (target_face_sign);
 3. each slave node is tested against the active master faces near it (a grid of the
    candidates' current bounding boxes), in the predicted end-of-step configuration: signed
    distance to the face, measured on the face's four triangles around its centre, projection
    inside the face, penetration below a depth limit (half the face size, and half the
    thickness of the element behind the face: a node deeper than that is nearer the element's
    far side and came in from there, e.g. the tip poking through the last, thinned layer of
    gel); the nearest penetrated face wins;
 4. the pairs' forces: solver/contact/kinematic.py (they resolve the predicted penetration,
    which is a penalty of stiffness m_eff / dt^2 on it);
 5. a contact time-step limit keeps the projectile from moving more than a fraction of the
    local target element size per step (solver/contact/step.py).
"""
import numba
import numpy as np

from solver.contact.grid import cell_range

RIGID_OWNER = -2


@numba.njit(inline="always", cache=True)
def face_is_active(f, face_owner, face_other, alive):
    o = face_owner[f]
    if o == RIGID_OWNER:
        return 1
    a1 = alive[o] > 0.0
    if face_other[f] < 0:
        return 1 if a1 else 0
    a2 = alive[face_other[f]] > 0.0
    if a1 and not a2:
        return 1
    if a2 and not a1:
        return -1       # active, but outward for the other element: reverse the normal
    return 0


@numba.njit(inline="always", cache=True)
def target_face_sign(f, face_owner, face_other, alive):
    """face_is_active for the target (gel) faces the projectile's nodes are tested against,
    where a face between an intact element and one in its erosion ramp (0 < alive < 1, its
    stress fading over ~10 cycles, solver/erosion.py) is a contact surface too, outward of the
    intact element: the failing element no longer holds the projectile back, and without it
    the projectile's nodes crush through it into the intact gel behind, whose face would only
    switch on once the failing element is gone -- with the nodes already inside."""
    sign = face_is_active(f, face_owner, face_other, alive)
    if sign != 0 or face_owner[f] == RIGID_OWNER or face_other[f] < 0:
        return sign
    a1 = alive[face_owner[f]]; a2 = alive[face_other[f]]
    if a1 >= 1.0 and 0.0 < a2 < 1.0:
        return 1
    if a2 >= 1.0 and 0.0 < a1 < 1.0:
        return -1
    return 0


@numba.njit(inline="always", cache=True)
def _face_geometry(x, face_nodes, f, sign):
    """centre (3), unit outward normal (3), characteristic size sqrt(area)."""
    n0 = face_nodes[f, 0]; n1 = face_nodes[f, 1]; n2 = face_nodes[f, 2]; n3 = face_nodes[f, 3]
    cx = 0.25 * (x[n0, 0] + x[n1, 0] + x[n2, 0] + x[n3, 0])
    cy = 0.25 * (x[n0, 1] + x[n1, 1] + x[n2, 1] + x[n3, 1])
    cz = 0.25 * (x[n0, 2] + x[n1, 2] + x[n2, 2] + x[n3, 2])
    d1x = x[n2, 0] - x[n0, 0]; d1y = x[n2, 1] - x[n0, 1]; d1z = x[n2, 2] - x[n0, 2]
    d2x = x[n3, 0] - x[n1, 0]; d2y = x[n3, 1] - x[n1, 1]; d2z = x[n3, 2] - x[n1, 2]
    nx = d1y * d2z - d1z * d2y; ny = d1z * d2x - d1x * d2z; nz = d1x * d2y - d1y * d2x
    norm = np.sqrt(nx * nx + ny * ny + nz * nz)
    area = 0.5 * norm
    s = sign / max(norm, 1e-300)
    return cx, cy, cz, nx * s, ny * s, nz * s, np.sqrt(area)


@numba.njit(cache=True)
def _triangle_contact(x, face_nodes, f, sign, px, py, pz, cx, cy, cz, weights, normal):
    """Penetration of point p into face f, measured on the four triangles (centre, node k,
    node k+1) that make up the (possibly warped) quad. A tilted or folded face is then followed
    where the point is, not through the plane of its mean normal, which would report false
    penetrations at its lagging corners. Returns the signed distance of p to the triangle its
    projection falls in (weights and unit outward normal filled in), or +1e300 if none."""
    for k in range(4):
        a = face_nodes[f, k]; b = face_nodes[f, (k + 1) % 4]
        ax = x[a, 0] - cx; ay = x[a, 1] - cy; az = x[a, 2] - cz
        bx = x[b, 0] - cx; by = x[b, 1] - cy; bz = x[b, 2] - cz
        nx = (ay * bz - az * by) * sign; ny = (az * bx - ax * bz) * sign; nz = (ax * by - ay * bx) * sign
        norm2 = nx * nx + ny * ny + nz * nz
        if norm2 == 0.0:
            continue
        inv = 1.0 / np.sqrt(norm2)
        nx *= inv; ny *= inv; nz *= inv
        qx = px - cx; qy = py - cy; qz = pz - cz
        dist = qx * nx + qy * ny + qz * nz
        qx -= dist * nx; qy -= dist * ny; qz -= dist * nz
        # barycentric coordinates of the projection in (c, a, b), via areas along the normal
        tot = (ay * bz - az * by) * nx + (az * bx - ax * bz) * ny + (ax * by - ay * bx) * nz
        wa = ((qy * bz - qz * by) * nx + (qz * bx - qx * bz) * ny + (qx * by - qy * bx) * nz) / tot
        wb = ((ay * qz - az * qy) * nx + (az * qx - ax * qz) * ny + (ax * qy - ay * qx) * nz) / tot
        wc = 1.0 - wa - wb
        tol = -0.02
        if wa >= tol and wb >= tol and wc >= tol:
            for m in range(4):
                weights[m] = 0.25 * wc
            weights[k] += wa
            weights[(k + 1) % 4] += wb
            normal[0] = nx; normal[1] = ny; normal[2] = nz
            return dist
    return 1e300


THICKNESS_FRACTION = 0.5   # a node deeper than this fraction of the element behind a face is not its


@numba.njit(inline="always", cache=True)
def _thickness(x, face_nodes, f, sign, cx, cy, cz, nx, ny, nz):
    """Thickness of the live element behind face f along its outward normal n (distance from
    the centre of its opposite face to the face's plane); 1e300 where there is no element
    (rigid surfaces) and 0 where the element is inverted there. face_nodes[f, 4:8] is the
    opposite face in the owner, [f, 8:12] in the other element (FaceTable.kernel_nodes)."""
    if face_nodes.shape[1] < 12:
        return 1e300
    col = 4 if sign > 0 else 8
    if face_nodes[f, col] < 0:
        return 1e300
    ox = 0.0; oy = 0.0; oz = 0.0
    for k in range(4):
        n = face_nodes[f, col + k]
        ox += x[n, 0]; oy += x[n, 1]; oz += x[n, 2]
    h = (cx - 0.25 * ox) * nx + (cy - 0.25 * oy) * ny + (cz - 0.25 * oz) * nz
    return max(h, 0.0)


@numba.njit(inline="always", cache=True)
def _face_box(x, face_nodes, f, lo, hi):
    """Current bounding box of face f into lo, hi (3,)."""
    for d in range(3):
        lo[d] = 1e300; hi[d] = -1e300
    for k in range(4):
        n = face_nodes[f, k]
        for d in range(3):
            lo[d] = min(lo[d], x[n, d]); hi[d] = max(hi[d], x[n, d])


@numba.njit(cache=True)
def _build_dynamic_grid(x, face_nodes, faces, n_faces, cell, origin_out, dims_out, ptr, ids, cells_of):
    """Grid of the current bounding boxes of faces[:n_faces] (each face listed in every cell its box
    meets, so a point need only look in its own cell, whatever the cell size). `cell` is the size
    asked for (twice the smallest face); where that grid would not fit its buffers -- a face crushed
    to a sliver near the projectile asks for cells of micrometres (hard case spin_yaw_5, full block)
    -- the cell grows by half until it fits. Returns the cell size used, or -1.0 if none fits."""
    lo0 = 1e300; lo1 = 1e300; lo2 = 1e300; hi0 = -1e300; hi1 = -1e300; hi2 = -1e300
    for i in range(n_faces):
        f = faces[i]
        for k in range(4):
            n = face_nodes[f, k]
            lo0 = min(lo0, x[n, 0]); lo1 = min(lo1, x[n, 1]); lo2 = min(lo2, x[n, 2])
            hi0 = max(hi0, x[n, 0]); hi1 = max(hi1, x[n, 1]); hi2 = max(hi2, x[n, 2])
    lo = np.empty(3); hi = np.empty(3)
    span = max(hi0 - lo0, hi1 - lo1, hi2 - lo2)
    fits = False
    for attempt in range(60):
        if attempt > 0:
            cell *= 1.5
        if not (span / cell < 1e6):
            continue                  # (also catches a non-finite box: no cell size fits)
        origin_out[0] = lo0 - cell; origin_out[1] = lo1 - cell; origin_out[2] = lo2 - cell
        dims_out[0] = int((hi0 - lo0) / cell) + 3
        dims_out[1] = int((hi1 - lo1) / cell) + 3
        dims_out[2] = int((hi2 - lo2) / cell) + 3
        ncell = dims_out[0] * dims_out[1] * dims_out[2]
        if ncell + 1 > ptr.shape[0]:
            continue
        for c in range(ncell + 1):
            ptr[c] = 0
        # count, then fill
        total = 0
        for i in range(n_faces):
            f = faces[i]
            _face_box(x, face_nodes, f, lo, hi)
            i0, i1, j0, j1, k0, k1 = cell_range(lo, hi, origin_out, cell, dims_out)
            for a in range(i0, i1 + 1):
                for b in range(j0, j1 + 1):
                    for c in range(k0, k1 + 1):
                        ptr[(a * dims_out[1] + b) * dims_out[2] + c + 1] += 1
                        total += 1
        if total <= ids.shape[0]:
            fits = True
            break
    if not fits:
        return -1.0
    ncell = dims_out[0] * dims_out[1] * dims_out[2]
    for c in range(ncell):
        ptr[c + 1] += ptr[c]
    for c in range(ncell):
        cells_of[c] = ptr[c]
    for i in range(n_faces):
        f = faces[i]
        _face_box(x, face_nodes, f, lo, hi)
        i0, i1, j0, j1, k0, k1 = cell_range(lo, hi, origin_out, cell, dims_out)
        for a in range(i0, i1 + 1):
            for b in range(j0, j1 + 1):
                for c in range(k0, k1 + 1):
                    flat = (a * dims_out[1] + b) * dims_out[2] + c
                    ids[cells_of[flat]] = i
                    cells_of[flat] += 1
    return cell


@numba.njit(cache=True)
def collect_pairs(x, mass, face_nodes, face_sign, masters, n_masters, slaves, n_slaves, master_rigid,
                  slave_rigid, depth_limit_factor, grid_cell, origin, dims, ptr, ids, cells_of, pairs, n_pairs):
    """Find, for each of slaves[:n_slaves], the nearest active master face it penetrates in the
    configuration x (contact_step passes the predicted end of the step) and append (slave, face,
    weights, depth, normal, m_eff, size) rows to `pairs`. Returns the new pair count, or -1 if a
    buffer overflowed."""
    if n_masters == 0 or n_slaves == 0:
        return n_pairs
    grid_cell = _build_dynamic_grid(x, face_nodes, masters, n_masters, grid_cell, origin, dims, ptr, ids, cells_of)
    if grid_cell < 0.0:
        return -1
    weights = np.empty(4)
    normal = np.empty(3)
    p = np.empty(3)
    for si in range(n_slaves):
        s = slaves[si]
        p[0] = x[s, 0]; p[1] = x[s, 1]; p[2] = x[s, 2]
        i0, i1, j0, j1, k0, k1 = cell_range(p, p, origin, grid_cell, dims)
        best = -1
        best_delta = 1e300
        for a in range(i0, i1 + 1):
            for b in range(j0, j1 + 1):
                for c in range(k0, k1 + 1):
                    flat = (a * dims[1] + b) * dims[2] + c
                    for q in range(ptr[flat], ptr[flat + 1]):
                        mi = ids[q]
                        f = masters[mi]
                        if face_nodes[f, 0] == s or face_nodes[f, 1] == s or face_nodes[f, 2] == s or face_nodes[f, 3] == s:
                            continue
                        cx, cy, cz, nx, ny, nz, size = _face_geometry(x, face_nodes, f, face_sign[mi])
                        plane = (p[0] - cx) * nx + (p[1] - cy) * ny + (p[2] - cz) * nz
                        if abs(plane) > 2.0 * depth_limit_factor * size:
                            continue          # far from the face: skip the exact test
                        dist = _triangle_contact(x, face_nodes, f, face_sign[mi], p[0], p[1], p[2],
                                                 cx, cy, cz, weights, normal)
                        if dist >= 0.0 or -dist > depth_limit_factor * size or -dist >= best_delta:
                            continue
                        if -dist > THICKNESS_FRACTION * _thickness(x, face_nodes, f, face_sign[mi], cx, cy, cz, nx, ny, nz):
                            continue          # nearer the element's far side: came in from there
                        if best < 0 and n_pairs >= pairs.shape[0]:
                            return -1
                        best = f
                        best_delta = -dist
                        row = pairs[n_pairs]
                        row[0] = s; row[1] = f
                        row[2] = weights[0]; row[3] = weights[1]; row[4] = weights[2]; row[5] = weights[3]
                        row[6] = best_delta; row[7] = normal[0]; row[8] = normal[1]; row[9] = normal[2]
                        row[11] = size
        if best < 0:
            continue
        row = pairs[n_pairs]
        m_face = 0.0
        for m in range(4):
            m_face += row[2 + m] * mass[face_nodes[best, m]]
        ms = mass[s]
        # effective mass of the pair: the two-body reduced mass, or the free side's mass where
        # the other side is a rigid body (its nodal share of the body's mass says nothing about
        # how hard it pushes: a fine rigid-bullet mesh must not soften the contact)
        row[10] = ms if master_rigid else m_face if slave_rigid else ms * m_face / (ms + m_face)
        row[12] = 1.0 if master_rigid else 0.0
        n_pairs += 1
    return n_pairs


PROJECTILE_NORMAL_MIN_COSINE = 0.5   # a pair whose face normal is further than 60 deg off the body's keeps it


@numba.njit(cache=True)
def align_with_projectile_normals(pairs, n_pairs, x, face_nodes, projectile_faces, normals):
    """Turn the projectile-node pairs pairs[:n_pairs] (a projectile node against a gel face) to
    push along the projectile's own outward surface normal at the node, instead of the gel face's
    normal (ContactSet.projectile_normal; on a rigid body only, whose faces all stay active).

    Why: the interface is frictionless, so the traction on the body is normal to the body's
    surface. A coarse gel face that a projectile node presses into is tilted by the crater the
    node itself dug, and its normal gives the pair a tangential part that is a mesh artefact.
    On the 7N6's 1 mm meplat held at 3 deg yaw (`woundsim study moment`) the lateral force was
    -295 N against an axial 1 791 N at `standard` (8 gel cells per diameter) and -24 N at `fine`,
    where a normal push on the tilted meplat gives -0.052 x the axial load (-124 N with this
    option at `standard`): it is what turns the 7N6 at `standard` (README, session 30). The node
    normal is the sum of its faces' area vectors in the configuration x (the predicted one). The
    pair's depth is measured along the face normal;
    along the body's normal the same closure takes depth / cos(angle between them), and a pair
    more than 60 deg off (PROJECTILE_NORMAL_MIN_COSINE: a node on an edge pressing into the side
    of a face) keeps the face's normal. normals (n_nodes, 3) is zero scratch, left zero."""
    for i in range(projectile_faces.shape[0]):
        f = projectile_faces[i]
        n0 = face_nodes[f, 0]; n1 = face_nodes[f, 1]; n2 = face_nodes[f, 2]; n3 = face_nodes[f, 3]
        d1x = x[n2, 0] - x[n0, 0]; d1y = x[n2, 1] - x[n0, 1]; d1z = x[n2, 2] - x[n0, 2]
        d2x = x[n3, 0] - x[n1, 0]; d2y = x[n3, 1] - x[n1, 1]; d2z = x[n3, 2] - x[n1, 2]
        ax = d1y * d2z - d1z * d2y; ay = d1z * d2x - d1x * d2z; az = d1x * d2y - d1y * d2x
        for m in range(4):
            a = face_nodes[f, m]
            normals[a, 0] += ax; normals[a, 1] += ay; normals[a, 2] += az
    for i in range(n_pairs):
        row = pairs[i]
        s = int(row[0])
        bx = normals[s, 0]; by = normals[s, 1]; bz = normals[s, 2]
        norm = np.sqrt(bx * bx + by * by + bz * bz)
        if norm == 0.0:
            continue
        # the push on the node is into the body: against its outward normal
        bx = -bx / norm; by = -by / norm; bz = -bz / norm
        cosine = bx * row[7] + by * row[8] + bz * row[9]
        if cosine > PROJECTILE_NORMAL_MIN_COSINE:
            row[6] = row[6] / cosine
            row[7] = bx; row[8] = by; row[9] = bz
    for i in range(projectile_faces.shape[0]):
        f = projectile_faces[i]
        for m in range(4):
            a = face_nodes[f, m]
            normals[a, 0] = 0.0; normals[a, 1] = 0.0; normals[a, 2] = 0.0


N_PAIR_COLUMNS = 18   # slave, face, w0..w3, depth, nx, ny, nz, m_eff, size, master rigid (then the
                      # compliance), offset, force, relaxation, pending force change, force cap (kinematic.py)


# node contact state, one row per node plus a header row (state[-1]):
#   state[n, S_SCRATCH]    scratch: pairs touching node n this step (zeroed after use)
#   state[n, S_OFFSET]     part of slave n's depth that is not pushed back (penetration it had
#                          before its contact could have caused it); meaningful while in contact
#   state[n, S_STAMP]      contact-step counter value when node n was last a slave in a pair
#   state[-1, H_COUNTER]   contact-step counter;  state[-1, H_RELEASE] release speed [m/s];
#   state[-1, H_MEMORY]    steps a lost contact is remembered
S_SCRATCH, S_OFFSET, S_STAMP = 0, 1, 2
H_COUNTER, H_RELEASE, H_MEMORY = 0, 1, 2
N_STATE_COLUMNS = 3
NEVER = -1e30


def new_contact_state(n_nodes: int, release_speed: float, memory_steps: int) -> np.ndarray:
    state = np.zeros((n_nodes + 1, N_STATE_COLUMNS))
    state[:n_nodes, S_STAMP] = NEVER
    state[n_nodes, H_COUNTER] = 0.0
    state[n_nodes, H_RELEASE] = release_speed
    state[n_nodes, H_MEMORY] = memory_steps
    return state
