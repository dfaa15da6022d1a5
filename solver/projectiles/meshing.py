"""Continuous profiles -> hex meshes (O-grid revolve, cube-sphere), sized by elements per radius.

Mass-preserving radii: an O-grid layer's outer nodes lie on the circle, so the meshed
cross-section is the inscribed ``n_circ``-gon, short of πr² by ≈ (2π/n)²/6 (2.6 % at 16
cells around, the coarse presets). Every layer radius is therefore scaled by
``f = sqrt(2π / (n sin(2π/n)))`` so that each layer's polygon has the area of its circle: the
mass of every part (and its axial distribution) is kept, the vertices stand out by f − 1
(1.3 % at n = 16) and the flats fall short by 1 − f cos(π/n) (0.65 %). The cube-sphere is
likewise scaled uniformly to the volume of the true sphere. Without this, the mass error of
the coarse presets alone would exceed the 2 % the tests allow.
"""
from __future__ import annotations

import math

import numpy as np

from solver.mesh import HexMesh, Layer, Segment, revolve, sphere

from .profile import RevolvedBody, SphereBody

SYMMETRY_FRACTION = {"full": 1.0, "half": 0.5, "quarter": 0.25}


def circumferential_cells(elements_per_radius: int) -> int:
    """Cells around the circumference: ≈ 2π × elements per radius (cells about square at the
    surface), a multiple of 8 (so the half/quarter cuts are node planes), at least 16."""
    return 8 * max(2, round(2.0 * math.pi * elements_per_radius / 8.0))


def area_preserving_factor(n_circ: int) -> float:
    """Radius scale that gives the inscribed n-gon the area of the circle: πr² = n/2 (fr)² sin(2π/n)."""
    return math.sqrt(2.0 * math.pi / (n_circ * math.sin(2.0 * math.pi / n_circ)))


def _scaled(radius, f):
    if callable(radius):
        return lambda z: f * radius(z)
    if isinstance(radius, (tuple, list)):
        return (f * radius[0], f * radius[1])
    return f * radius


def mesh_revolved_body(body: RevolvedBody, elements_per_radius: int, symmetry: str = "full",
                       preserve_area: bool = True) -> HexMesh:
    """O-grid hex mesh of a profile: element size ≈ (max radius)/elements_per_radius along the
    axis and around; each segment gets at least one cell; regions are the part names."""
    if elements_per_radius < 1:
        raise ValueError(f"elements_per_radius must be >= 1, got {elements_per_radius}")
    n_circ = circumferential_cells(elements_per_radius)
    f = area_preserving_factor(n_circ) if preserve_area else 1.0
    h = body.max_radius() / elements_per_radius
    segments = []
    for seg in body.segments:
        n_axial = max(1, math.ceil((seg.z1 - seg.z0) / h - 1e-9))
        if any(seg.is_curved(k) for k in range(len(seg.layers))):
            # a curved (ogive) segment also needs stations close enough that the chord between
            # them follows the surface: limit the radius change per cell to h / 2
            drop = abs(seg.radius(len(seg.layers) - 1, seg.z1) - seg.radius(len(seg.layers) - 1, seg.z0))
            n_axial = max(n_axial, math.ceil(2.0 * drop / h))
        segments.append(Segment(seg.z0, seg.z1, n_axial,
                                [Layer(_scaled(lay.outer_radius, f), lay.part) for lay in seg.layers]))
    return revolve(segments, n_circ, symmetry)


def mesh_sphere(body: SphereBody, elements_per_radius: int, symmetry: str = "full",
                preserve_volume: bool = True) -> HexMesh:
    """Cube-sphere with its nose pole at z = 0, scaled to the true sphere volume."""
    # at least 3 cells per radius: at 2 the cube-sphere is 22 % short in volume and its faceted
    # pole would stand 9 % of the radius proud after the volume correction (3 or 4: 2.3 %)
    mesh = sphere(body.radius, max(3, elements_per_radius), symmetry, region=body.part)
    scale = 1.0
    if preserve_volume:
        full_volume = mesh.element_volumes().sum() / SYMMETRY_FRACTION[symmetry]
        scale = (4.0 / 3.0 * math.pi * body.radius ** 3 / full_volume) ** (1.0 / 3.0)
    mesh = mesh.transformed(rotation=np.eye(3) * scale)
    return mesh.transformed(translation=(0.0, 0.0, -mesh.nodes[:, 2].max()))
