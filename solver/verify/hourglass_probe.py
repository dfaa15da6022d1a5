"""Evaluate only the FB hourglass forces of a velocity field (for the orthogonality check)."""
import numpy as np
import numba

from solver.kernels.hex8 import add_viscous_hourglass, volume_gradients


@numba.njit(cache=False)
def _max_hourglass(nodes, elements, velocity):
    xe = np.empty((3, 8)); ve = np.empty((3, 8)); b = np.empty((3, 8)); fe = np.empty((3, 8))
    largest = 0.0
    scale = 0.0
    for e in range(elements.shape[0]):
        for a in range(8):
            for i in range(3):
                xe[i, a] = nodes[elements[e, a], i]
                ve[i, a] = velocity[elements[e, a], i]
                fe[i, a] = 0.0
        volume = volume_gradients(xe, b)
        add_viscous_hourglass(xe, ve, b, 1.0 / volume, 1.0, fe)
        for a in range(8):
            for i in range(3):
                largest = max(largest, abs(fe[i, a]))
                scale = max(scale, abs(ve[i, a]))
    return largest, scale


def max_hourglass_force(nodes, elements, velocity):
    """(max |f_hg| with unit coefficient, max |v|) over all elements."""
    return _max_hourglass(np.ascontiguousarray(nodes, np.float64), np.ascontiguousarray(elements, np.int32),
                          np.ascontiguousarray(velocity, np.float64))
