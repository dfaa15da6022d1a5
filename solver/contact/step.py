"""One contact pass per cycle: select candidates near the projectile, predict where their nodes
go this step, find the pairs penetrating at the end of the step (both ways, see
solver/contact/pairs.py), solve their forces (solver/contact/kinematic.py), return the contact
time-step limit."""
import numba
import numpy as np
from numba import prange

from solver.contact.grid import cell_range
from solver.contact.kinematic import predict_node, solve_pairs
from solver.erosion import ALIVE, FIRST_RAMP, corner_inverted
from solver.contact.pairs import (_face_geometry, align_with_projectile_normals, collect_pairs, face_is_active,
                                  target_face_sign)
from solver.kernels.point_in_hex import depth_in_element

# stats slots
STAT_MAX_PENETRATION, STAT_PAIRS, STAT_TOO_MANY = 1, 2, 3   # (0: unused)
N_STATS = 4
# what overflowed (stats[STAT_TOO_MANY]; the largest code of a step is kept)
OVERFLOW_TARGET_FACES, OVERFLOW_PROJECTILE_PAIRS, OVERFLOW_TARGET_NODES, OVERFLOW_TARGET_PAIRS = 1.0, 2.0, 3.0, 4.0
OVERFLOW_NAMES = {int(OVERFLOW_TARGET_FACES): "gel faces near the projectile",
                  int(OVERFLOW_PROJECTILE_PAIRS): "pairs of projectile nodes against gel faces (or their grid)",
                  int(OVERFLOW_TARGET_NODES): "gel nodes near the projectile",
                  int(OVERFLOW_TARGET_PAIRS): "pairs of gel nodes against projectile faces (or their grid)"}


@numba.njit(inline="always", cache=True)
def node_is_live(n, node_slot_ptr, node_slots, alive):
    """True when a live element holds node n. Nodes of fully eroded elements leave the
    contact (LS-DYNA *CONTACT_ERODING without ENMASS, OpenRadioss TYPE25 with erosion): kept,
    they would be swept ahead of the projectile as a massless-looking "snowplough" that
    gathers the eroded channel's mass and drags the bullet."""
    if node_slot_ptr[n + 1] == node_slot_ptr[n]:
        return True
    for k in range(node_slot_ptr[n], node_slot_ptr[n + 1]):
        if alive[node_slots[k] // 8] > 0.0:
            return True
    return False


# An intact gel cell that holds a live projectile node deeper than this fraction of its smallest
# extent fails (contact_step). The contact pairs projectile nodes with exposed gel faces only, so a
# node that got inside a cell whose six faces are all interior is never pushed out: on a
# narrower preview mesh (session 24) rim nodes of the 7N6's remnant rode inside intact cells of
# the column along the shot line, 0.29 of an element deep (full hard case 7n6_1500; 0.126 with
# the rule). At 0.1 the small short_block_exit's tip went 0.296 of a cell into live gel (0.194
# without the rule, on the earlier preview mesh): failing the cell the tip is in exposes its
# neighbours' faces with the tip already behind them, which the contact keeps as an old
# penetration and lets go slowly; at 0.15 the small hard cases came out as without the rule.
CONTAINED_DEPTH = 0.15


@numba.njit(cache=True)
def nodes_by_z(x, nodes, n_nodes):
    """nodes[:n_nodes] sorted by their current z, and those z values (holds_projectile_node)."""
    z = np.empty(n_nodes)
    for i in range(n_nodes):
        z[i] = x[nodes[i], 2]
    order = np.argsort(z, kind="mergesort")
    return nodes[:n_nodes][order], z[order]


@numba.njit(cache=True)
def holds_projectile_node(x, conn, e, sorted_nodes, sorted_z, nodes_lo, nodes_hi, xe):
    """True when one of sorted_nodes (the live projectile nodes sorted by z, nodes_by_z; their box
    nodes_lo..nodes_hi) lies inside hex e deeper than CONTAINED_DEPTH x the smallest extent of its
    box; xe (8, 3) is scratch for the cell's corners. Only the nodes within the cell's z span are tested (binary search): a cell spans a few
    per cent of the bullet's length, and testing every node of the 7N6 against every cell beside it
    doubled the contact pass (7N6 preview at 0.3 ms, 1 thread: 1.25-2.05 against 0.88-1.10 ms
    without the rule; 1.00-1.08 against 0.78-0.98 ms with the z span and no per-cell arrays)."""
    # (scalars and the caller's scratch, not new arrays: this runs for every intact cell beside the
    # projectile each step, and numba allocates every np.empty on the heap)
    lo0 = lo1 = lo2 = 1e300
    hi0 = hi1 = hi2 = -1e300
    for a in range(8):
        n = conn[e, a]
        lo0 = min(lo0, x[n, 0]); lo1 = min(lo1, x[n, 1]); lo2 = min(lo2, x[n, 2])
        hi0 = max(hi0, x[n, 0]); hi1 = max(hi1, x[n, 1]); hi2 = max(hi2, x[n, 2])
    if (hi0 < nodes_lo[0] or lo0 > nodes_hi[0] or hi1 < nodes_lo[1] or lo1 > nodes_hi[1]
            or hi2 < nodes_lo[2] or lo2 > nodes_hi[2]):
        return False
    first = np.searchsorted(sorted_z, lo2, side="right")     # z > lo
    last = np.searchsorted(sorted_z, hi2, side="left")       # z < hi
    size = min(hi0 - lo0, min(hi1 - lo1, hi2 - lo2))
    gathered = False
    for i in range(first, last):
        n = sorted_nodes[i]
        if x[n, 0] <= lo0 or x[n, 0] >= hi0 or x[n, 1] <= lo1 or x[n, 1] >= hi1:
            continue
        if not gathered:
            for a in range(8):
                for d in range(3):
                    xe[a, d] = x[conn[e, a], d]
            gathered = True
        if depth_in_element(x[n], xe) > CONTAINED_DEPTH * size:
            return True
    return False


@numba.njit(inline="always", cache=True)
def _face_near(x, face_nodes, f, near_lo, near_hi):
    """The current bounding box of face f meets the box near_lo..near_hi."""
    for d in range(3):
        fl = min(min(x[face_nodes[f, 0], d], x[face_nodes[f, 1], d]),
                 min(x[face_nodes[f, 2], d], x[face_nodes[f, 3], d]))
        fh = max(max(x[face_nodes[f, 0], d], x[face_nodes[f, 1], d]),
                 max(x[face_nodes[f, 2], d], x[face_nodes[f, 3], d]))
        if fh < near_lo[d] or fl > near_hi[d]:
            return False
    return True


@numba.njit(inline="always", cache=True)
def _node_inside(x, n, lo, hi):
    """Node n lies inside the box lo..hi (its faces included)."""
    return not (x[n, 0] < lo[0] or x[n, 0] > hi[0] or x[n, 1] < lo[1] or x[n, 1] > hi[1]
                or x[n, 2] < lo[2] or x[n, 2] > hi[2])


# Candidate target faces (a Verlet list; LS-DYNA and OpenRadioss re-sort their contact buckets
# every few cycles the same way). Scanning the static grid of initial positions out to the
# margin (the projectile's length plus two calibres, for the gel the projectile drags along)
# visited ~36 000 faces per step on the 7N6 preview, 5.4 ms against the 8 ms of the rest of the
# cycle. The list keeps the faces whose current box lies within search_slack (ContactSet.
# search_slack_radii projectile radii) of the near box; it is rebuilt once the fastest node's
# travel since the build plus the growth of the near box beyond its build-time extent reaches
# that slack, so that no unlisted face can have reached the near box.
SEARCH_COUNT, SEARCH_TRAVEL, SEARCH_BUILDS, SEARCH_SLACK, SEARCH_BOX = 0, 1, 2, 3, 4   # BOX..BOX+5: lo, hi
# The gel nodes are listed the same way at the same builds (node_candidates): the per-step scan of the
# static node grid over the wide box visited every node there, 93 000 on the 7N6 standard (0.8 ms of the
# contact pass's 9 ms, session 31), to keep the few hundred inside the near box. SEARCH_PASSES counts
# the contact passes: an intact gel cell is checked once per pass (element_checked holds the pass of
# its last check), not once for each of its faces in the list (11 260 checks of 2 207 cells per pass
# on that run).
SEARCH_NODE_COUNT, SEARCH_PASSES = 10, 11
N_SEARCH = 12


def new_search_state() -> np.ndarray:
    search = np.zeros(N_SEARCH)
    search[SEARCH_COUNT] = -1.0          # not built yet
    return search


@numba.njit(inline="always", cache=True)
def _search_is_stale(search, near_lo, near_hi):
    """True when the list must be rebuilt: never built, or the travel of the fastest node since
    the build (search[SEARCH_TRAVEL], advanced by the time loop) plus how far the near box has
    grown beyond its build-time extent could bring an unlisted face into the near box."""
    if search[SEARCH_COUNT] < 0.0:
        return True
    grown = 0.0
    for d in range(3):
        grown = max(grown, search[SEARCH_BOX + d] - near_lo[d], near_hi[d] - search[SEARCH_BOX + 3 + d])
    return search[SEARCH_TRAVEL] + grown >= search[SEARCH_SLACK]


@numba.njit(parallel=True, cache=True)
def _mark_listed(x, alive, face_nodes, face_owner, face_other, dims, ptr, ids, i0, i1, j0, j1, k0, k1, lo, hi,
                 of_faces, flags):
    """flags[q] = 1 for each entry q of the grid cells i0..i1, j0..j1, k0..k1 that the candidate list takes, 0
    for the others: a node inside lo..hi, or (of_faces) a face not eroded on both sides whose current box
    meets lo..hi. Positions only: one task per (i, j) column of the grid, over the threads."""
    nj = j1 - j0 + 1
    n_columns = max(i1 - i0 + 1, 0) * max(nj, 0)
    for column in prange(n_columns):
        first, last = _column_entries(ptr, dims, i0 + column // nj, j0 + column % nj, k0, k1)
        for q in range(first, last):
            item = ids[q]
            if of_faces:
                taken = ((alive[face_owner[item]] > 0.0 or (face_other[item] >= 0 and alive[face_other[item]] > 0.0))
                         and _face_near(x, face_nodes, item, lo, hi))
            else:
                taken = _node_inside(x, item, lo, hi)
            flags[q] = 1 if taken else 0


@numba.njit(inline="always", cache=True)
def _column_entries(ptr, dims, a, b, k0, k1):
    """The entries (first, last + 1) of grid cells (a, b, k0..k1): the cells of a column lie next to each other in
    the grid's order (k fastest), and so do their entries."""
    flat = (a * dims[1] + b) * dims[2]
    return ptr[flat + k0], ptr[flat + k1 + 1]


@numba.njit(cache=True)
def _listed_in_grid_order(x, alive, face_nodes, face_owner, face_other, origin, cell, dims, ptr, ids, wide_lo, wide_hi,
                          lo, hi, of_faces, out):
    """Write into out[:count] the entries of the grid cells covering wide_lo..wide_hi that _mark_listed takes, in
    the grid's order (cell by cell, i slowest), and return count: the tests run over the threads, the list is
    the one a single thread's scan would make."""
    i0, i1, j0, j1, k0, k1 = cell_range(wide_lo, wide_hi, origin, cell, dims)
    flags = np.empty(ids.shape[0], np.uint8)
    _mark_listed(x, alive, face_nodes, face_owner, face_other, dims, ptr, ids, i0, i1, j0, j1, k0, k1, lo, hi,
                 of_faces, flags)
    count = 0
    for a in range(i0, i1 + 1):
        for b in range(j0, j1 + 1):
            first, last = _column_entries(ptr, dims, a, b, k0, k1)
            for q in range(first, last):
                if flags[q] != 0:
                    out[count] = ids[q]
                    count += 1
    return count


@numba.njit(cache=True)
def _build_candidates(x, alive, face_nodes, face_owner, face_other, origin, cell, dims, ptr, ids,
                      node_origin, node_cell, node_dims, node_ptr, node_ids,
                      wide_lo, wide_hi, near_lo, near_hi, slack, candidates, node_candidates, search):
    """List the target faces (from the static grid of initial centres, out to the margin) whose
    current box meets the near box widened by `slack`; faces whose elements have all eroded
    never come back and are left out. List the target nodes (from their static grid, out to the
    margin) that lie inside the widened near box the same way, in the grid's order, which is the
    order the per-step scan of the grid visited them in. (The tests run over the threads since session 34:
    a build took ~13 ms in one thread on the 7N6 `standard` at 0.15 ms, once every ~8 steps.)"""
    lo = near_lo - slack
    hi = near_hi + slack
    search[SEARCH_NODE_COUNT] = _listed_in_grid_order(x, alive, face_nodes, face_owner, face_other, node_origin,
                                                      node_cell, node_dims, node_ptr, node_ids, wide_lo, wide_hi,
                                                      lo, hi, False, node_candidates)
    search[SEARCH_COUNT] = _listed_in_grid_order(x, alive, face_nodes, face_owner, face_other, origin, cell, dims,
                                                 ptr, ids, wide_lo, wide_hi, lo, hi, True, candidates)
    search[SEARCH_TRAVEL] = 0.0
    search[SEARCH_BUILDS] += 1.0
    search[SEARCH_SLACK] = slack
    for d in range(3):
        search[SEARCH_BOX + d] = near_lo[d]
        search[SEARCH_BOX + 3 + d] = near_hi[d]


@numba.njit(inline="always", cache=True)
def _cell_fails(x, conn, e, sorted_nodes, sorted_z, nodes_lo, nodes_hi, xe):
    """The check an intact gel cell beside the projectile gets once per pass: it fails when it turned
    inside out at a corner (solver/erosion.py corner_inverted) or holds a projectile node
    (holds_projectile_node). Positions only."""
    return corner_inverted(x, conn, e) or holds_projectile_node(x, conn, e, sorted_nodes, sorted_z, nodes_lo,
                                                                nodes_hi, xe)


# The parts of the pass that read positions only run over the threads (session 33); what depends on the order
# (which cells fail, which faces and nodes are listed, and in what order) is decided in one thread in the
# order of the lists, so the run is the same to the bit whatever the thread count. In one thread, on the 7N6
# `standard` at 0.15 ms, the candidate faces' loop took 3.6 of the pass's 4.9 ms (14 460 faces tested
# against the near box, ~2 000 cells checked, 449 faces listed with their nodes predicted), the gel nodes'
# loop 0.5 ms.
FACE_CHUNK = 256             # candidate faces per task of the parallel loops (its cells go to their own segment)
NOT_NEAR, ORDER_DEPENDENT = 3, 2      # face codes besides a sign (-1, 0, 1), _classify_faces


@numba.njit(parallel=True, cache=True)
def _classify_faces(x, alive, face_nodes, face_owner, face_other, candidates, count, near_lo, near_hi, codes,
                    cells, cell_counts, element_checked, this_pass):
    """codes[q] = NOT_NEAR for a candidate face whose current box misses the near box, else its sign now
    (target_face_sign). The intact cells of the near faces intact on both sides go, each marked in
    element_checked with -2 this_pass, into their chunk's segment of cells (cells[2 FACE_CHUNK c:],
    cell_counts[c] of them): any cell the pass checks is among them (a cell it checks is intact then, so it
    was at the start, and a face beside an intact cell that is exposed, or borders a failing cell, stays so
    through the pass). Two chunks may list the same cell, which is then checked twice, to the same outcome."""
    n_chunks = (count + FACE_CHUNK - 1) // FACE_CHUNK
    for c in prange(n_chunks):
        m = 0
        base = 2 * FACE_CHUNK * c
        for q in range(c * FACE_CHUNK, min((c + 1) * FACE_CHUNK, count)):
            f = candidates[q]
            if not _face_near(x, face_nodes, f, near_lo, near_hi):
                codes[q] = NOT_NEAR
                continue
            sign = target_face_sign(f, face_owner, face_other, alive)
            codes[q] = sign
            if sign != 0 or face_other[f] < 0:
                continue
            for e in (face_owner[f], face_other[f]):
                if alive[e] >= ALIVE and -element_checked[e] // 2 != this_pass:
                    element_checked[e] = -2 * this_pass
                    cells[base + m] = e
                    m += 1
        cell_counts[c] = m


@numba.njit(parallel=True, cache=True)
def _check_cells(x, conn, cells, cell_counts, sorted_nodes, sorted_z, nodes_lo, nodes_hi, element_checked,
                 this_pass):
    """Check the cells _classify_faces listed: element_checked becomes -(2 this_pass + 1) for a cell that
    fails, stays -(2 this_pass) for one that holds (either distinct from any pass number)."""
    for c in prange(cell_counts.shape[0]):
        corners = np.empty((8, 3))
        for i in range(2 * FACE_CHUNK * c, 2 * FACE_CHUNK * c + cell_counts[c]):
            e = cells[i]
            if _cell_fails(x, conn, e, sorted_nodes, sorted_z, nodes_lo, nodes_hi, corners):
                element_checked[e] = -(2 * this_pass + 1)


@numba.njit(parallel=True, cache=True)
def _mark_order_dependent(face_owner, face_other, candidates, count, alive, codes, element_checked, this_pass):
    """codes[q] = ORDER_DEPENDENT for a near face beside a cell that fails in this pass: whether and when
    that cell fails, and so the face's sign, depend on the faces before it in the list. Every other face
    keeps its sign through the pass."""
    fails = -(2 * this_pass + 1)
    for q in prange(count):
        if codes[q] == NOT_NEAR:
            continue
        f = candidates[q]
        e = face_owner[f]
        special = alive[e] >= ALIVE and element_checked[e] == fails
        e = face_other[f]
        if e >= 0 and alive[e] >= ALIVE and element_checked[e] == fails:
            special = True
        if special:
            codes[q] = ORDER_DEPENDENT


@numba.njit(parallel=True, cache=True)
def _predict_faces(faces, count, face_nodes, x, v, mass, constrained, element_forces_flat, node_slot_ptr,
                   node_slots, f_ext, dt_avg, dt, xp, sizes):
    """Predict where the nodes of faces[:count] go this step (a node shared by two faces is predicted by
    both, to the same value) and their sizes (sizes[i])."""
    for i in prange(count):
        f = faces[i]
        for col in range(face_nodes.shape[1]):
            if face_nodes[f, col] >= 0:
                predict_node(face_nodes[f, col], x, v, mass, constrained, element_forces_flat,
                             node_slot_ptr, node_slots, f_ext, dt_avg, dt, xp)
        _, _, _, _, _, _, size = _face_geometry(x, face_nodes, f, 1.0)
        sizes[i] = size


@numba.njit(parallel=True, cache=True)
def _nodes_in_play(x, node_candidates, count, near_lo, near_hi, node_slot_ptr, node_slots, alive, flags):
    """flags[q] = 1 when listed target node q is inside the near box and held by a live element."""
    for q in prange(count):
        n = node_candidates[q]
        flags[q] = 1 if (_node_inside(x, n, near_lo, near_hi)
                         and node_is_live(n, node_slot_ptr, node_slots, alive)) else 0


@numba.njit(parallel=True, cache=True)
def _predict_nodes(nodes, count, x, v, mass, constrained, element_forces_flat, node_slot_ptr, node_slots, f_ext,
                   dt_avg, dt, xp):
    for i in prange(count):
        predict_node(nodes[i], x, v, mass, constrained, element_forces_flat, node_slot_ptr, node_slots,
                     f_ext, dt_avg, dt, xp)


@numba.njit(cache=True)
def contact_step(x, v, mass, alive, node_slot_ptr, node_slots, face_nodes, face_owner, face_other,
                 target_face_origin, target_face_cell, target_face_dims, target_face_ptr, target_face_ids,
                 target_node_origin, target_node_cell, target_node_dims, target_node_ptr, target_node_ids,
                 projectile_faces, projectile_nodes, projectile_rigid, projectile_normal, projectile_radius,
                 margin, search_slack, friction, dt, step_fraction, min_target_size,
                 f_ext, touched, touched_flag, n_touched_prev, v_old,
                 masters, signs, slaves, grid_origin, grid_dims, grid_ptr, grid_ids, grid_fill, stats,
                 pairs, state, candidates, search, constrained, element_forces_flat, dt_old, xp, disp, conn,
                 node_candidates, element_checked):
    """Fill f_ext with this cycle's contact forces; returns (n_touched, dt_limit).

    touched[:n_touched] lists the nodes that carry a contact force (their velocity before the
    node update is saved in v_old for the contact work). state: the per-node contact history
    (pairs.new_contact_state). candidates, search: the candidate target faces and the state of
    their list (new_search_state; search[SEARCH_TRAVEL] is advanced by the time loop with the
    fastest node's travel each step); node_candidates the target nodes listed with them (sized for all
    target nodes); element_checked (n_elements, int64): the pass (search[SEARCH_PASSES]) in which each
    intact gel cell beside the projectile was last checked for failure. xp, disp (n_nodes, 3): scratch for the predicted positions and
    the sweeps' displacements (only the contact zone's rows are written and read).

    The pairs are found on the predicted end-of-step positions xp and their forces resolve them
    (solver/contact/kinematic.py), for rigid and deforming projectiles alike. (A penalty on the
    current positions, k = alpha m / dt^2, was used until 2026-12-16: it left projectile nodes
    0.2-0.7 of an element deep in the gel; the kinematic form crushed the steel core of the 7N6
    at 1500 m/s while the metals were one-point elements, and runs since they are
    selective-reduced, solver/kernels/hex8_selective.py.)"""
    dt_avg = 0.5 * (dt_old + dt)
    search[SEARCH_PASSES] += 1.0
    this_pass = int(search[SEARCH_PASSES])
    # forces of the previous cycle are cleared where they were set
    for i in range(n_touched_prev):
        n = touched[i]
        f_ext[n, 0] = 0.0; f_ext[n, 1] = 0.0; f_ext[n, 2] = 0.0
        touched_flag[n] = 0
    for k in range(N_STATS):
        stats[k] = 0.0
    # live projectile surface nodes (a node all of whose elements eroded -- a shed lead fragment
    # -- leaves the contact, as gel nodes do), their box and the fastest of them; they are listed
    # in the slave buffer, which the target nodes reuse once the projectile's pairs are found
    lo = np.full(3, 1e300); hi = np.full(3, -1e300)
    vmax = 0.0
    n_live_projectile = 0
    for i in range(projectile_nodes.shape[0]):
        n = projectile_nodes[i]
        if not projectile_rigid and not node_is_live(n, node_slot_ptr, node_slots, alive):
            continue                    # (a rigid body's elements carry no stress: all its nodes stay)
        slaves[n_live_projectile] = n
        n_live_projectile += 1
        predict_node(n, x, v, mass, constrained, element_forces_flat, node_slot_ptr, node_slots, f_ext,
                     dt_avg, dt, xp)
        for d in range(3):
            lo[d] = min(lo[d], x[n, d]); hi[d] = max(hi[d], x[n, d])
        vmax = max(vmax, np.sqrt(v[n, 0] ** 2 + v[n, 1] ** 2 + v[n, 2] ** 2))
    if n_live_projectile == 0:
        return 0, 1e300                 # the whole projectile has eroded: nothing left to touch
    pad = 0.5 * projectile_radius + vmax * dt
    wide_lo = lo - margin; wide_hi = hi + margin
    near_lo = lo - pad; near_hi = hi + pad

    # target faces near the projectile: the candidate list (rebuilt when the motion since its
    # build could bring an unlisted face into the near box), then the current box test
    if _search_is_stale(search, near_lo, near_hi):
        _build_candidates(x, alive, face_nodes, face_owner, face_other, target_face_origin, target_face_cell,
                          target_face_dims, target_face_ptr, target_face_ids, target_node_origin, target_node_cell,
                          target_node_dims, target_node_ptr, target_node_ids, wide_lo, wide_hi, near_lo, near_hi,
                          search_slack, candidates, node_candidates, search)
    n_target = 0
    min_size = 1e300
    n_candidates = int(search[SEARCH_COUNT])
    codes = np.empty(n_candidates, np.int8)
    cells = np.empty(2 * FACE_CHUNK * ((n_candidates + FACE_CHUNK - 1) // FACE_CHUNK), np.int64)
    cell_counts = np.zeros((n_candidates + FACE_CHUNK - 1) // FACE_CHUNK, np.int64)
    _classify_faces(x, alive, face_nodes, face_owner, face_other, candidates, n_candidates, near_lo, near_hi, codes,
                    cells, cell_counts, element_checked, this_pass)
    if cell_counts.sum() > 0:
        # (with the live projectile nodes sorted by z, for holds_projectile_node)
        sorted_nodes, sorted_z = nodes_by_z(x, slaves, n_live_projectile)
        _check_cells(x, conn, cells, cell_counts, sorted_nodes, sorted_z, lo, hi, element_checked, this_pass)
        _mark_order_dependent(face_owner, face_other, candidates, n_candidates, alive, codes, element_checked,
                              this_pass)
    fails = -(2 * this_pass + 1)
    for q in range(n_candidates):
        sign = codes[q]
        if sign == NOT_NEAR:
            continue                    # (a face away from the projectile is neither checked nor listed)
        f = candidates[q]
        if sign == ORDER_DEPENDENT:
            # in the list's order: an intact element by the projectile turned inside out at a corner
            # (solver/erosion.py corner_inverted) or holding a projectile node (holds_projectile_node)
            # fails; its faces then switch on (each cell once per pass: the check depends on positions
            # only, which this pass does not move, and a cell that failed is no longer intact; its outcome
            # was found above: a cell checked here is intact, so its face was near and intact on both sides
            # at the start, and _classify_faces listed it)
            sign = target_face_sign(f, face_owner, face_other, alive)
            if sign == 0 and face_other[f] >= 0:
                for e in (face_owner[f], face_other[f]):
                    if alive[e] >= ALIVE and element_checked[e] != this_pass:
                        if element_checked[e] == fails:
                            alive[e] = FIRST_RAMP
                        element_checked[e] = this_pass
                sign = target_face_sign(f, face_owner, face_other, alive)
        if sign == 0:
            continue
        if n_target >= masters.shape[0]:
            stats[STAT_TOO_MANY] = max(stats[STAT_TOO_MANY], OVERFLOW_TARGET_FACES)
            break
        masters[n_target] = f
        signs[n_target] = sign
        n_target += 1
    # where the listed faces' nodes go this step, and their sizes (the loop reads positions, not predictions)
    sizes = np.empty(n_target)
    _predict_faces(masters, n_target, face_nodes, x, v, mass, constrained, element_forces_flat, node_slot_ptr,
                   node_slots, f_ext, dt_avg, dt, xp, sizes)
    for i in range(n_target):
        min_size = min(min_size, sizes[i])
    grid_cell = 2.0 * max(min_size, 1e-6) if n_target > 0 else projectile_radius
    # projectile nodes against target faces
    n_pairs = collect_pairs(xp, mass, face_nodes, signs, masters, n_target, slaves,
                            n_live_projectile, False, projectile_rigid, 0.5, grid_cell,
                            grid_origin, grid_dims, grid_ptr, grid_ids, grid_fill, pairs, 0)
    if n_pairs < 0:
        stats[STAT_TOO_MANY] = max(stats[STAT_TOO_MANY], OVERFLOW_PROJECTILE_PAIRS)
        n_pairs = 0
    if projectile_normal and projectile_rigid and n_pairs > 0:
        # (ContactSet.projectile_normal) the sweeps' scratch is zero outside solve_pairs
        align_with_projectile_normals(pairs, n_pairs, xp, face_nodes, projectile_faces, disp)
    # target nodes near the projectile (from the list made with the faces': no unlisted node can have
    # reached the near box since its build; like the faces, the list draws on the nodes whose initial
    # position lay within the margin of the projectile's box at the build, which may have moved by up to
    # the slack since: a live gel node dragged further than the margin less the slack is not seen)
    n_listed = int(search[SEARCH_NODE_COUNT])
    in_play = np.empty(n_listed, np.uint8)
    _nodes_in_play(x, node_candidates, n_listed, near_lo, near_hi, node_slot_ptr, node_slots, alive, in_play)
    n_slaves = 0
    for q in range(n_listed):
        if in_play[q] == 0:
            continue
        if n_slaves >= slaves.shape[0]:
            stats[STAT_TOO_MANY] = max(stats[STAT_TOO_MANY], OVERFLOW_TARGET_NODES)
            break
        slaves[n_slaves] = node_candidates[q]
        n_slaves += 1
    _predict_nodes(slaves, n_slaves, x, v, mass, constrained, element_forces_flat, node_slot_ptr, node_slots,
                   f_ext, dt_avg, dt, xp)

    # target nodes against projectile faces (the master buffers are reused)
    n_proj = 0
    for i in range(projectile_faces.shape[0]):
        f = projectile_faces[i]
        sign = face_is_active(f, face_owner, face_other, alive)
        if sign == 0:
            continue
        masters[n_proj] = f
        signs[n_proj] = sign
        n_proj += 1
    projectile_sizes = np.empty(n_proj)
    _predict_faces(masters, n_proj, face_nodes, x, v, mass, constrained, element_forces_flat, node_slot_ptr,
                   node_slots, f_ext, dt_avg, dt, xp, projectile_sizes)
    psize = 1e300
    for i in range(n_proj):
        psize = min(psize, projectile_sizes[i])
    cell2 = max(2.0 * psize, 0.25 * projectile_radius)
    total = collect_pairs(xp, mass, face_nodes, signs, masters, n_proj, slaves, n_slaves, projectile_rigid,
                          False, 0.5, cell2, grid_origin, grid_dims, grid_ptr, grid_ids, grid_fill, pairs, n_pairs)
    if total < 0:
        stats[STAT_TOO_MANY] = max(stats[STAT_TOO_MANY], OVERFLOW_TARGET_PAIRS)
        total = n_pairs
    n_touched = solve_pairs(x, xp, v, mass, constrained, face_nodes, pairs, total, n_pairs, friction,
                            dt_old, dt, state, disp, f_ext, touched, 0, touched_flag, stats)
    for i in range(n_touched):
        n = touched[i]
        v_old[i, 0] = v[n, 0]; v_old[i, 1] = v[n, 1]; v_old[i, 2] = v[n, 2]
    size_for_dt = min(min_size, min_target_size) if n_target > 0 else min_target_size
    dt_limit = step_fraction * size_for_dt / vmax if vmax > 0.0 else 1e300
    return n_touched, dt_limit


@numba.njit(cache=True)
def contact_work(touched, n_touched, f_ext, v, v_old, dt_avg):
    """Work done by the contact forces over the step (trapezoid in velocity)."""
    w = 0.0
    for i in range(n_touched):
        n = touched[i]
        w += dt_avg * 0.5 * (f_ext[n, 0] * (v[n, 0] + v_old[i, 0]) + f_ext[n, 1] * (v[n, 1] + v_old[i, 1])
                             + f_ext[n, 2] * (v[n, 2] + v_old[i, 2]))
    return w
