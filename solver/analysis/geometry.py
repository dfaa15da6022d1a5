"""Mesh helpers shared by the analyses: element centroids and volumes, radial distance from the
shot line (the z axis) and detection of half / quarter symmetry models.

Symmetry matters only for quantities built from areas or volumes (a quarter model holds a quarter of
each slice, so areas are multiplied by 4). Radii and diameters measured as distances from the shot line
need no correction: a quarter model's zone of radius r still has diameter 2r.
"""
from __future__ import annotations

import numpy as np

SYMMETRY_AREA_FACTOR = {"full": 1.0, "half": 2.0, "quarter": 4.0}


def element_centroids(points: np.ndarray, elements: np.ndarray) -> np.ndarray:
    """Mean of each element's 8 nodes, shape (ne, 3)."""
    return points[elements].mean(axis=1)


def radial_distance(points: np.ndarray) -> np.ndarray:
    """Distance from the shot line (z axis): sqrt(x^2 + y^2)."""
    return np.hypot(points[..., 0], points[..., 1])


def detect_symmetry(reference_nodes: np.ndarray, rel_tol: float = 1e-9) -> str:
    """'quarter' if the model keeps only x >= 0 and y >= 0, 'half' if only y >= 0, else 'full'."""
    span = float(np.ptp(reference_nodes, axis=0).max()) or 1.0
    tol = rel_tol * span
    y_only_positive = reference_nodes[:, 1].min() >= -tol
    x_only_positive = reference_nodes[:, 0].min() >= -tol
    if y_only_positive and x_only_positive:
        return "quarter"
    if y_only_positive:
        return "half"
    return "full"


def depth_bins(block_length: float, bin_width: float) -> np.ndarray:
    """Bin edges from the front face z=0 to the back face z=L (the last bin may be narrower)."""
    n = max(1, int(np.ceil(block_length / bin_width - 1e-9)))
    return np.minimum(np.arange(n + 1) * bin_width, block_length)
