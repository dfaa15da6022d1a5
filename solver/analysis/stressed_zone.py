"""Stressed zone: the live gelatin whose von Mises stress reaches a threshold (seed paper Fig. 6).

The seed paper plots "the maximum diameter of the edge of the wound channel which undergoes stress" vs
time and compares bullets: V-MAX vs 7N6 is 1.25x larger "inside the body" and 1.5x larger "in the
middle section" at the same time. We measure, per snapshot:

* `max_diameter`: 2 x the largest distance from the shot line of any live gelatin element whose von Mises
  stress is >= the threshold, over the whole block (or a depth range, e.g. excluding the back face where
  the 7N6's exit bulge dominates -- the paper's "inside" comparison), and the depth where it occurs;
* `section_diameter`: the same restricted to the elements that the plane z = z_section cuts (current
  positions), by default the mid-depth section z = L/2.

Distances are measured at element centroids (current positions), so the diameter resolves to about one
element size and is biased low by up to one element (half an element on each side). Symmetry models need
no correction: a quarter model's zone of radius r still has diameter 2r.

Default threshold: the seed paper does not state one. We tie it to the gelatin yield stress sigma_0 =
0.22 MPa (Zochowski 2019, physics_reference.md section 1c): at yield the gelatin starts to flow
plastically, i.e. it is being irreversibly disrupted, while stress below yield is elastic and recovers.
Because the gelatin model is (nearly) perfectly plastic, the return mapping holds von Mises *at* sigma_0
in every yielding element, so a strict "> sigma_0" test would flip on round-off; the default is therefore
0.9 sigma_0 = 0.198 MPa with ">=". Pass the case's own yield (times 0.9) when the gelatin card differs.
The scene's default threshold stays at the card's 0.22 MPa also for the default gelatin, whose flow
stress is calibrated to 0.5 MPa on the BB shot (solver/reference/materials.py): the zone then marks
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


def stressed_zone(current_nodes: np.ndarray, elements: np.ndarray, von_mises: np.ndarray,
                  live_gelatin: np.ndarray, z_section: float, threshold: float = DEFAULT_THRESHOLD_PA,
                  z_range: tuple[float, float] | None = None) -> StressedZone:
    """Stressed-zone diameters of one snapshot (see module docstring); lengths in m, stress in Pa.

    `live_gelatin` marks elements that are gelatin and alive; `z_range` limits `max_diameter` to
    centroids with z in [z_range[0], z_range[1]].
    """
    stressed = np.flatnonzero(np.asarray(live_gelatin, bool) & (np.asarray(von_mises) >= threshold))
    if len(stressed) == 0:
        return StressedZone(0.0, float("nan"), 0.0, 0)
    corners = current_nodes[elements[stressed]]                   # (k, 8, 3)
    centroids = corners.mean(axis=1)
    r = radial_distance(centroids)

    in_range = np.ones(len(stressed), bool)
    if z_range is not None:
        in_range = (centroids[:, 2] >= z_range[0]) & (centroids[:, 2] <= z_range[1])
    if in_range.any():
        i = np.flatnonzero(in_range)[np.argmax(r[in_range])]
        max_d, depth = 2.0 * float(r[i]), float(centroids[i, 2])
    else:
        max_d, depth = 0.0, float("nan")

    cut = (corners[:, :, 2].min(axis=1) <= z_section) & (corners[:, :, 2].max(axis=1) >= z_section)
    section_d = 2.0 * float(r[cut].max()) if cut.any() else 0.0
    return StressedZone(max_d, depth, section_d, int(len(stressed)))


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
