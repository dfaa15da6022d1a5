"""Energy the projectile deposits per unit depth, dE/dx = -dKE/dz along the shot line.

The wound-ballistics energy-transfer profile (e.g. Bolliger et al. 2010, seed ref. 6): where along the
track the bullet hands its kinetic energy to the tissue. Here from the bullet's kinetic-energy history
KE(t) and its depth z(t) (centre of mass or leading point -- the caller's choice):

1. depth is made non-decreasing (running maximum): energy lost while the bullet does not advance (e.g.
   while it tumbles) is deposited at the depth it has reached;
2. KE is resampled on a fine uniform depth grid (10 points per bin) and averaged over depth bins of width
   `bin_width` (a box filter: suppresses solver noise without needing scipy);
3. dE/dx at each interior bin edge = -(mean KE of the next bin - mean KE of this bin) / bin width.

For KE linear in z within two bins this is exact; in general it is a central difference of the
box-filtered KE(z) and smooths features shorter than a bin. Units: J/m in, J/m out (x 0.01 for J/cm).
"""
from __future__ import annotations

import numpy as np


def energy_deposit_profile(depth, kinetic_energy, bin_width: float, max_depth: float | None = None,
                           samples_per_bin: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """(depth at bin edges (m), dE/dx (J/m)) from KE(t) and depth(t) histories (see module docstring).

    Only depths in [0, max_depth] are used (default: the deepest point reached).
    """
    depth = np.maximum.accumulate(np.asarray(depth, float))
    ke = np.asarray(kinetic_energy, float)
    inside = depth >= 0.0
    depth, ke = depth[inside], ke[inside]
    if len(depth) < 2:
        return np.zeros(0), np.zeros(0)
    max_depth = float(depth[-1]) if max_depth is None else min(max_depth, float(depth[-1]))
    # Keep the last sample of each plateau so the energy lost on it is counted at that depth.
    last_of_plateau = np.append(depth[1:] > depth[:-1], True)
    depth, ke = depth[last_of_plateau], ke[last_of_plateau]

    n_bins = int(np.floor(max_depth / bin_width + 1e-9))
    if n_bins < 2:
        return np.zeros(0), np.zeros(0)
    fine = (np.arange(n_bins * samples_per_bin) + 0.5) * (bin_width / samples_per_bin)
    bin_mean = np.interp(fine, depth, ke).reshape(n_bins, samples_per_bin).mean(axis=1)
    edges = np.arange(1, n_bins) * bin_width
    return edges, -np.diff(bin_mean) / bin_width


def total_energy_deposited(kinetic_energy) -> float:
    """Initial minus final kinetic energy, J (what the bullet lost in the block if it started at contact)."""
    ke = np.asarray(kinetic_energy, float)
    return float(ke[0] - ke[-1])
