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

import numpy as np

from solver.analysis.geometry import radial_distance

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


def nodal_average(n_nodes: int, elements: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Mean of the element values around each node (NaN where no element of `elements` touches it)."""
    nodes = elements.ravel()
    total = np.bincount(nodes, weights=np.repeat(values, elements.shape[1]), minlength=n_nodes)
    count = np.bincount(nodes, minlength=n_nodes)
    with np.errstate(invalid="ignore", divide="ignore"):
        return total / count


def _zone_edge_points(nodes: np.ndarray, elements: np.ndarray, nodal: np.ndarray, threshold: float) -> np.ndarray:
    """Points on the iso-surface nodal == threshold along the edges of `elements`, and the nodes at
    or above it (k, 3)."""
    a = elements[:, HEX_EDGES[:, 0]].ravel()
    b = elements[:, HEX_EDGES[:, 1]].ravel()
    va, vb = nodal[a], nodal[b]
    crossing = (va >= threshold) != (vb >= threshold)
    a, b, va, vb = a[crossing], b[crossing], va[crossing], vb[crossing]
    t = ((threshold - va) / (vb - va))[:, None]
    points = nodes[a] + t * (nodes[b] - nodes[a])
    corners = np.unique(elements.ravel())
    above = corners[nodal[corners] >= threshold]
    return np.concatenate([points, nodes[above]])


def stressed_zone(current_nodes: np.ndarray, elements: np.ndarray, von_mises: np.ndarray,
                  live_gelatin: np.ndarray, z_section: float, threshold: float = DEFAULT_THRESHOLD_PA,
                  z_range: tuple[float, float] | None = None) -> StressedZone:
    """Stressed-zone diameters of one snapshot (see module docstring); lengths in m, stress in Pa.

    `live_gelatin` marks elements that are gelatin and alive; `z_range` limits `max_diameter` to
    zone-edge points with z in [z_range[0], z_range[1]]. `stressed_elements` counts the live
    gelatin elements whose own stress reaches the threshold.
    """
    live = np.flatnonzero(np.asarray(live_gelatin, bool))
    vm = np.asarray(von_mises, float)
    n_stressed = int(np.count_nonzero(vm[live] >= threshold))
    if n_stressed == 0:
        return StressedZone(0.0, float("nan"), 0.0, 0)
    nodal = nodal_average(len(current_nodes), elements[live], vm[live])
    # only elements with a node at or above the threshold hold a piece of the zone's edge
    touched = live[(nodal[elements[live]] >= threshold).any(axis=1)]
    if len(touched) == 0:      # stressed elements too isolated to lift any node average to the threshold
        return StressedZone(0.0, float("nan"), 0.0, n_stressed)
    points = _zone_edge_points(current_nodes, elements[touched], nodal, threshold)
    r = radial_distance(points)

    in_range = np.ones(len(points), bool)
    if z_range is not None:
        in_range = (points[:, 2] >= z_range[0]) & (points[:, 2] <= z_range[1])
    if in_range.any():
        i = np.flatnonzero(in_range)[np.argmax(r[in_range])]
        max_d, depth = 2.0 * float(r[i]), float(points[i, 2])
    else:
        max_d, depth = 0.0, float("nan")

    # the section z = z_section: the zone's edge inside the elements that the plane cuts
    corners_z = current_nodes[elements[touched], 2]
    cut = touched[(corners_z.min(axis=1) <= z_section) & (corners_z.max(axis=1) >= z_section)]
    section_d = 0.0
    if len(cut):
        section_points = _zone_edge_points(current_nodes, elements[cut], nodal, threshold)
        section_d = 2.0 * float(radial_distance(section_points).max()) if len(section_points) else 0.0
    return StressedZone(max_d, depth, section_d, n_stressed)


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
