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

from .hexmesh import HexMesh

SYMMETRIES = ("full", "half", "quarter")

# Relative tolerance for "this cell reaches the edge": stops float round-off from producing
# a 1e-16 m cell at the end of an axis.
_EDGE_TOL = 1e-9
# Growing cells are generated one by one; this bounds the work for nonsense requests
# (growth 1 + 1e-9 without a cap) so the estimate stays instant.
_MAX_GROWING_CELLS = 100_000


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
) -> tuple[int, int, float]:
    """``(n_elements, n_nodes, min_size)`` of :func:`graded_block` without building it."""
    _check_symmetry(symmetry)
    runs = _block_axes_runs(
        length, width, height, fine_size, fine_radius, growth, max_size, depth_growth,
        depth_fine_length,
    )
    mirror_x, mirror_y = _mirror_flags(symmetry)
    cells = [sum(n for _, n in r) for r in runs]
    cells[0] *= 2 if mirror_x else 1
    cells[1] *= 2 if mirror_y else 1
    n_elements = cells[0] * cells[1] * cells[2]
    n_nodes = (cells[0] + 1) * (cells[1] + 1) * (cells[2] + 1)
    min_size = min(s for r in runs for s, _ in r)
    return n_elements, n_nodes, min_size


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
    """
    _check_symmetry(symmetry)
    x_runs, y_runs, z_runs = _block_axes_runs(
        length, width, height, fine_size, fine_radius, growth, max_size, depth_growth,
        depth_fine_length,
    )
    mirror_x, mirror_y = _mirror_flags(symmetry)
    xs = runs_to_coordinates(x_runs, width / 2)
    ys = runs_to_coordinates(y_runs, height / 2)
    xs = mirrored(xs) if mirror_x else xs
    ys = mirrored(ys) if mirror_y else ys
    zs = runs_to_coordinates(z_runs, length)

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
