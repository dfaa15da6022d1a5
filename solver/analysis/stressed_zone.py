"""Stressed zone: the live gelatin whose von Mises stress reaches a threshold (seed paper Fig. 6).

The seed paper plots "the maximum diameter of the edge of the wound channel which undergoes stress" vs
time and compares bullets: V-MAX vs 7N6 is 1.25x larger "inside the body" and 1.5x larger "in the
middle section" at the same time. We measure, per snapshot:

* `max_diameter`: 2 x the largest distance from the shot line of any live gelatin element whose von Mises
  stress is >= the threshold, over the whole block (or a depth range, e.g. excluding the back face where
  the 7N6's exit bulge dominates -- the paper's "inside" comparison), and the depth where it occurs;
* `section_diameter`: the same restricted to the elements that the plane z = z_section cuts (current
  positions), by default the mid-depth section z = L/2.

The edge of the zone is the iso-surface von Mises = threshold, found as a contour plot finds it: the
element stresses are averaged to the nodes (over the live gelatin elements around each node) and the
crossing is interpolated linearly along every element edge whose two nodes lie on either side of the
threshold; a node at or above the threshold counts as well (a zone that reaches the block's sides).
The radius is then continuous in the stress field, to a fraction of an element. (Until session 6 the
largest *centroid* radius of a stressed element was taken: it moved in steps of one element ring, ~8 %
on preview meshes, which decided several 3 % comparisons of issue #7 by a ring.) Symmetry models need
no correction: a quarter model's zone of radius r still has diameter 2r.

Default threshold: the seed paper does not state one. We tie it to the gelatin yield stress sigma_0 =
0.22 MPa (Zochowski 2019, physics_reference.md section 1c): at yield the gelatin starts to flow
plastically, i.e. it is being irreversibly disrupted, while stress below yield is elastic and recovers.
Because the gelatin model is (nearly) perfectly plastic, the return mapping holds von Mises *at* sigma_0
in every yielding element, so a strict "> sigma_0" test would flip on round-off; the default is therefore
0.9 sigma_0 = 0.198 MPa with ">=". Pass the case's own yield (times 0.9) when the gelatin card differs.
The scene's default threshold stays at the card's 0.22 MPa also for the default gelatin, whose flow
stress is calibrated to 0.8 MPa on the BB shot (solver/reference/materials.py): the zone then marks
where the published card says the gel starts to yield, which keeps the seed paper's comparison.
"""
from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

import solver.kernels  # noqa: F401  (numba's cache folder, and the kernel warm-up first: solver/kernels/warmup.py)

GELATIN_YIELD_STRESS_PA = 0.22e6
YIELD_FRACTION = 0.9
DEFAULT_THRESHOLD_PA = YIELD_FRACTION * GELATIN_YIELD_STRESS_PA


@dataclass
class StressedZone:
    max_diameter: float        # m, 0 if nothing reaches the threshold
    depth_of_max: float        # m, nan if nothing reaches the threshold
    section_diameter: float    # m, at z_section
    stressed_elements: int


# the 12 edges of a hexahedron (VTK_HEXAHEDRON node order)
HEX_EDGES = np.array([(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4),
                      (0, 4), (1, 5), (2, 6), (3, 7)])


@numba.njit(cache=True)
def _edge_point_radii(nodes, elements, chosen, nodal, threshold, z_lo, z_hi, on_corner):
    """Over the elements `chosen` (ids into elements): the largest distance from the shot line of
    the zone-edge points, i.e. the crossings nodal == threshold along their 12 edges (linear
    interpolation) and their corner nodes at or above the threshold, counting only points with
    z in [z_lo, z_hi]; returns (radius, z of that point), (-1, nan) if there is none. Points are
    visited in the order crossings (element, edge) then corner nodes by id, and the first of equal
    radii is kept, so the result is that of the vectorised form this replaced (session 22).
    on_corner: scratch (n_nodes,) uint8, left zeroed."""
    best = -1.0
    best_z = np.nan
    for q in range(chosen.shape[0]):
        e = chosen[q]
        for k in range(12):
            a = elements[e, HEX_EDGES[k, 0]]
            b = elements[e, HEX_EDGES[k, 1]]
            va = nodal[a]
            vb = nodal[b]
            if (va >= threshold) == (vb >= threshold):
                continue
            t = (threshold - va) / (vb - va)
            pz = nodes[a, 2] + t * (nodes[b, 2] - nodes[a, 2])
            if pz < z_lo or pz > z_hi:
                continue
            px = nodes[a, 0] + t * (nodes[b, 0] - nodes[a, 0])
            py = nodes[a, 1] + t * (nodes[b, 1] - nodes[a, 1])
            r = np.hypot(px, py)
            if r > best:
                best = r
                best_z = pz
        for c in range(8):
            on_corner[elements[e, c]] = 1
    for n in range(nodes.shape[0]):
        if on_corner[n] == 0:
            continue
        on_corner[n] = 0
        if not (nodal[n] >= threshold) or nodes[n, 2] < z_lo or nodes[n, 2] > z_hi:
            continue
        r = np.hypot(nodes[n, 0], nodes[n, 1])
        if r > best:
            best = r
            best_z = nodes[n, 2]
    return best, best_z


@numba.njit(cache=True)
def _zone_kernel(nodes, elements, von_mises, live_gelatin, z_section, threshold, z_lo, z_hi):
    """stressed_zone's work (see there) in one compiled pass: (max diameter, its depth, section
    diameter, stressed elements). The vectorised numpy form took 30-40 ms per call on the 7N6
    preview's 93 666 elements, 61 calls per run (2.4 s of a 43 s preview)."""
    n_nodes = nodes.shape[0]
    total = np.zeros(n_nodes)
    count = np.zeros(n_nodes, np.int64)
    n_stressed = 0
    for e in range(elements.shape[0]):
        if not live_gelatin[e]:
            continue
        value = von_mises[e]
        if value >= threshold:
            n_stressed += 1
        for c in range(8):
            total[elements[e, c]] += value
            count[elements[e, c]] += 1
    if n_stressed == 0:
        return 0.0, np.nan, 0.0, 0
    nodal = np.full(n_nodes, np.nan)
    for n in range(n_nodes):
        if count[n] > 0:
            nodal[n] = total[n] / count[n]
    # only elements with a node at or above the threshold hold a piece of the zone's edge; of
    # those, the ones the plane z = z_section cuts (current positions) hold the section's edge
    touched = np.empty(elements.shape[0], np.int64)
    cut = np.empty(elements.shape[0], np.int64)
    n_touched = 0
    n_cut = 0
    for e in range(elements.shape[0]):
        if not live_gelatin[e]:
            continue
        above = False
        z_min = np.inf
        z_max = -np.inf
        for c in range(8):
            n = elements[e, c]
            if nodal[n] >= threshold:
                above = True
            z_min = min(z_min, nodes[n, 2])
            z_max = max(z_max, nodes[n, 2])
        if above:
            touched[n_touched] = e
            n_touched += 1
            if z_min <= z_section and z_max >= z_section:
                cut[n_cut] = e
                n_cut += 1
    if n_touched == 0:      # stressed elements too isolated to lift any node average to the threshold
        return 0.0, np.nan, 0.0, n_stressed
    on_corner = np.zeros(n_nodes, np.uint8)
    radius, depth = _edge_point_radii(nodes, elements, touched[:n_touched], nodal, threshold, z_lo, z_hi, on_corner)
    max_d = 2.0 * radius if radius >= 0.0 else 0.0
    section_radius, _ = _edge_point_radii(nodes, elements, cut[:n_cut], nodal, threshold, -np.inf, np.inf,
                                          on_corner)
    section_d = 2.0 * section_radius if section_radius >= 0.0 else 0.0
    return max_d, depth, section_d, n_stressed


def stressed_zone(current_nodes: np.ndarray, elements: np.ndarray, von_mises: np.ndarray,
                  live_gelatin: np.ndarray, z_section: float, threshold: float = DEFAULT_THRESHOLD_PA,
                  z_range: tuple[float, float] | None = None) -> StressedZone:
    """Stressed-zone diameters of one snapshot (see module docstring); lengths in m, stress in Pa.

    `live_gelatin` marks elements that are gelatin and alive; `z_range` limits `max_diameter` to
    zone-edge points with z in [z_range[0], z_range[1]]. `stressed_elements` counts the live
    gelatin elements whose own stress reaches the threshold.
    """
    z_lo, z_hi = (-np.inf, np.inf) if z_range is None else (float(z_range[0]), float(z_range[1]))
    # one signature for every caller (the run's model arrays are float64 and int32)
    max_d, depth, section_d, n_stressed = _zone_kernel(
        np.ascontiguousarray(current_nodes, dtype=np.float64), np.ascontiguousarray(elements, dtype=np.int32),
        np.ascontiguousarray(von_mises, dtype=np.float64), np.ascontiguousarray(live_gelatin, dtype=np.bool_),
        float(z_section), float(threshold), z_lo, z_hi)
    return StressedZone(float(max_d), float(depth), float(section_d), int(n_stressed))


@dataclass
class StressedZoneHistory:
    time: np.ndarray
    max_diameter: np.ndarray
    depth_of_max: np.ndarray
    section_diameter: np.ndarray
    threshold: float
    z_section: float


def stressed_zone_history(times, snapshots, reference_nodes: np.ndarray, elements: np.ndarray,
                          is_gelatin: np.ndarray, block_length: float, threshold: float = DEFAULT_THRESHOLD_PA,
                          z_section: float | None = None, z_range=None) -> StressedZoneHistory:
    """Stressed zone vs time; `snapshots` yields (displacement, von_mises, alive) per time.

    `z_section` defaults to mid-depth L/2.
    """
    z_section = 0.5 * block_length if z_section is None else z_section
    is_gelatin = np.asarray(is_gelatin, bool)
    zones = [stressed_zone(reference_nodes + u, elements, vm, is_gelatin & np.asarray(alive, bool),
                           z_section, threshold, z_range) for u, vm, alive in snapshots]
    return StressedZoneHistory(
        time=np.asarray(times, float), max_diameter=np.array([z.max_diameter for z in zones]),
        depth_of_max=np.array([z.depth_of_max for z in zones]),
        section_diameter=np.array([z.section_diameter for z in zones]), threshold=threshold, z_section=z_section)


def ratio_at_time(time_a, values_a, time_b, values_b, at_time: float) -> float:
    """values_a / values_b at the same time (linear interpolation): e.g. V-MAX / 7N6 diameter."""
    a = np.interp(at_time, time_a, values_a)
    b = np.interp(at_time, time_b, values_b)
    return float(a / b) if b else float("nan")
