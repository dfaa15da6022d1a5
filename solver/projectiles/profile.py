"""Bodies of revolution described by their continuous profile: the geometry every library
bullet is built from, before any meshing.

A :class:`RevolvedBody` is a stack of axial :class:`ProfileSegment` s, each with the same
number of radial :class:`ProfileLayer` s (innermost first), exactly the topology that
:func:`solver.mesh.revolve` meshes. Keeping the continuous profile separate from the mesh lets
the same description give

* the hex mesh (:mod:`solver.projectiles.meshing`),
* the *design* mass properties, integrated from the exact profile (:func:`design_mass_properties`),
  against which the meshed values are tested, and
* the 2-D outline drawn beside the bullet choice (:mod:`solver.projectiles.outline`).

Frame: SI, the axis is z, the nose points +z with the nose tip at z = 0 and the body at z < 0.
Pure Python (math only): the API imports this without numpy-heavy or numba code.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Sequence, Union

Radius = Union[float, tuple[float, float], Callable[[float], float]]


@dataclass(frozen=True)
class ProfileLayer:
    """One radial layer of a segment, from the previous layer's outer radius (0 for the first)
    to ``outer_radius``: a constant, a ``(r at z0, r at z1)`` pair (linear in z) or a callable
    ``r(z)``. ``part``: the part (mesh region) name, or ``None`` for a void such as a nose cavity."""
    outer_radius: Radius
    part: str | None


@dataclass(frozen=True)
class ProfileSegment:
    """Axial slice ``z0 < z1`` (z1 nearer the nose) and its radial layers."""
    z0: float
    z1: float
    layers: tuple[ProfileLayer, ...]

    def radius(self, k: int, z: float) -> float:
        """Outer radius of layer ``k`` at ``z`` (0 below the innermost layer, k = -1)."""
        if k < 0:
            return 0.0
        r = self.layers[k].outer_radius
        if callable(r):
            return float(r(z))
        if isinstance(r, (tuple, list)):
            return r[0] + (r[1] - r[0]) * (z - self.z0) / (self.z1 - self.z0)
        return float(r)

    def is_curved(self, k: int) -> bool:
        return callable(self.layers[k].outer_radius)


@dataclass(frozen=True)
class RevolvedBody:
    """A projectile as a body of revolution: segments from the base (first) to the nose (last)."""
    name: str
    segments: tuple[ProfileSegment, ...]
    part_materials: dict[str, str]          # part -> material library name
    notes: str = ""
    extra: dict[str, float] = field(default_factory=dict)   # named design dimensions [m]

    def __post_init__(self):
        parts = {lay.part for seg in self.segments for lay in seg.layers} - {None}
        missing = sorted(parts - set(self.part_materials))
        if missing:
            raise ValueError(f"{self.name}: parts without a material: {missing}")

    @property
    def z_base(self) -> float:
        return self.segments[0].z0

    @property
    def z_nose(self) -> float:
        return self.segments[-1].z1

    @property
    def length(self) -> float:
        return self.z_nose - self.z_base

    def outer_radius(self, z: float) -> float:
        for seg in self.segments:
            if seg.z0 <= z <= seg.z1:
                return seg.radius(len(seg.layers) - 1, z)
        raise ValueError(f"z = {z} outside the body [{self.z_base}, {self.z_nose}]")

    def max_radius(self, samples_per_segment: int = 32) -> float:
        return max(seg.radius(len(seg.layers) - 1, seg.z0 + (seg.z1 - seg.z0) * i / samples_per_segment)
                   for seg in self.segments for i in range(samples_per_segment + 1))


@dataclass(frozen=True)
class SphereBody:
    """A solid sphere of one part; its nose tip (the pole on +z) sits at z = 0."""
    name: str
    radius: float
    part: str
    material: str

    @property
    def part_materials(self) -> dict[str, str]:
        return {self.part: self.material}

    @property
    def length(self) -> float:
        return 2.0 * self.radius


# ------------------------------------------------------------------------------ shapes

def tangent_ogive(radius: float, ogive_length: float, z_virtual_tip: float) -> Callable[[float], float]:
    """r(z) of a tangent ogive of calibre radius ``radius`` whose (virtual, pointed) tip is at
    ``z_virtual_tip`` and which meets the cylinder tangentially ``ogive_length`` behind it.

    Ogive radius ρ = (a² + L²)/(2a); at a distance s behind the tip r = √(ρ² − (L − s)²) − (ρ − a).
    A meplat is made by starting the body a little behind the virtual tip (:func:`ogive_station`).
    """
    rho = (radius ** 2 + ogive_length ** 2) / (2.0 * radius)

    def r(z: float) -> float:
        s = min(max(z_virtual_tip - z, 0.0), ogive_length)
        return math.sqrt(max(rho * rho - (ogive_length - s) ** 2, 0.0)) - (rho - radius)
    return r


def ogive_station(radius: float, ogive_length: float, r_target: float) -> float:
    """Distance s behind the virtual ogive tip where the ogive radius equals ``r_target``."""
    rho = (radius ** 2 + ogive_length ** 2) / (2.0 * radius)
    return ogive_length - math.sqrt(rho * rho - (r_target + rho - radius) ** 2)


def offset_inwards(r: Callable[[float], float], wall: float) -> Callable[[float], float]:
    """Inner surface of a wall of constant radial thickness under the surface r(z)."""
    return lambda z: r(z) - wall


# ------------------------------------------------------------------------------ design values

@dataclass(frozen=True)
class DesignMassProperties:
    """Mass properties of the exact (continuous) profile: what the mesh should reproduce."""
    mass: float                          # [kg]
    com_z: float                         # [m], on the axis
    axial_inertia: float                 # I_zz about the CoM [kg m²]
    transverse_inertia: float            # I_xx = I_yy about the CoM [kg m²]
    part_masses: dict[str, float]        # [kg]


_GL5 = ((-0.9061798459386640, 0.2369268850561891), (-0.5384693101056831, 0.4786286704993665),
        (0.0, 0.5688888888888889), (0.5384693101056831, 0.4786286704993665),
        (0.9061798459386640, 0.2369268850561891))   # 5-point Gauss–Legendre on [-1, 1]


def design_mass_properties(body: RevolvedBody | SphereBody, densities: dict[str, float],
                           panels: int = 200) -> DesignMassProperties:
    """Integrate the exact profile: for each solid annulus r_in(z) < r < r_out(z) of density ρ,
        m = ρπ∫(r_o² − r_i²)dz,  S_z = ρπ∫z(r_o² − r_i²)dz,
        ∫x²dV = ∫y²dV = ρ(π/4)∫(r_o⁴ − r_i⁴)dz,  ∫z²dV = ρπ∫z²(r_o² − r_i²)dz,
    by composite 5-point Gauss–Legendre (``panels`` per segment; error ≪ 1e-6 for these
    smooth profiles). ``densities``: part -> ρ [kg/m³]. Spheres use the closed form.
    """
    if isinstance(body, SphereBody):
        rho = densities[body.part]
        m = rho * 4.0 / 3.0 * math.pi * body.radius ** 3
        i = 0.4 * m * body.radius ** 2
        return DesignMassProperties(m, -body.radius, i, i, {body.part: m})
    m = s_z = j_xx = j_zz = 0.0                      # j_xx = ∫x² dV, j_zz = ∫z² dV
    parts: dict[str, float] = {}
    for seg in body.segments:
        h = (seg.z1 - seg.z0) / panels
        for k, layer in enumerate(seg.layers):
            if layer.part is None:
                continue
            rho = densities[layer.part]
            pm = 0.0
            for p in range(panels):
                zc = seg.z0 + (p + 0.5) * h
                for xi, w in _GL5:
                    z = zc + 0.5 * h * xi
                    ro, ri = seg.radius(k, z), seg.radius(k - 1, z)
                    a2 = rho * math.pi * (ro * ro - ri * ri) * w * 0.5 * h
                    pm += a2
                    s_z += a2 * z
                    j_zz += a2 * z * z
                    j_xx += rho * math.pi / 4.0 * (ro ** 4 - ri ** 4) * w * 0.5 * h
            m += pm
            parts[layer.part] = parts.get(layer.part, 0.0) + pm
    zc = s_z / m
    return DesignMassProperties(mass=m, com_z=zc, axial_inertia=2.0 * j_xx,
                                transverse_inertia=j_xx + j_zz - m * zc * zc, part_masses=parts)


def check_continuous(segments: Sequence[ProfileSegment], name: str) -> None:
    """Adjacent segments must share their layer radii (the mesh shares those nodes)."""
    for i, (lo, hi) in enumerate(zip(segments, segments[1:])):
        if not math.isclose(lo.z1, hi.z0, rel_tol=0.0, abs_tol=1e-12):
            raise ValueError(f"{name}: segment {i + 1} starts at z = {hi.z0} but segment {i} ends at {lo.z1}")
        for k in range(len(lo.layers)):
            a, b = lo.radius(k, lo.z1), hi.radius(k, hi.z0)
            if not math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-15):
                raise ValueError(f"{name}: layer {k} radius jumps from {a * 1e3:.4g} mm to {b * 1e3:.4g} mm "
                                 f"at z = {lo.z1 * 1e3:.4g} mm; a revolved profile must be continuous")
