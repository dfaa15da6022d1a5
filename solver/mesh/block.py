"""Structured hex blocks: the graded gelatin block and a uniform (optionally perturbed) box.

The gelatin block occupies z in [0, L], x in [-W/2, W/2], y in [-H/2, H/2]; the shot line is
the z axis and the bullet travels in +z. ``symmetry="half"`` keeps y >= 0 (symmetry plane
y = 0, the shot plane x-z); ``"quarter"`` keeps x >= 0 and y >= 0.

Spacing along an axis is built as *runs* of equal cells (a fine run, single growing cells,
a capped run). Uniform runs are counted arithmetically, so :func:`estimate_block_counts`
costs almost nothing even for a request that would produce 10^12 elements.
"""

from __future__ import annotations

import math

import numpy as np

from .hexmesh import HexMesh, NodeTies

SYMMETRIES = ("full", "half", "quarter")

# Relative tolerance for "this cell reaches the edge": stops float round-off from producing
# a 1e-16 m cell at the end of an axis.
_EDGE_TOL = 1e-9
# Growing cells are generated one by one; this bounds the work for nonsense requests
# (growth 1 + 1e-9 without a cap) so the estimate stays instant.
_MAX_GROWING_CELLS = 100_000

# Far-field z coarsening (``far_field_coarsening=True``): a column of cells (one x-y cell over
# the block's length) whose larger transverse size is at least m times the z size takes cells of
# m z cells (m = 2, 4, 8; never above max_size), so the graded region's flat 8 x 8 x 1.9 mm
# cells become 8 x 8 x 7.5 mm ones. Columns nearer the shot line than PROTECTED_RADII fine radii
# (or the caller's protected_radius: solver/estimate.py gel_mesh_parameters widens it to
# PROTECTED_DIAMETERS projectile diameters for the narrow cores of standard and fine) keep the
# fine z spacing: the stressed zone's edge (13-27 mm from the line in the 7N6 and V-MAX runs)
# and everything the projectile touches stay on the fine mesh. Where columns of
# different levels meet, the finer column's extra nodes hang on the coarser column's vertical
# edges and are tied to them (NodeTies; solver/kernels/ties.py).
Z_LEVELS = (1, 2, 4, 8)
PROTECTED_RADII = 1.5
# Callers that know the projectile (solver/estimate.py gel_mesh_parameters) also keep the fine z
# spacing within PROTECTED_DIAMETERS projectile diameters of the shot line, where that is wider:
# the stressed zone's edge at 0.9 x the gel's flow stress lies 26-28 mm (4.8-5.1 d) from the line
# for the 7N6 at 918 m/s (preview, 40 mm block, tests/physics/test_effect_reductions.py
# far-field-7n6). Protected to 1.5 fine radii (20 mm) its zone came out 55.9 against 51.8 mm on
# the tensor mesh (+7.9 %), to 27 mm 52.2 mm (+0.8 %, session 17). Without it the narrow cores of
# standard and fine (1 d) would coarsen from 1.5 d on.
PROTECTED_DIAMETERS = 5.0


# --------------------------------------------------------------------------- 1-D spacing


def graded_cell_runs(
    extent: float,
    fine_size: float,
    fine_extent: float,
    growth: float = 1.0,
    max_size: float | None = None,
) -> list[tuple[float, int]]:
    """Cell sizes from 0 to ``extent`` as ``[(size, count), ...]`` runs.

    Cells are ``fine_size`` until at least ``fine_extent`` is covered, then each cell is
    ``growth`` times the previous one, capped at ``max_size``. The last cell ends exactly on
    ``extent``; if it would be a sliver (less than half the cell before it), the last two cells
    are replaced by two equal cells instead.
    """
    _check_spacing_args(extent, fine_size, growth, max_size)
    cap = math.inf if max_size is None else max(max_size, fine_size)
    runs: list[tuple[float, int]] = []
    # At least one fine cell, so the first cell at the shot line is always fine_size.
    n_fine = max(1, math.ceil(fine_extent / fine_size - _EDGE_TOL))
    if n_fine * fine_size >= extent * (1 - _EDGE_TOL) or growth == 1.0:
        _append_uniform_to_end(runs, extent, fine_size)
        return runs
    runs.append((fine_size, n_fine))
    position, size = n_fine * fine_size, fine_size
    for _ in range(_MAX_GROWING_CELLS):
        remaining = extent - position
        next_size = min(size * growth, cap)
        if next_size == size:  # capped: the rest is one uniform run
            _append_uniform_to_end(runs, remaining, size)
            return runs
        size = next_size
        if remaining <= size * (1 + _EDGE_TOL):
            _append_last_cell(runs, remaining)
            return runs
        runs.append((size, 1))
        position += size
    raise ValueError(
        f"more than {_MAX_GROWING_CELLS} growing cells (growth {growth} too close to 1 "
        "without max_size?)"
    )


def _check_spacing_args(extent, fine_size, growth, max_size) -> None:
    if not (extent > 0 and math.isfinite(extent)):
        raise ValueError(f"extent must be positive and finite, got {extent}")
    if not (fine_size > 0 and math.isfinite(fine_size)):
        raise ValueError(f"fine_size must be positive and finite, got {fine_size}")
    if not growth >= 1.0:
        raise ValueError(f"growth must be >= 1, got {growth}")
    if max_size is not None and not max_size > 0:
        raise ValueError(f"max_size must be positive, got {max_size}")


def _append_uniform_to_end(runs: list[tuple[float, int]], remaining: float, size: float) -> None:
    """Cells of ``size`` over ``remaining``, the leftover becoming a last (non-sliver) cell."""
    n_full = math.floor(remaining / size * (1 + _EDGE_TOL))
    leftover = remaining - n_full * size
    if n_full:
        runs.append((size, n_full))
    if leftover > size * _EDGE_TOL * max(1, n_full):
        _append_last_cell(runs, leftover)


def _append_last_cell(runs: list[tuple[float, int]], size: float) -> None:
    """Add the final cell; a sliver is shared equally with the cell before it."""
    if runs and size < 0.5 * runs[-1][0]:
        previous, count = runs.pop()
        if count > 1:
            runs.append((previous, count - 1))
        runs.append(((previous + size) / 2, 2))
    else:
        runs.append((size, 1))


def runs_to_coordinates(runs: list[tuple[float, int]], extent: float) -> np.ndarray:
    """Node coordinates 0 .. extent of a run list (the last one set exactly to ``extent``)."""
    sizes = np.repeat([s for s, _ in runs], [n for _, n in runs])
    coords = np.concatenate([[0.0], np.cumsum(sizes)])
    coords[-1] = extent
    return coords


def mirrored(half_coords: np.ndarray) -> np.ndarray:
    """Coordinates of a half axis 0..a mirrored onto -a..a, with an exact node at 0."""
    return np.concatenate([-half_coords[:0:-1], half_coords])


# --------------------------------------------------------------------------- graded block


def _block_axes_runs(
    length, width, height, fine_size, fine_radius, growth, max_size, depth_growth,
    depth_fine_length,
):
    transverse = lambda half: graded_cell_runs(  # noqa: E731
        half, fine_size, fine_radius, growth, max_size
    )
    depth_fine = length if depth_fine_length is None else depth_fine_length
    x_runs = transverse(width / 2)
    y_runs = transverse(height / 2)
    z_runs = graded_cell_runs(length, fine_size, depth_fine, depth_growth, max_size)
    return x_runs, y_runs, z_runs


def _check_symmetry(symmetry: str) -> None:
    if symmetry not in SYMMETRIES:
        raise ValueError(f"symmetry must be one of {SYMMETRIES}, got {symmetry!r}")


def _mirror_flags(symmetry: str) -> tuple[bool, bool]:
    """Whether the x and y axes cover both sides of the shot line."""
    return symmetry == "full" or symmetry == "half", symmetry == "full"


def _interval_distance(coords: np.ndarray) -> np.ndarray:
    """Distance of each cell interval [coords[i], coords[i + 1]] from 0 (0 for the one holding it)."""
    lo, hi = coords[:-1], coords[1:]
    return np.where((lo <= 0.0) & (hi >= 0.0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))


def _model_xy(x_runs, y_runs, width, height, symmetry):
    """x and y cell edges of the model, mirrored where it spans both sides of the shot line."""
    mirror_x, mirror_y = _mirror_flags(symmetry)
    xs = runs_to_coordinates(x_runs, width / 2)
    ys = runs_to_coordinates(y_runs, height / 2)
    return (mirrored(xs) if mirror_x else xs), (mirrored(ys) if mirror_y else ys)


def _model_axes(length, width, height, fine_size, fine_radius, growth, max_size, depth_growth,
                depth_fine_length, symmetry):
    """(x runs, y runs, z runs, x and y cell edges of the model) of :func:`graded_block`."""
    _check_symmetry(symmetry)
    x_runs, y_runs, z_runs = _block_axes_runs(
        length, width, height, fine_size, fine_radius, growth, max_size, depth_growth,
        depth_fine_length,
    )
    return (x_runs, y_runs, z_runs, *_model_xy(x_runs, y_runs, width, height, symmetry))


def estimate_block_counts(
    length: float,
    width: float,
    height: float,
    fine_size: float,
    fine_radius: float,
    growth: float = 1.15,
    max_size: float | None = None,
    depth_growth: float = 1.0,
    depth_fine_length: float | None = None,
    symmetry: str = "full",
    far_field_coarsening: bool = False,
    protected_radius: float | None = None,
) -> tuple[int, int, float]:
    """``(n_elements, n_nodes, min_size)`` of :func:`graded_block` without building it.

    With ``far_field_coarsening`` (and at most 4 million columns; beyond that the tensor counts,
    an upper bound) the counts are exact; the cost grows with the columns, not the elements."""
    _check_symmetry(symmetry)
    runs = _block_axes_runs(
        length, width, height, fine_size, fine_radius, growth, max_size, depth_growth,
        depth_fine_length,
    )
    mirror_x, mirror_y = _mirror_flags(symmetry)
    cells = [sum(n for _, n in r) for r in runs]      # counted from the runs: cheap for absurd requests
    cells[0] *= 2 if mirror_x else 1
    cells[1] *= 2 if mirror_y else 1
    n_elements = cells[0] * cells[1] * cells[2]
    n_nodes = (cells[0] + 1) * (cells[1] + 1) * (cells[2] + 1)
    min_size = min(s for r in runs for s, _ in r)
    if far_field_coarsening and cells[0] * cells[1] <= 4_000_000:
        nz = cells[2]
        xs, ys = _model_xy(runs[0], runs[1], width, height, symmetry)
        levels = column_z_levels(xs, ys, fine_size, fine_radius, max_size, protected_radius)
        line_min, _ = _line_levels(levels)
        n_elements = int(sum(int(np.count_nonzero(levels == m)) * math.ceil(nz / m) for m in Z_LEVELS))
        n_nodes = int(sum(int(np.count_nonzero(line_min == m)) * (math.ceil(nz / m) + 1) for m in Z_LEVELS))
    return n_elements, n_nodes, min_size


def estimate_cell_heights(length: float, width: float, height: float, fine_size: float, fine_radius: float,
                          growth: float = 1.15, max_size: float | None = None, depth_growth: float = 1.0,
                          depth_fine_length: float | None = None, symmetry: str = "full",
                          far_field_coarsening: bool = False,
                          protected_radius: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(heights, counts, reach)`` of the cells of :func:`graded_block`, in groups, without
    building the mesh (for the cost model's subcycling share, solver/estimate.py): each group's
    smallest edge (a brick's time-step length, volume over largest face), its number of cells, and
    the larger of |x|, |y| of the nearest point of its column to the shot line. Coarsened columns
    have m times the z size over ceil(nz / m) cells."""
    _, _, z_runs, xs, ys = _model_axes(length, width, height, fine_size, fine_radius, growth, max_size,
                                       depth_growth, depth_fine_length, symmetry)
    transverse = np.minimum.outer(np.diff(xs), np.diff(ys)).ravel()
    reach = np.maximum.outer(_interval_distance(xs), _interval_distance(ys)).ravel()
    nz = sum(n for _, n in z_runs)
    if far_field_coarsening:
        levels = column_z_levels(xs, ys, fine_size, fine_radius, max_size, protected_radius).ravel()
        return (np.minimum(transverse, levels * fine_size), np.array([math.ceil(nz / m) for m in levels]),
                reach)
    z_sizes = np.array([size for size, _ in z_runs])
    z_counts = np.array([n for _, n in z_runs])
    ones = np.ones_like(transverse)
    return (np.minimum.outer(transverse, z_sizes).ravel(), np.multiply.outer(ones, z_counts).ravel(),
            np.multiply.outer(reach, np.ones_like(z_sizes)).ravel())


def _line_levels(levels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(finest, coarsest) level of the columns around each vertical node line, (ncx + 1, ncy + 1)."""
    ncx, ncy = levels.shape
    line_min = np.full((ncx + 1, ncy + 1), Z_LEVELS[-1], dtype=np.int64)
    line_max = np.ones((ncx + 1, ncy + 1), dtype=np.int64)
    for di in (0, 1):
        for dj in (0, 1):
            view = (slice(di, di + ncx), slice(dj, dj + ncy))
            line_min[view] = np.minimum(line_min[view], levels)
            line_max[view] = np.maximum(line_max[view], levels)
    return line_min, line_max


def column_z_levels(xs: np.ndarray, ys: np.ndarray, z_size: float, fine_radius: float,
                    max_size: float | None, protected_radius: float | None = None) -> np.ndarray:
    """(ncx, ncy) z coarsening level of each column of cells (see Z_LEVELS, PROTECTED_RADII).

    A column takes the largest level m with m * z_size <= its larger transverse size and
    <= max_size; columns whose nearest point is within ``protected_radius`` (default
    PROTECTED_RADII * fine_radius) of the shot line (x = y = 0) keep level 1."""
    if protected_radius is None:
        protected_radius = PROTECTED_RADII * fine_radius
    dx, dy = np.diff(xs), np.diff(ys)

    transverse = np.maximum.outer(dx, dy)
    cap = math.inf if max_size is None else max_size
    levels = np.ones(transverse.shape, dtype=np.int64)
    for m in Z_LEVELS[1:]:
        fits = (m * z_size <= transverse * (1 + _EDGE_TOL)) & (m * z_size <= cap * (1 + _EDGE_TOL))
        levels[fits] = m
    distance = np.hypot.outer(_interval_distance(xs), _interval_distance(ys))
    levels[distance < protected_radius * (1 - _EDGE_TOL)] = 1
    return levels


def graded_block(
    length: float,
    width: float,
    height: float,
    fine_size: float,
    fine_radius: float,
    growth: float = 1.15,
    max_size: float | None = None,
    depth_growth: float = 1.0,
    depth_fine_length: float | None = None,
    symmetry: str = "full",
    region: str = "gelatin",
    far_field_coarsening: bool = False,
    protected_radius: float | None = None,
) -> HexMesh:
    """Gelatin block, fine around the shot line and graded towards the sides.

    Transverse spacing (x and y) is ``fine_size`` out to ``fine_radius`` from the shot line,
    then grows by ``growth`` per cell up to ``max_size``; along z it is ``fine_size`` over
    ``depth_fine_length`` (default: the whole length), then grows by ``depth_growth``. The 1-D
    spacing is mirrored about 0, so x = 0 and y = 0 are node planes in every model.

    Node sets: ``front`` (z = 0), ``back`` (z = L), the free outer sides among ``side_xmin``,
    ``side_xmax``, ``side_ymin``, ``side_ymax``, and the symmetry planes ``sym_x`` (quarter)
    and ``sym_y`` (half, quarter). Element set ``shot_line_core``: centroid within
    ``fine_radius`` of the z axis. ``mesh.grid`` holds the 1-D coordinates ``(xs, ys, zs)``.

    ``far_field_coarsening``: columns far from the shot line take coarser z cells (see
    Z_LEVELS); the mesh then carries the ties of its hanging nodes (``mesh.ties``) and ``grid``
    holds the fine grid lines (a coarsened column uses every m-th z line); columns nearer the
    shot line than ``protected_radius`` (default PROTECTED_RADII * fine_radius) keep them.
    """
    x_runs, y_runs, z_runs, xs, ys = _model_axes(length, width, height, fine_size, fine_radius, growth, max_size,
                                                 depth_growth, depth_fine_length, symmetry)
    zs = runs_to_coordinates(z_runs, length)
    mirror_x, mirror_y = _mirror_flags(symmetry)

    levels = None
    if far_field_coarsening:
        levels = column_z_levels(xs, ys, fine_size, fine_radius, max_size, protected_radius)
    if levels is not None and (levels > 1).any():
        mesh, sets = _z_coarsened_mesh(xs, ys, zs, levels, region)
    else:
        mesh = structured_hex_mesh(xs, ys, zs, region=region)
        sets = _plane_node_sets(xs, ys, zs)
    mesh.node_sets = {"front": sets["zmin"], "back": sets["zmax"]}
    mesh.node_sets["side_xmax"] = sets["xmax"]
    mesh.node_sets["side_ymax"] = sets["ymax"]
    if mirror_x:
        mesh.node_sets["side_xmin"] = sets["xmin"]
    else:
        mesh.node_sets["sym_x"] = sets["xmin"]
    if mirror_y:
        mesh.node_sets["side_ymin"] = sets["ymin"]
    else:
        mesh.node_sets["sym_y"] = sets["ymin"]

    centroids = mesh.element_centroids()
    near_axis = np.hypot(centroids[:, 0], centroids[:, 1]) <= fine_radius
    mesh.element_sets = {"shot_line_core": np.flatnonzero(near_axis).astype(np.int32)}
    return mesh


# --------------------------------------------------------------------------- structured grids


def structured_hex_mesh(
    xs: np.ndarray, ys: np.ndarray, zs: np.ndarray, region: str = "solid"
) -> HexMesh:
    """Tensor-product hex mesh of three increasing 1-D coordinate arrays.

    Node ``(i, j, k)`` has index ``(k * ny + j) * nx + i`` (x fastest), element ``(i, j, k)``
    likewise on the cell grid. The bottom face of each element is its z-low face, so the
    VTK/LS-DYNA ordering is (i,j) (i+1,j) (i+1,j+1) (i,j+1), counter-clockwise seen from +z.
    """
    xs, ys, zs = (np.asarray(a, dtype=np.float64) for a in (xs, ys, zs))
    for name, a in (("xs", xs), ("ys", ys), ("zs", zs)):
        if a.ndim != 1 or len(a) < 2 or not np.all(np.diff(a) > 0):
            raise ValueError(f"{name} must be a strictly increasing 1-D array of >= 2 values")
    nx, ny, nz = len(xs), len(ys), len(zs)
    z, y, x = np.meshgrid(zs, ys, xs, indexing="ij")
    nodes = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)

    node_id = np.arange(nx * ny * nz, dtype=np.int32).reshape(nz, ny, nx)
    base = node_id[:-1, :-1, :-1]
    dx, dy, dz = 1, nx, nx * ny
    bottom = [base, base + dx, base + dx + dy, base + dy]
    corners = bottom + [c + dz for c in bottom]
    elements = np.stack([c.ravel() for c in corners], axis=1)
    mesh = HexMesh(nodes=nodes, elements=elements, region_names=[region])
    mesh.grid = (xs, ys, zs)
    return mesh


def _z_coarsened_mesh(xs, ys, zs, levels, region) -> tuple[HexMesh, dict[str, np.ndarray]]:
    """Mesh of the x-y tensor grid whose column (i, j) has cells of levels[i, j] z cells.

    Node (i, j, k) exists where the finest column around the vertical line (i, j) uses z line k;
    nodes are numbered in (k, j, i) order and elements by (first z line, j, i), as in
    structured_hex_mesh, which this equals when every level is 1. A node on a line where a
    coarser column meets, not on that column's z lines, is a slave tied to the line's nodes
    on the coarsest level around it (nested levels keep every interface face exactly a part of
    the coarse face: all displacements are linear along the line between masters)."""
    nx, ny, nz = len(xs), len(ys), len(zs)
    ncx, ncy, ncz = nx - 1, ny - 1, nz - 1
    line_min, line_max = _line_levels(levels)
    k = np.arange(nz)[:, None, None]
    last = (k == ncz)
    present = (k % line_min.T[None] == 0) | last                # (nz, ny, nx)
    node_id = np.full((nz, ny, nx), -1, dtype=np.int64)
    node_id[present] = np.arange(int(present.sum()))
    kk, jj, ii = np.nonzero(present)
    nodes = np.stack([xs[ii], ys[jj], zs[kk]], axis=1)

    blocks = []
    for m in np.unique(levels):
        ci, cj = np.nonzero(levels == m)
        k0 = np.arange(0, ncz, m)
        k1 = np.minimum(k0 + m, ncz)
        K0, I = np.meshgrid(k0, ci, indexing="ij")
        K1, J = np.meshgrid(k1, cj, indexing="ij")
        K0, K1, I, J = K0.ravel(), K1.ravel(), I.ravel(), J.ravel()
        bottom = [node_id[K0, J, I], node_id[K0, J, I + 1], node_id[K0, J + 1, I + 1], node_id[K0, J + 1, I]]
        top = [node_id[K1, J, I], node_id[K1, J, I + 1], node_id[K1, J + 1, I + 1], node_id[K1, J + 1, I]]
        blocks.append((K0, J, I, np.stack(bottom + top, axis=1)))
    K0 = np.concatenate([b[0] for b in blocks])
    J = np.concatenate([b[1] for b in blocks])
    I = np.concatenate([b[2] for b in blocks])
    by_column = np.concatenate([b[3] for b in blocks])
    hidden = _interface_faces(by_column, J, I, levels)
    elements = by_column[np.lexsort((I, J, K0))]

    # hanging nodes: present, but not on the z lines of the coarsest column around their line
    M = line_max.T[None]
    slave = present & ~((k % M == 0) | last)
    ks, js, is_ = np.nonzero(slave)
    m_line = line_max[is_, js]
    k_lo = (ks // m_line) * m_line
    k_hi = np.minimum(k_lo + m_line, ncz)
    weights = (zs[ks] - zs[k_lo]) / (zs[k_hi] - zs[k_lo])
    masters = np.stack([node_id[k_lo, js, is_], node_id[k_hi, js, is_]], axis=1)
    mesh = HexMesh(nodes=nodes, elements=elements, region_names=[region],
                   ties=NodeTies(node_id[ks, js, is_], masters, weights, hidden))
    mesh.grid = (xs, ys, zs)
    ids = lambda a: a[a >= 0].astype(np.int32)      # noqa: E731
    sets = {"xmin": ids(node_id[:, :, 0]), "xmax": ids(node_id[:, :, -1]),
            "ymin": ids(node_id[:, 0, :]), "ymax": ids(node_id[:, -1, :]),
            "zmin": ids(node_id[0]), "zmax": ids(node_id[-1])}
    return mesh, sets


def _interface_faces(elements, J, I, levels) -> np.ndarray:
    """Node quads of the element faces on the planes where columns of different levels meet.

    elements[e] is an element of column (I[e], J[e]); its x-side
    faces are (1, 2, 6, 5) at i + 1 and (0, 3, 7, 4) at i, its y-sides (2, 3, 7, 6) at j + 1
    and (0, 1, 5, 4) at j."""
    ncx, ncy = levels.shape
    level = levels[I, J]
    faces = []
    for local, di, dj in (((1, 2, 6, 5), 1, 0), ((0, 3, 7, 4), -1, 0), ((3, 2, 6, 7), 0, 1),
                          ((0, 1, 5, 4), 0, -1)):
        ni, nj = I + di, J + dj
        inside = (ni >= 0) & (ni < ncx) & (nj >= 0) & (nj < ncy)
        differs = np.zeros(len(I), dtype=bool)
        differs[inside] = levels[ni[inside], nj[inside]] != level[inside]
        faces.append(elements[differs][:, list(local)])
    return np.concatenate(faces).astype(np.int64)


def _plane_node_sets(xs, ys, zs) -> dict[str, np.ndarray]:
    """Node indices on the six outer planes of a :func:`structured_hex_mesh`."""
    nx, ny, nz = len(xs), len(ys), len(zs)
    node_id = np.arange(nx * ny * nz, dtype=np.int32).reshape(nz, ny, nx)
    return {
        "xmin": node_id[:, :, 0].ravel(),
        "xmax": node_id[:, :, -1].ravel(),
        "ymin": node_id[:, 0, :].ravel(),
        "ymax": node_id[:, -1, :].ravel(),
        "zmin": node_id[0].ravel(),
        "zmax": node_id[-1].ravel(),
    }


def box(
    nx: int,
    ny: int,
    nz: int,
    lx: float,
    ly: float,
    lz: float,
    origin=(0.0, 0.0, 0.0),
    perturb: float = 0.0,
    seed: int = 0,
    region: str = "solid",
) -> HexMesh:
    """Uniform ``nx x ny x nz`` box of size ``lx x ly x lz`` starting at ``origin``.

    ``perturb`` moves every node by a uniform random offset in [-perturb, perturb] times the
    spacing, per coordinate; a node on an outer plane keeps that coordinate, so the box keeps
    its shape and volume. Values below 0.25 keep every element valid. Node sets ``xmin``,
    ``xmax``, ``ymin``, ``ymax``, ``zmin``, ``zmax``.
    """
    if min(nx, ny, nz) < 1:
        raise ValueError("nx, ny, nz must be >= 1")
    if not 0.0 <= perturb < 0.5:
        raise ValueError(f"perturb must be in [0, 0.5), got {perturb}")
    o = np.asarray(origin, dtype=np.float64).reshape(3)
    axes = [
        o[axis] + np.linspace(0.0, size, n + 1)
        for axis, (size, n) in enumerate(((lx, nx), (ly, ny), (lz, nz)))
    ]
    mesh = structured_hex_mesh(*axes, region=region)
    mesh.node_sets = _plane_node_sets(*axes)
    if perturb > 0.0:
        spacing = np.array([lx / nx, ly / ny, lz / nz])
        rng = np.random.default_rng(seed)
        offset = rng.uniform(-perturb, perturb, size=mesh.nodes.shape) * spacing
        for axis, (lo, hi) in enumerate((("xmin", "xmax"), ("ymin", "ymax"), ("zmin", "zmax"))):
            offset[mesh.node_sets[lo], axis] = 0.0
            offset[mesh.node_sets[hi], axis] = 0.0
        mesh.nodes = mesh.nodes + offset
    return mesh
