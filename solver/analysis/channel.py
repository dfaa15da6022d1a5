"""Wound channel geometry vs depth: the permanent channel and the temporary cavity.

Permanent channel (the material destroyed, i.e. gelatin elements eroded by the failure criterion):
    per depth slice [z_k, z_k+1) of the *reference* mesh, eroded volume V_k (elements binned by reference
    centroid z, multiplied by 2 or 4 for half / quarter models) gives the eroded cross-section area
    A_k = V_k / (z_k+1 - z_k) and the **equivalent radius** r_eq = sqrt(A_k / pi) -- the radius of a circular
    channel with the same area. This is the primary measure: it is mesh-robust and counts every eroded
    element. Also reported: `max_radius`, the largest distance of an eroded element centroid from the shot
    line (sensitive to single outlying eroded elements and biased low by about half an element).

Temporary cavity (the channel opened up while the gelatin moves outward, seconds later it closes):
    per snapshot and depth slice (binned by *current* node z), the space around the shot line that no live
    gelatin occupies. Live gelatin nodes (nodes of alive gelatin elements, current positions) are sorted
    into angular sectors around the shot line; in each sector the cavity wall is the innermost live node
    (smallest distance from the shot line). `max_opening` is the largest wall distance over the sectors (the
    widest opening), `mean_opening` the sector average. A live node within a quarter element of the shot
    line closes the slice (opening 0). The bullet does not count as gelatin, so the cavity includes the
    space the bullet itself occupies. Resolution: one element size.

All lengths in m; radii (multiply by 2 for the diameter -- symmetry models need no correction for radii).
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from solver.analysis.geometry import SYMMETRY_AREA_FACTOR, detect_symmetry, element_centroids, radial_distance
from solver.model import element_geometry

SECTOR_START = {"full": -np.pi, "half": 0.0, "quarter": 0.0}
SECTOR_SPAN = {"full": 2 * np.pi, "half": np.pi, "quarter": np.pi / 2}


@dataclass
class ChannelProfile:
    depth: np.ndarray               # bin centres, m
    equivalent_radius: np.ndarray   # m, from eroded area per slice
    max_radius: np.ndarray          # m, outermost eroded centroid (0 where nothing eroded)
    eroded_area: np.ndarray         # m^2, full-model equivalent


def permanent_channel(reference_nodes: np.ndarray, elements: np.ndarray, alive: np.ndarray,
                      is_gelatin: np.ndarray, z_edges: np.ndarray, symmetry: str | None = None) -> ChannelProfile:
    """Permanent channel radius vs depth from the eroded gelatin elements (see module docstring)."""
    symmetry = symmetry or detect_symmetry(reference_nodes)
    z_edges = np.asarray(z_edges, float)
    eroded = np.flatnonzero(np.asarray(is_gelatin, bool) & ~np.asarray(alive, bool))
    centroids = element_centroids(reference_nodes, elements[eroded])
    volumes = element_geometry(reference_nodes, elements[eroded])[0] * SYMMETRY_AREA_FACTOR[symmetry]
    n_bins = len(z_edges) - 1
    k = np.digitize(centroids[:, 2], z_edges) - 1
    inside = (k >= 0) & (k < n_bins)
    area = np.bincount(k[inside], weights=volumes[inside], minlength=n_bins) / np.diff(z_edges)
    max_radius = np.zeros(n_bins)
    np.maximum.at(max_radius, k[inside], radial_distance(centroids[inside]))
    return ChannelProfile(depth=0.5 * (z_edges[1:] + z_edges[:-1]), equivalent_radius=np.sqrt(area / np.pi),
                          max_radius=max_radius, eroded_area=area)


def typical_element_size(reference_nodes: np.ndarray, elements: np.ndarray) -> float:
    """Median edge length (edges 0-1, 0-3, 0-4 of each hex)."""
    x = reference_nodes[elements]
    edges = np.linalg.norm(x[:, [1, 3, 4]] - x[:, [0]], axis=-1)
    return float(np.median(edges))


def live_gelatin_nodes(elements: np.ndarray, alive: np.ndarray, is_gelatin: np.ndarray) -> np.ndarray:
    """Indices of nodes that belong to at least one alive gelatin element."""
    return np.unique(elements[np.asarray(alive, bool) & np.asarray(is_gelatin, bool)])


def cavity_opening(current_nodes: np.ndarray, elements: np.ndarray, alive: np.ndarray,
                   is_gelatin: np.ndarray, z_edges: np.ndarray, symmetry: str = "full",
                   n_sectors: int = 16, axis_tol: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(max_opening, mean_opening) per depth bin at one snapshot, m (see module docstring).

    `n_sectors` counts sectors around the full circle (a quarter model uses n_sectors/4 of them);
    `axis_tol` is the distance within which a live node closes the slice (use a quarter element).
    Bins without any live gelatin node give nan.
    """
    z_edges = np.asarray(z_edges, float)
    n_bins = len(z_edges) - 1
    used_sectors = max(1, int(round(n_sectors * SECTOR_SPAN[symmetry] / (2 * np.pi))))
    p = current_nodes[live_gelatin_nodes(elements, alive, is_gelatin)]
    k = np.digitize(p[:, 2], z_edges) - 1
    keep = (k >= 0) & (k < n_bins)
    p, k = p[keep], k[keep]
    r = radial_distance(p)
    angle = (np.arctan2(p[:, 1], p[:, 0]) - SECTOR_START[symmetry]) % (2 * np.pi)
    sector = np.minimum((angle / SECTOR_SPAN[symmetry] * used_sectors).astype(int), used_sectors - 1)

    wall = np.full(n_bins * used_sectors, np.inf)
    np.minimum.at(wall, k * used_sectors + sector, r)
    wall = wall.reshape(n_bins, used_sectors)
    wall[np.isinf(wall)] = np.nan                      # sector without live gelatin in this slice
    closed = np.zeros(n_bins, bool)
    closed[k[r <= axis_tol]] = True
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-nan bins (no gelatin there) are expected
        max_opening = np.nanmax(wall, axis=1)
        mean_opening = np.nanmean(wall, axis=1)
    max_opening[closed] = 0.0
    mean_opening[closed] = 0.0
    return max_opening, mean_opening


@dataclass
class CavityHistory:
    time: np.ndarray            # s, (nt,)
    depth: np.ndarray           # bin centres, m, (nb,)
    max_opening: np.ndarray     # m, (nt, nb)
    mean_opening: np.ndarray    # m, (nt, nb)

    @property
    def max_over_time(self) -> np.ndarray:
        """Largest opening each slice ever reached (the temporary-cavity profile), m."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return np.nanmax(self.max_opening, axis=0)


def temporary_cavity(times, snapshots, reference_nodes: np.ndarray, elements: np.ndarray,
                     is_gelatin: np.ndarray, z_edges: np.ndarray, symmetry: str | None = None,
                     n_sectors: int = 16) -> CavityHistory:
    """Cavity opening vs depth and time; `snapshots` yields (displacement (nn,3), alive (ne,)) per time."""
    symmetry = symmetry or detect_symmetry(reference_nodes)
    axis_tol = 0.25 * typical_element_size(reference_nodes, elements)
    rows = [cavity_opening(reference_nodes + u, elements, alive, is_gelatin, z_edges, symmetry,
                           n_sectors, axis_tol) for u, alive in snapshots]
    z_edges = np.asarray(z_edges, float)
    return CavityHistory(time=np.asarray(times, float), depth=0.5 * (z_edges[1:] + z_edges[:-1]),
                         max_opening=np.array([r[0] for r in rows]), mean_opening=np.array([r[1] for r in rows]))
