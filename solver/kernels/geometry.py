"""Element geometry checks used when a model is built (serial numba; run once, not per cycle)."""
import numpy as np
import numba

from solver.kernels.hex8 import characteristic_length, volume_gradients

# the three edge neighbours of each corner, ordered so that a valid hex has positive
# corner Jacobians det[x_b - x_a, x_c - x_a, x_d - x_a]
CORNER_NEIGHBOURS = np.array([[1, 3, 4], [2, 0, 5], [3, 1, 6], [0, 2, 7],
                              [7, 5, 0], [4, 6, 1], [5, 7, 2], [6, 4, 3]], dtype=np.int64)


@numba.njit(cache=True)
def hex_volumes_and_lengths(nodes, elements):
    """Volume and time-step length (volume over the largest face, hex8.characteristic_length) of
    each hex."""
    xe = np.empty((3, 8)); b = np.empty((3, 8))
    volumes = np.empty(elements.shape[0])
    lengths = np.empty(elements.shape[0])
    for e in range(elements.shape[0]):
        for a in range(8):
            for i in range(3):
                xe[i, a] = nodes[elements[e, a], i]
        volumes[e] = volume_gradients(xe, b)
        lengths[e] = characteristic_length(xe, volumes[e])
    return volumes, lengths


@numba.njit(cache=True)
def hex_volumes(nodes, elements):
    return hex_volumes_and_lengths(nodes, elements)[0]


@numba.njit(cache=True)
def _first_bad(nodes, elements, check_corners):
    xe = np.empty((3, 8)); b = np.empty((3, 8))
    for e in range(elements.shape[0]):
        for a in range(8):
            for other in range(a + 1, 8):
                if elements[e, a] == elements[e, other]:
                    return e, 1
        for a in range(8):
            for i in range(3):
                xe[i, a] = nodes[elements[e, a], i]
        volume = volume_gradients(xe, b)
        if not (volume > 0.0):
            return e, 2
        if not check_corners:
            continue
        for a in range(8):
            n1 = CORNER_NEIGHBOURS[a, 0]; n2 = CORNER_NEIGHBOURS[a, 1]; n3 = CORNER_NEIGHBOURS[a, 2]
            ux = xe[0, n1] - xe[0, a]; uy = xe[1, n1] - xe[1, a]; uz = xe[2, n1] - xe[2, a]
            vx = xe[0, n2] - xe[0, a]; vy = xe[1, n2] - xe[1, a]; vz = xe[2, n2] - xe[2, a]
            wx = xe[0, n3] - xe[0, a]; wy = xe[1, n3] - xe[1, a]; wz = xe[2, n3] - xe[2, a]
            det = ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx) + uz * (vx * wy - vy * wx)
            if not (det > 0.0):
                return e, 3
    return -1, 0


_REASONS = {1: "degenerate (a node is repeated)", 2: "inverted (zero or negative volume)",
            3: "inverted or folded (non-positive Jacobian at a corner)"}


def first_bad_element(nodes, elements, check_corners: bool = True) -> tuple[int, str]:
    """(index, reason) of the first invalid element, or (-1, ''). Corner Jacobians are checked
    unless check_corners is False (volume and repeated nodes always are)."""
    e, code = _first_bad(np.ascontiguousarray(nodes, dtype=np.float64),
                         np.ascontiguousarray(elements, dtype=np.int32), check_corners)
    return int(e), _REASONS.get(int(code), "")
