"""Time subcycling: elements and nodes far from the bullet take 2 or 4 fine steps at once.

The global explicit step is set by a few crushed gel cells at the bullet's nose and the contact,
while most of the block could step 3-5x longer (7N6 preview: 79-95 % of the elements could take
4 fine steps at 0.1-0.3 ms). This is the nodal partition with integer step ratios of Belytschko,
Yen & Mullen 1979 ("Mixed methods for time integration", CMAME 17/18) as LS-DYNA's
*CONTROL_SUBCYCLE uses it, with power-of-two levels:

- a major cycle is 2^MAX_LEVEL fine steps (substeps, `phase` 0, 1, ...);
- element e has level k_e: it is updated when the phase is a multiple of 2^k_e, so k_e = 0 every
  fine step, k_e = 2 once per major cycle; in between its nodal forces are held;
- a node takes the smallest level of its live elements (a node is never behind an element that
  reads it: every element update sees synchronised nodes), 0 near the projectile (the contact
  moves those nodes every step), the smallest level of its tie group (ties.py: slave and masters
  move together); it is moved at the last substep of each of its periods, by the time the period
  took, with the force of the period's start and the central difference of its own step sizes
  (v += (h_old + h)/2 f/m, x += h v). Moving it at the end rather than the start lets the fine
  steps shrink inside a major cycle as the crushed cells at the nose ask, while the coarse nodes
  still land on the cycle's end, where every node is synchronised;
- at its next update an element of level k takes as its velocity field the displacement of its
  nodes since its last update divided by the interval (exact increment of the configuration, so the
  strain increment and the hourglass rates of an element whose nodes moved in finer steps are those
  of its actual motion, Hughes & Winget 1980 objectivity kept); after a single fine step it reads
  the nodal velocities, as without subcycling. The positions at its last update come from one
  snapshot of the node positions per level k >= 1, taken after the element pass of every substep
  that updates level k (snapshot_positions): all elements of a level are updated at the same
  substeps, and the levels change only after a cycle's first pass, which updates every element and
  refreshes every snapshot. (A copy of its 8 nodes per element, 192 bytes written at each update,
  made a subcycled update 1.38x as dear as a plain one: 25.6 against 18.5 ms for a pass over the
  7N6 preview's 93 666 elements, timed interleaved in one process; with the snapshots, and the
  element's time of update stored at the end of its update, 1.15x: 20.0 against 17.5 ms, session 13);
- levels are assigned after the first element pass of each major cycle (every element is updated
  there, with its fresh stable step dt_e): the cycle's step dt is safety x min(dt_e) or the
  contact's limit (which often holds it lower: 7N6 preview at 0.2 ms, 0.22 us against 0.9 x
  0.40 us), or the fraction of it that costs least per unit of simulated time (solver/cycle_step.py:
  a step a few per cent shorter can lift most cells one level up), and k_e is the largest
  k <= MAX_LEVEL with safety dt_e >= LEVEL_MARGIN 2^k dt; the
  later substeps take safety x min(dt_e / 2^k_e) over the elements updated in them, the contact's
  limit, and never more than the cycle's earlier substeps, so an element's whole period stays
  within its own Courant limit, and the margin leaves room for its step to shrink before its
  next update (levels taken from the step of the last update let the compression wave ahead of
  the bullet pull the fine step down: 14 % more steps on the 7N6 preview).
Selective-reduced (metal) elements and failing cells stay at level 0. The run only stops at the end
of a major cycle (or anywhere in a cycle whose elements are all at level 0), where all nodes are
synchronised, so outputs and histories see one configuration; each element's energy and each
node's kinetic energy are those of its last update.

The energy balance is not exact at level interfaces (a held force acts on a node that moves in
finer steps; Belytschko et al. 1979, Daniel 1997): the audit reports it; the effect pairs
(tests/physics/test_effect_reductions.py) hold the headline results within 3 %.
"""
import numpy as np
import numba
from numba import prange

from solver.cycle_step import MIN_STEP_FRACTION, STEP_CHOICES_PER_OCTAVE, cheapest_step_fraction
from solver.erosion import ALIVE
from solver.materials import params as P

MAX_LEVEL = 2            # levels 0, 1, 2: 1, 2 or 4 fine steps per update (3 measured: more steps, 0.62-0.80 of the updates against 0.53-0.74)
# an element takes level k only if its step is this much above 2^k min(dt). The later substeps' own limit
# (dt_e / 2^k_e of the elements they update) already holds a cell's period inside its Courant limit, so the
# margin is not needed for stability, and without it the 7N6 preview took 0.84x the element updates (4 356
# steps, 0.530 of the updates against 4 216 and 0.653; time loop 34.0 against 38.8 s at 2 threads) and the
# standard 214.3 against 228.1 s, all validation cases passing. But the full hard cases' tip penetration
# (gate 0.2 of a cell) moved with it, and not monotonically: short_block_exit 0.319 / 0.109 / 0.105 / 0.105
# / 0.108 / 0.108 and graded_ar10 0.109 / 0.321 / 0.195 / 0.195 / 0.168 / 0.168 at margins 1.0 / 1.05 / 1.1 /
# 1.15 / 1.2 / 1.25 (session 22): which fine step a crushed axis cell meets the tip on decides it. Kept at
# 1.25, the setting with the most headroom on both gates.
LEVEL_MARGIN = 1.25
# nodes within this many projectile radii of its bounding box stay at level 0. 4 until session 16; with
# the calibrated gel (G 2.55 MPa, flow stress 0.8 MPa) the short-block hard case (7N6 918 m/s, 25 mm
# block) subcycled with 4 put a tip node 0.24-0.29 of a cell inside an intact axis cell (gate 0.2; plain
# 0.08-0.09) at three impact speeds 0.5 m/s apart: the gel just ahead of the zone, stepped coarsely while
# the precursor wave crossed it, met the tip in a different state. With 6 (and 8) the same three runs
# give the plain run's 0.081-0.090 (session 17)
ZONE_RADII = 6.0

# slots of the subcycling state vector (float64); SUB_ELAPSED + k: time since the start of the
# current period of level k; SUB_MIN_STEP_FRACTION: the shortest step the cycle may choose, as a fraction of
# the stable one (solver/cycle_step.py; 1.0: always the stable step)
SUB_PHASE, SUB_DT, SUB_MAX_LEVEL, SUB_ZONE, SUB_COARSEST, SUB_UPDATES, SUB_FULL_UPDATES = 0, 1, 2, 3, 4, 5, 6
SUB_MIN_STEP_FRACTION = 7
SUB_ELAPSED = 8
# SUB_ELEMENT_COUNTS + k: live elements at level k, counted when the cycle's levels were assigned; the element
# pass chooses its chunk order from them (schedule.substep_stride)
SUB_ELEMENT_COUNTS = SUB_ELAPSED + MAX_LEVEL + 1
N_SUB = SUB_ELEMENT_COUNTS + MAX_LEVEL + 1


def new_subcycle_state(n_elements: int, n_nodes: int, on: bool, zone_radius: float = 0.0):
    """The arrays run_cycles takes as `subcycle`: (state, element level, element time of last
    update, element stable step, node positions at the last update of each level 1..MAX_LEVEL
    (MAX_LEVEL, nn, 3), node level, node last step). Off: empty arrays (the loop is compiled once
    for both)."""
    state = np.zeros(N_SUB)
    state[SUB_MAX_LEVEL] = MAX_LEVEL
    state[SUB_MIN_STEP_FRACTION] = MIN_STEP_FRACTION
    state[SUB_ZONE] = zone_radius
    if not on:
        return (state, np.zeros(0, np.int8), np.zeros(0), np.zeros(0), np.zeros((0, 0, 3)), np.zeros(0, np.int8),
                np.zeros(0))
    return (state, np.zeros(n_elements, np.int8), np.zeros(n_elements), np.zeros(n_elements),
            np.zeros((MAX_LEVEL, n_nodes, 3)), np.zeros(n_nodes, np.int8), np.zeros(n_nodes))


@numba.njit(parallel=True, cache=True)
def snapshot_positions(x_snapshot, x, phase):
    """After the element pass of substep `phase`: the positions its updated levels k >= 1 (those
    with 2^k dividing the phase) start their next interval from."""
    n_nodes = x.shape[0]
    for k in range(1, x_snapshot.shape[0] + 1):
        if phase & ((1 << k) - 1) != 0:
            continue
        snapshot = x_snapshot[k - 1]
        for n in prange(n_nodes):
            snapshot[n, 0] = x[n, 0]; snapshot[n, 1] = x[n, 1]; snapshot[n, 2] = x[n, 2]


CHUNK = 2048


# the cycle's step: the stable one or the fraction of it that costs least (solver/cycle_step.py, shared with
# the cost estimate); its candidates' thresholds are the edges of the histogram assign_levels fills
_cheapest_step_fraction = numba.njit(cache=True)(cheapest_step_fraction)


@numba.njit(parallel=True, cache=True)
def assign_levels(state, elem_level, elem_dt_stable, node_level, alive, material, mp, conn, x,
                  node_slot_ptr, node_slots, projectile_nodes, tie_slaves, tie_masters, dt_reference):
    """Levels for the major cycle that starts now (see the module text), right after its first
    element pass: elem_dt_stable holds every element's fresh stable step, dt_reference is the
    stable step over the safety factor (the element step it corresponds to). Returns the fraction of
    the stable step the levels were assigned for, the one that costs least (cheapest_step_fraction;
    1.0 or below): the cycle steps at that fraction of the stable step."""
    n_elements = conn.shape[0]
    n_nodes = x.shape[0]
    max_level = int(state[SUB_MAX_LEVEL])
    n_chunks = (n_elements + CHUNK - 1) // CHUNK
    # the projectile's box, grown by the zone radius: nodes there stay at level 0
    lo0 = 1e300; lo1 = 1e300; lo2 = 1e300; hi0 = -1e300; hi1 = -1e300; hi2 = -1e300
    for k in range(projectile_nodes.shape[0]):
        n = projectile_nodes[k]
        lo0 = min(lo0, x[n, 0]); lo1 = min(lo1, x[n, 1]); lo2 = min(lo2, x[n, 2])
        hi0 = max(hi0, x[n, 0]); hi1 = max(hi1, x[n, 1]); hi2 = max(hi2, x[n, 2])
    zone = state[SUB_ZONE]
    lo0 -= zone; lo1 -= zone; lo2 -= zone; hi0 += zone; hi1 += zone; hi2 += zone
    valid = dt_reference > 0.0 and dt_reference < 1e300
    reference = LEVEL_MARGIN * dt_reference
    n_bins = max_level * STEP_CHOICES_PER_OCTAVE
    edges = np.empty(n_bins + 1)
    for i in range(n_bins + 1):
        edges[i] = 2.0 ** (i / STEP_CHOICES_PER_OCTAVE)
    histograms = np.zeros((n_chunks, n_bins + 1), np.int64)     # (the last column: above the top edge)
    live_counts = np.zeros(n_chunks, np.int64)
    # pass 0: node_level starts as the zone flag, 0 inside the projectile's box and max_level outside; the
    # element passes read it as the flag, and the nodes' levels are lowered from there (pass 3). (Testing the
    # box once per node instead of at every element's 8 corners, and pass 3 as it is: 5.8 against 11.4 ms a
    # cycle on the 7N6 `standard` at 0.15 ms, 0.90 against 1.14 ms on the `preview` at 0.3 ms, medians of 15
    # interleaved calls, 2 threads, session 33; the same levels)
    n_node_chunks = (n_nodes + CHUNK - 1) // CHUNK
    for c in prange(n_node_chunks):
        for n in range(c * CHUNK, min((c + 1) * CHUNK, n_nodes)):
            inside = lo0 <= x[n, 0] <= hi0 and lo1 <= x[n, 1] <= hi1 and lo2 <= x[n, 2] <= hi2
            node_level[n] = 0 if inside else max_level
    # pass 1: which cells may take a coarse level at all (elem_level = max_level) and the histogram of
    # their steps over the range the candidate steps can reach (y >= 1: level 1 at half the stable step)
    for c in prange(n_chunks):
        live = 0
        for e in range(c * CHUNK, min((c + 1) * CHUNK, n_elements)):
            if alive[e] > 0.0:
                live += 1
            cap = 0
            # a failing cell (0 < alive < 1) stays at level 0: its step grows as its force fades
            # (solver/erosion.failing_element_time_step), and a coarse level would hold its fading
            # force over several fine steps
            if alive[e] >= ALIVE and valid and mp[material[e], P.ELEMENT_FORMULATION] != P.SELECTIVE_REDUCED:
                y = elem_dt_stable[e] / reference
                if y >= 1.0:
                    cap = max_level
                    for a in range(8):
                        if node_level[conn[e, a]] == 0:       # a corner in the projectile's zone (pass 0)
                            cap = 0
                            break
                    if cap > 0:
                        # (bin i: edges[i] <= y < edges[i + 1]; the last: at or above the top edge)
                        histograms[c, np.searchsorted(edges, y, side="right") - 1] += 1
            elem_level[e] = cap
        live_counts[c] = live
    fraction = 1.0
    if valid:
        # each bin stands for its cells at its lower edge: for the candidate steps, whose thresholds are
        # edges too, that is exact (the last column holds the cells above the top edge)
        weight = np.zeros(n_bins + 1)
        n_live = 0
        for c in range(n_chunks):
            n_live += live_counts[c]
            for i in range(n_bins + 1):
                weight[i] += histograms[c, i]
        fraction = _cheapest_step_fraction(edges, weight, n_live, n_elements, max_level,
                                           state[SUB_MIN_STEP_FRACTION])
    reference = reference * fraction
    # pass 2: the largest level k <= the cap with dt_e >= LEVEL_MARGIN 2^k x the chosen reference
    finer_counts = np.zeros(n_chunks, np.int64)        # live elements below max_level, for pass 3
    for c in prange(n_chunks):
        finer = 0
        for e in range(c * CHUNK, min((c + 1) * CHUNK, n_elements)):
            if elem_level[e] > 0:
                ratio = elem_dt_stable[e] / reference
                level = 0
                bound = 2.0
                while level < max_level and ratio >= bound:
                    level += 1
                    bound *= 2.0
                elem_level[e] = level
            if elem_level[e] < max_level and alive[e] > 0.0:
                finer += 1
        finer_counts[c] = finer
    # pass 3: a node takes the smallest level of its live elements (the zone's nodes are at 0 already). Where
    # few elements are finer than max_level (the 7N6 `standard`: 43 k of 378 k) they lower their nodes, in
    # one thread (two elements share nodes; the minimum does not depend on the order); otherwise (the
    # `preview`, mostly at level 1 under a handful at 2) every node takes the minimum over its element slots,
    # over the threads. The same levels either way
    n_finer = 0
    for c in range(n_chunks):
        n_finer += finer_counts[c]
    if 2 * n_finer < n_nodes:
        for e in range(n_elements):
            level = elem_level[e]
            if level < max_level and alive[e] > 0.0:
                for a in range(8):
                    n = conn[e, a]
                    if level < node_level[n]:
                        node_level[n] = level
    else:
        for c in prange(n_node_chunks):
            for n in range(c * CHUNK, min((c + 1) * CHUNK, n_nodes)):
                level = node_level[n]
                if level == 0:
                    continue
                for k in range(node_slot_ptr[n], node_slot_ptr[n + 1]):
                    e = node_slots[k] // 8
                    if alive[e] > 0.0 and elem_level[e] < level:
                        level = elem_level[e]
                node_level[n] = level
    # a tied slave and its two masters move together (ties.py): one level, the smallest
    for _ in range(8):
        changed = False
        for t in range(tie_slaves.shape[0]):
            s = tie_slaves[t]; m0 = tie_masters[t, 0]; m1 = tie_masters[t, 1]
            level = min(node_level[s], min(node_level[m0], node_level[m1]))
            if node_level[s] != level or node_level[m0] != level or node_level[m1] != level:
                node_level[s] = level; node_level[m0] = level; node_level[m1] = level
                changed = True
        if not changed:
            break
    coarsest = 0
    for n in range(n_nodes):
        coarsest = max(coarsest, int(node_level[n]))
    state[SUB_COARSEST] = coarsest
    return fraction


@numba.njit(cache=True)
def level_counts(elem_level, alive, max_level):
    """Live elements per level (for the summary and the tests)."""
    counts = np.zeros(max_level + 1, np.int64)
    for e in range(elem_level.shape[0]):
        if alive[e] > 0.0:
            counts[elem_level[e]] += 1
    return counts
