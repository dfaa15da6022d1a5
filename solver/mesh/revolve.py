"""Hex meshes of bodies of revolution about the z axis (bullets, the Taylor bar) and spheres.

Cross-sections are O-grids ("butterfly" grids): a square core block of ``N x N`` cells whose
sides bulge towards the circle, surrounded by four ring blocks of ``N`` cells each around the
circumference. No element touches the axis with a collapsed edge, unlike a polar grid.

A body is a stack of axial :class:`Segment` s. Every segment has the same radial *layers*
(innermost first); a layer's outer radius may vary with z, and a layer may be a void
(``region=None``) in some segments, e.g. the 7N6 nose cavity: core void, jacket solid. Because
the layer structure (and so the cross-section topology) is the same in every segment, the
nodes of one segment's top station *are* the next segment's bottom nodes; nothing has to be
merged geometrically.

Volume accuracy: nodes on a layer's outer boundary lie exactly on the circle of that radius,
equally spaced in angle, and hex faces are bilinear, so the cross-section of a layer is the
inscribed regular polygon with ``n_circ`` vertices: area ``n/2 r^2 sin(2 pi / n)``, always
below pi r^2, by a fraction of about ``(2 pi / n)^2 / 6`` (0.64 % at n = 32). A straight
cylinder's volume is that area times its length, exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence, Union

import numpy as np

from .block import SYMMETRIES
from .hexmesh import HexMesh

RadiusSpec = Union[float, tuple[float, float], Callable[[float], float]]

# Core block of the 2-D O-grid: half-size as a fraction of the innermost radius, and how far
# its straight sides are blended towards a circle through its corners (0 = square).
CORE_FRACTION_2D = 0.55
CORE_BULGE_2D = 0.3
# Cube-sphere: the inner cube's corners reach sqrt(3) x its half-size, so it must be smaller.
CORE_FRACTION_SPHERE = 0.45
CORE_BULGE_SPHERE = 0.25


@dataclass(frozen=True)
class Layer:
    """One radial layer of a segment, from the previous layer's outer radius (0 for the
    first) to ``outer_radius``.

    ``outer_radius``: a constant, a ``(r_at_z0, r_at_z1)`` pair (linear in z), or a callable
    ``r(z)`` (e.g. an ogive). ``region``: region name, or ``None`` for a void (no elements).
    ``n_radial``: cells across the layer (for the innermost layer: across the ring outside
    the core block); ``None`` picks cells about as thick as they are wide. It must be the
    same in every segment (the topology is shared).
    """

    outer_radius: RadiusSpec
    region: str | None
    n_radial: int | None = None

    def radius_at(self, z: np.ndarray, z0: float, z1: float) -> np.ndarray:
        r = self.outer_radius
        if callable(r):
            return np.array([float(r(float(zi))) for zi in z])
        if isinstance(r, (tuple, list)):
            r_lo, r_hi = r
            return r_lo + (r_hi - r_lo) * (z - z0) / (z1 - z0)
        return np.full(len(z), float(r))


@dataclass(frozen=True)
class Segment:
    """Axial slice ``z0 .. z1`` with ``n_axial`` equal cells and its radial layers."""

    z0: float
    z1: float
    n_axial: int
    layers: Sequence[Layer]

    def stations(self) -> np.ndarray:
        return self.z0 + (self.z1 - self.z0) * np.arange(self.n_axial + 1) / self.n_axial

    def radii(self, z: np.ndarray) -> np.ndarray:
        """Outer radius of every layer at the given z values, (len(z), n_layers)."""
        return np.stack([layer.radius_at(z, self.z0, self.z1) for layer in self.layers], axis=1)


# --------------------------------------------------------------------------- shared shapes


def blended_core(x: np.ndarray, bulge: float) -> np.ndarray:
    """Map logical points of the square/cube [-1, 1]^d to a core block with bulging sides.

    On the Chebyshev shell t = max|x_i| a point moves towards the sphere through the
    shell's corners, by ``bulge * t``: the outer surface (t = 1) is rounded, inner shells are
    squarer, and the centre stays a regular grid. Corners of every shell stay put.
    """
    dim = x.shape[-1]
    t = np.abs(x).max(axis=-1, keepdims=True)
    norm = np.linalg.norm(x, axis=-1, keepdims=True)
    unit = np.divide(x, norm, out=np.zeros_like(x), where=norm > 0)
    return (1.0 - bulge * t) * x + bulge * t * t * math.sqrt(dim) * unit


def equiangular_direction(x: np.ndarray) -> np.ndarray:
    """Unit directions of points on the square/cube surface, spaced equally in angle
    (each logical coordinate a -> tan(pi a / 4)), so the outer cells are all the same size."""
    u = np.tan(0.25 * np.pi * x)
    return u / np.linalg.norm(u, axis=-1, keepdims=True)


def cut_to_symmetry(mesh: HexMesh, symmetry: str) -> HexMesh:
    """Keep the elements of a symmetric full mesh with centroid y > 0 (half) or x > 0 and
    y > 0 (quarter); snap nodes on the cut planes exactly onto them; add node sets ``sym_y``
    (and ``sym_x``). The full mesh must have node planes on x = 0 and y = 0."""
    if symmetry not in SYMMETRIES:
        raise ValueError(f"symmetry must be one of {SYMMETRIES}, got {symmetry!r}")
    if symmetry == "full":
        return mesh
    centroids = mesh.element_centroids()
    keep = centroids[:, 1] > 0.0
    if symmetry == "quarter":
        keep &= centroids[:, 0] > 0.0
    kept = np.flatnonzero(keep)
    new_index = np.full(mesh.n_elements, -1, dtype=np.int32)
    new_index[kept] = np.arange(len(kept), dtype=np.int32)
    element_sets = {k: new_index[v[keep[v]]] for k, v in mesh.element_sets.items()}
    cut = mesh.replaced(
        elements=mesh.elements[kept],
        element_region=mesh.element_region[kept],
        element_sets=element_sets,
    ).without_unused_nodes()

    nodes = cut.nodes.copy()
    tol = 1e-9 * np.abs(nodes).max()
    planes = [(1, "sym_y")] + ([(0, "sym_x")] if symmetry == "quarter" else [])
    for axis, name in planes:
        on_plane = np.abs(nodes[:, axis]) <= tol
        nodes[on_plane, axis] = 0.0
        cut.node_sets[name] = np.flatnonzero(on_plane).astype(np.int32)
    cut.nodes = nodes
    return cut


# --------------------------------------------------------------------------- O-grid section


@dataclass
class _OGridSection:
    """Topology of a full circular cross-section and how its node positions follow the radii.

    A node at radius-vector ``r`` (outer radius of each layer) sits at
    ``core_weight * core_fraction * r[0] * core_shape + (w_lo * r[lo] + w_hi * r[hi]) * direction``.
    """

    core_shape: np.ndarray  # (n, 2) position in the core block of half-size 1
    direction: np.ndarray  # (n, 2) unit direction of ring nodes
    core_weight: np.ndarray  # (n,)
    lo: np.ndarray  # (n,) layer index of the inner radius
    hi: np.ndarray  # (n,) layer index of the outer radius
    w_lo: np.ndarray
    w_hi: np.ndarray
    quads: np.ndarray  # (nq, 4) counter-clockwise seen from +z
    quad_layer: np.ndarray  # (nq,)
    core_fraction: float

    @property
    def n_nodes(self) -> int:
        return len(self.core_shape)

    def positions(self, radii: np.ndarray) -> np.ndarray:
        """Node positions for every station, radii (n_stations, n_layers) -> (n_st, n, 2)."""
        core_half = self.core_fraction * radii[:, :1]  # (n_st, 1)
        ring_radius = self.w_lo * radii[:, self.lo] + self.w_hi * radii[:, self.hi]
        return (
            (self.core_weight * core_half)[..., None] * self.core_shape
            + ring_radius[..., None] * self.direction
        )


def _square_perimeter(n: int) -> np.ndarray:
    """Grid indices (i, j) of the (n+1)^2 square's boundary, counter-clockwise from (n, 0)."""
    k = np.arange(n)
    right = np.stack([np.full(n, n), k], axis=1)
    top = np.stack([n - k, np.full(n, n)], axis=1)
    left = np.stack([np.zeros(n, int), n - k], axis=1)
    bottom = np.stack([k, np.zeros(n, int)], axis=1)
    return np.concatenate([right, top, left, bottom])


def _ogrid_section(
    n_core: int, n_radial: Sequence[int], core_fraction: float, bulge: float
) -> _OGridSection:
    m = n_core + 1
    logical = -1.0 + 2.0 * np.arange(m) / n_core
    gx, gy = np.meshgrid(logical, logical)  # [j, i]
    core_logical = np.stack([gx.ravel(), gy.ravel()], axis=1)  # node j*m + i
    core_id = np.arange(m * m).reshape(m, m)  # [j, i]

    perimeter = _square_perimeter(n_core)  # (4N, 2) as (i, j)
    n_perim = len(perimeter)
    boundary_ids = core_id[perimeter[:, 1], perimeter[:, 0]]
    boundary_dir = equiangular_direction(core_logical[boundary_ids])

    # Ring levels: g = 1..total; level g lies in layer layer_of[g] at fraction frac[g].
    layer_of, frac = [], []
    for layer, n in enumerate(n_radial):
        for level in range(1, n + 1):
            layer_of.append(layer)
            frac.append(level / n)
    layer_of, frac = np.array(layer_of), np.array(frac)
    n_levels = len(frac)

    n_ring = n_levels * n_perim
    level_layer = np.repeat(layer_of, n_perim)
    level_frac = np.repeat(frac, n_perim)
    first_layer = level_layer == 0
    core_weight = np.concatenate(
        [np.ones(m * m), np.where(first_layer, 1.0 - level_frac, 0.0)]
    )
    boundary_shape = blended_core(core_logical[boundary_ids], bulge)
    core_shape = np.concatenate(
        [blended_core(core_logical, bulge), np.tile(boundary_shape, (n_levels, 1))]
    )
    direction = np.concatenate([np.zeros((m * m, 2)), np.tile(boundary_dir, (n_levels, 1))])
    lo = np.concatenate([np.zeros(m * m, int), np.maximum(level_layer - 1, 0)])
    hi = np.concatenate([np.zeros(m * m, int), level_layer])
    w_lo = np.concatenate([np.zeros(m * m), np.where(first_layer, 0.0, 1.0 - level_frac)])
    w_hi = np.concatenate([np.zeros(m * m), level_frac])

    core_quads = np.stack(
        [core_id[:-1, :-1], core_id[:-1, 1:], core_id[1:, 1:], core_id[1:, :-1]], axis=-1
    ).reshape(-1, 4)
    ring_ids = np.vstack([boundary_ids, m * m + np.arange(n_ring).reshape(n_levels, n_perim)])
    nxt = np.roll(np.arange(n_perim), -1)
    ring_quads = np.stack(
        [ring_ids[:-1], ring_ids[1:], ring_ids[1:, nxt], ring_ids[:-1, nxt]], axis=-1
    ).reshape(-1, 4)
    quads = np.vstack([core_quads, ring_quads])
    quad_layer = np.concatenate([np.zeros(len(core_quads), int), np.repeat(layer_of, n_perim)])
    return _OGridSection(
        core_shape=core_shape, direction=direction, core_weight=core_weight,
        lo=lo, hi=hi, w_lo=w_lo, w_hi=w_hi, quads=quads, quad_layer=quad_layer,
        core_fraction=core_fraction,
    )


# --------------------------------------------------------------------------- revolve


def _stack_stations(segments: Sequence[Segment]) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """z and layer radii of every node station, and each segment's first station index.

    Where two segments touch, their radii must agree (the nodes are shared)."""
    z_all, r_all, first_station = [], [], []
    for s, seg in enumerate(segments):
        z = seg.stations()
        radii = seg.radii(z)
        if s > 0:
            below = segments[s - 1]
            if not math.isclose(seg.z0, below.z1, rel_tol=1e-12, abs_tol=1e-12):
                raise ValueError(
                    f"segment {s} starts at z={seg.z0}, the one below ends at {below.z1}"
                )
            if not np.allclose(radii[0], r_all[-1][-1], rtol=1e-9, atol=0.0):
                raise ValueError(
                    f"segment {s}: layer radii {radii[0].tolist()} at z={seg.z0} differ from "
                    f"the segment below ({r_all[-1][-1].tolist()}); layers must be continuous"
                )
            z, radii = z[1:], radii[1:]
        first_station.append(sum(len(a) for a in z_all) - (1 if s > 0 else 0))
        z_all.append(z)
        r_all.append(radii)
    return np.concatenate(z_all), np.vstack(r_all), first_station


def _check_radii(z: np.ndarray, radii: np.ndarray, core_fraction: float, bulge: float) -> None:
    if not np.all(np.isfinite(radii)) or np.any(radii <= 0.0):
        s = np.flatnonzero(~(radii > 0.0).all(axis=1))[0]
        raise ValueError(f"layer radii must be > 0 (z={z[s]}: {radii[s].tolist()})")
    if radii.shape[1] > 1 and np.any(np.diff(radii, axis=1) <= 0.0):
        s = np.flatnonzero((np.diff(radii, axis=1) <= 0.0).any(axis=1))[0]
        raise ValueError(f"layer radii must increase outwards (z={z[s]}: {radii[s].tolist()})")
    if core_fraction * math.sqrt(2.0) >= 1.0 or not 0.0 <= bulge < 1.0:
        raise ValueError("core block must lie inside the innermost circle")


def _layer_cell_counts(segments, radii, n_core, core_fraction) -> list[int]:
    """Cells across each layer: as given (the same in every segment), else about square."""
    n_layers = radii.shape[1]
    tangential = 2.0 * np.pi / (4 * n_core)  # cell width / radius
    counts = []
    for k in range(n_layers):
        given = {seg.layers[k].n_radial for seg in segments} - {None}
        if len(given) > 1:
            raise ValueError(f"layer {k} has different n_radial in different segments: {given}")
        if given:
            counts.append(int(given.pop()))
            continue
        inner = core_fraction * radii[:, 0] if k == 0 else radii[:, k - 1]
        thickness = radii[:, k] - inner
        width = tangential * 0.5 * (radii[:, k] + inner)
        counts.append(max(1, int(round(float(np.max(thickness / width))))))
    return counts


def revolve(
    segments: Sequence[Segment],
    n_circ: int,
    symmetry: str = "full",
    core_fraction: float = CORE_FRACTION_2D,
    core_bulge: float = CORE_BULGE_2D,
) -> HexMesh:
    """Hex mesh of a body of revolution about z built from a stack of segments.

    ``n_circ``: cells around the full circumference, a multiple of 8 (so x = 0 and y = 0
    are node planes of the O-grid and the half/quarter cuts are conforming). Regions are named
    after the layers' regions (void layers make no elements); element sets per region; node
    sets ``sym_y`` / ``sym_x`` on the symmetry planes of half / quarter models.
    """
    if not segments:
        raise ValueError("revolve needs at least one segment")
    if n_circ < 8 or n_circ % 8:
        raise ValueError(f"n_circ must be a positive multiple of 8, got {n_circ}")
    n_layers = {len(seg.layers) for seg in segments}
    if len(n_layers) != 1 or 0 in n_layers:
        raise ValueError("every segment needs the same (non-zero) number of layers")
    for s, seg in enumerate(segments):
        if seg.n_axial < 1 or not seg.z1 > seg.z0:
            raise ValueError(f"segment {s}: need z1 > z0 and n_axial >= 1")

    z, radii, first_station = _stack_stations(segments)
    _check_radii(z, radii, core_fraction, core_bulge)
    n_core = n_circ // 4
    counts = _layer_cell_counts(segments, radii, n_core, core_fraction)
    section = _ogrid_section(n_core, counts, core_fraction, core_bulge)

    xy = section.positions(radii)  # (n_st, n2d, 2)
    nodes = np.concatenate([xy, np.broadcast_to(z[:, None, None], xy.shape[:2] + (1,))], axis=2)
    nodes = nodes.reshape(-1, 3)

    region_names: list[str] = []
    blocks, block_regions = [], []
    n2d = section.n_nodes
    for seg, station0 in zip(segments, first_station):
        for k, layer in enumerate(seg.layers):
            if layer.region is None:
                continue
            if layer.region not in region_names:
                region_names.append(layer.region)
            quads = section.quads[section.quad_layer == k]
            offsets = (station0 + np.arange(seg.n_axial)) * n2d
            bottom = quads[None, :, :] + offsets[:, None, None]
            hexes = np.concatenate([bottom, bottom + n2d], axis=2).reshape(-1, 8)
            blocks.append(hexes)
            block_regions.append(np.full(len(hexes), region_names.index(layer.region)))
    if not blocks:
        raise ValueError("every layer of every segment is void: no elements")
    element_region = np.concatenate(block_regions)
    mesh = HexMesh(
        nodes=nodes,
        elements=np.vstack(blocks),
        element_region=element_region,
        region_names=region_names,
        element_sets={
            name: np.flatnonzero(element_region == i) for i, name in enumerate(region_names)
        },
    ).without_unused_nodes()
    return cut_to_symmetry(mesh, symmetry)


def cylinder(
    radius: float,
    length: float,
    n_radial: int,
    n_axial: int,
    symmetry: str = "full",
    region: str = "bar",
    n_circ: int | None = None,
) -> HexMesh:
    """Solid cylinder of ``radius`` along z in [0, length] (e.g. the Taylor bar).

    ``n_radial`` is the number of cells from the axis to the surface along x; the O-grid core
    takes about 70 % of them, so ``n_circ`` (cells around, a multiple of 8) defaults to about
    2.7 x ``n_radial``. The volume is exactly that of the inscribed ``n_circ``-gon prism.
    """
    if n_radial < 2:
        raise ValueError("n_radial must be >= 2 (one core cell and one ring cell)")
    n_core = n_circ // 4 if n_circ else max(2, 2 * round(n_radial / 1.46))
    ring = max(1, n_radial - n_core // 2)
    segment = Segment(0.0, length, n_axial, [Layer(radius, region, n_radial=ring)])
    return revolve([segment], 4 * n_core, symmetry)


# --------------------------------------------------------------------------- sphere


_CUBE_FACES = (  # (normal axis, sign, tangential axis 1, tangential axis 2), e1 x e2 = normal
    (0, +1, 1, 2), (0, -1, 2, 1),
    (1, +1, 2, 0), (1, -1, 0, 2),
    (2, +1, 0, 1), (2, -1, 1, 0),
)


def sphere(
    radius: float,
    n: int,
    symmetry: str = "full",
    region: str = "sphere",
    core_fraction: float = CORE_FRACTION_SPHERE,
    core_bulge: float = CORE_BULGE_SPHERE,
) -> HexMesh:
    """Cube-sphere centred at the origin: an inner cube with rounded faces and six mapped
    shells whose outer nodes lie on the sphere, equally spaced in angle.

    ``n`` is the number of cells from the centre to the surface along an axis (>= 2); the
    cube takes about half of them (``2 round(0.53 n)`` cells per cube edge, which is also the
    number of surface quads per cube face edge). The volume is that of the inscribed body
    with bilinear faces, below 4/3 pi R^3 by about 6.5 % at n = 4, 1.7 % at n = 8 and
    0.75 % at n = 12 (faceting error, ~ the square of the angular cell size).
    """
    if n < 2:
        raise ValueError("sphere needs n >= 2 cells per radius")
    if core_fraction * math.sqrt(3.0) >= 1.0:
        raise ValueError("inner cube must lie inside the sphere")
    half_core = max(1, round(0.53 * n))
    n_cube = 2 * half_core
    n_shell = max(1, n - half_core)
    m = n_cube + 1

    logical = -1.0 + 2.0 * np.arange(m) / n_cube
    gz, gy, gx = np.meshgrid(logical, logical, logical, indexing="ij")
    cube_logical = np.stack([gx.ravel(), gy.ravel(), gz.ravel()], axis=1)
    cube_id = np.arange(m**3).reshape(m, m, m)  # [k, j, i]
    half = core_fraction * radius
    cube_nodes = half * blended_core(cube_logical, core_bulge)

    on_surface = np.abs(cube_logical).max(axis=1) == 1.0
    surface_nodes = np.flatnonzero(on_surface)
    surface_index = np.full(m**3, -1)
    surface_index[surface_nodes] = np.arange(len(surface_nodes))
    inner = cube_nodes[surface_nodes]
    outer = radius * equiangular_direction(cube_logical[surface_nodes])
    frac = (np.arange(1, n_shell + 1) / n_shell)[:, None, None]
    shell_nodes = ((1.0 - frac) * inner + frac * outer).reshape(-1, 3)
    nodes = np.vstack([cube_nodes, shell_nodes])

    base = cube_id[:-1, :-1, :-1]
    dx, dy, dz = 1, m, m * m
    bottom = [base, base + dx, base + dx + dy, base + dy]
    cube_hexes = np.stack([c.ravel() for c in bottom + [c + dz for c in bottom]], axis=1)

    # Level l of shell node s: l = 0 is the cube surface node itself.
    level_ids = np.vstack(
        [surface_nodes, m**3 + np.arange(n_shell * len(surface_nodes)).reshape(n_shell, -1)]
    )
    shell_hexes = [
        _shell_hexes(cube_id, surface_index, level_ids, face) for face in _CUBE_FACES
    ]
    mesh = HexMesh(
        nodes=nodes,
        elements=np.vstack([cube_hexes] + shell_hexes),
        region_names=[region],
        element_sets={region: np.arange(len(cube_hexes) + sum(map(len, shell_hexes)))},
    )
    return cut_to_symmetry(mesh, symmetry)


def _shell_hexes(cube_id, surface_index, level_ids, face) -> np.ndarray:
    """Hexes stacked outwards on one cube face: bottom quad on level l, top on l + 1; the
    quad is counter-clockwise seen from outside, as the node ordering wants."""
    normal, sign, e1, e2 = face
    m = cube_id.shape[0]
    index = [slice(None)] * 3  # cube_id axes are (k, j, i) = (z, y, x)
    index[2 - normal] = m - 1 if sign > 0 else 0
    face_ids = cube_id[tuple(index)]  # 2-D, remaining axes in (z, y, x) order minus normal
    remaining = [a for a in (2, 1, 0) if a != normal]  # physical axes of face_ids' dims
    face_ids = face_ids.transpose(remaining.index(e1), remaining.index(e2))  # [e1, e2]
    quad = np.stack(
        [face_ids[:-1, :-1], face_ids[1:, :-1], face_ids[1:, 1:], face_ids[:-1, 1:]], axis=-1
    ).reshape(-1, 4)
    quad_surface = surface_index[quad]
    levels = level_ids[:, quad_surface]  # (n_levels, nq, 4)
    return np.concatenate([levels[:-1], levels[1:]], axis=2).reshape(-1, 8)
