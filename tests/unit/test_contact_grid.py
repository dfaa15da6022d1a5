"""The per-step grid of master faces the contact's slave nodes query (solver/contact/pairs.py
_build_dynamic_grid): its cell is asked for at twice the smallest face, and where a face crushed
to a sliver asks for a grid that does not fit the buffers, the cell grows until it does -- the
search stays exact (every face sits in every cell its box meets) instead of stopping the run
(hard case spin_yaw_5, full block: "contact search buffers overflowed")."""
import numpy as np

from solver.contact.grid import cell_range
from solver.contact.pairs import _build_dynamic_grid

GRID_CELLS = 1000          # small buffers, so the test needs no big arrays


def _faces(n_big: int, sliver: float):
    """n_big unit-ish faces on a 30 mm row plus one face of size `sliver` [m] at the end."""
    nodes, faces = [], []
    for i in range(n_big + 1):
        size = 1e-3 if i < n_big else sliver
        x0 = 3e-3 * i
        base = len(nodes)
        nodes += [(x0, 0.0, 0.0), (x0 + size, 0.0, 0.0), (x0 + size, size, 0.0), (x0, size, 0.0)]
        faces.append([base, base + 1, base + 2, base + 3])
    return np.array(nodes), np.array(faces, dtype=np.int64)


def _grid(x, face_nodes, cell):
    n = face_nodes.shape[0]
    origin, dims = np.zeros(3), np.zeros(3, np.int64)
    ptr = np.zeros(GRID_CELLS + 1, np.int64)
    ids = np.zeros(8 * n, np.int64)
    cells_of = np.zeros(GRID_CELLS + 1, np.int64)
    used = _build_dynamic_grid(x, face_nodes, np.arange(n), n, cell, origin, dims, ptr, ids, cells_of)
    return used, origin, dims, ptr, ids


def _listed_where_its_centre_is(x, face_nodes, used, origin, dims, ptr, ids):
    for f in range(face_nodes.shape[0]):
        c = x[face_nodes[f]].mean(axis=0)
        i0, i1, j0, j1, k0, k1 = cell_range(c, c, origin, used, dims)
        flat = (i0 * dims[1] + j0) * dims[2] + k0
        if f not in ids[ptr[flat]:ptr[flat + 1]]:
            return False
    return True


def test_the_asked_cell_is_kept_when_the_grid_fits():
    x, faces = _faces(10, 1e-3)
    used, *grid = _grid(x, faces, 2e-3)
    assert used == 2e-3
    assert _listed_where_its_centre_is(x, faces, used, *grid)


def test_a_sliver_face_grows_the_cell_instead_of_overflowing():
    x, faces = _faces(10, 1e-8)
    asked = 2e-8                                   # twice the smallest face, as contact_step asks
    used, origin, dims, ptr, ids = _grid(x, faces, asked)
    assert used > asked
    assert dims.prod() + 1 <= GRID_CELLS
    assert _listed_where_its_centre_is(x, faces, used, origin, dims, ptr, ids)


def test_a_box_no_grid_can_hold_is_refused():
    x, faces = _faces(2, 1e-3)
    x[0, 0] = np.inf
    used, *_ = _grid(x, faces, 2e-3)
    assert used == -1.0
