"""The one entry point: a scene's projectile (or a library id) -> its hex mesh, region
materials, catalogue info and full-body mass properties."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from solver.mesh import HexMesh, cut_to_symmetry, read_hex_mesh
from solver.reference.projectiles import CATALOGUE, ProjectileInfo, sphere_info
from solver.scene import LibraryProjectile, MeshFileProjectile, RevolvedProjectile, SphereProjectile

from .library import library_body, part_densities, steel_sphere
from .mass import MassProperties, mass_properties
from .meshing import mesh_revolved_body, mesh_sphere
from .profile import (DesignMassProperties, ProfileLayer, ProfileSegment, RevolvedBody, SphereBody,
                      design_mass_properties)

SYMMETRIES = ("full", "half", "quarter")


@dataclass
class ProjectileMesh:
    """A meshed projectile in its own frame (axis z, nose tip at z = 0, body at z < 0).

    ``mass_properties`` are full-body values even for half/quarter meshes; ``design`` holds the
    values of the exact continuous geometry (None for mesh files, which have no other geometry).
    """
    mesh: HexMesh
    region_materials: dict[str, str]
    info: ProjectileInfo
    symmetry: str
    mass_properties: MassProperties
    design: DesignMassProperties | None = None
    body: RevolvedBody | SphereBody | None = None


def build_projectile(spec, preset_elements_per_radius: int, symmetry: str = "full") -> ProjectileMesh:
    """Mesh a projectile. ``spec``: a library id, a scene projectile (library, sphere, revolved,
    mesh_file) or a :class:`RevolvedBody` / :class:`SphereBody`. ``preset_elements_per_radius``:
    the accuracy preset's ``projectile_elements_per_radius``. ``symmetry``: the block's."""
    if symmetry not in SYMMETRIES:
        raise ValueError(f"symmetry must be one of {SYMMETRIES}, got {symmetry!r}")
    if isinstance(spec, str):
        spec = LibraryProjectile(id=spec)
    if isinstance(spec, MeshFileProjectile):
        return _from_mesh_file(spec, symmetry)
    if isinstance(spec, LibraryProjectile):
        body, info = library_body(spec.id), CATALOGUE[spec.id]
    elif isinstance(spec, SphereProjectile):
        body = steel_sphere(spec.diameter_mm * 1e-3, spec.material)
        info = _sphere_info(body)
    elif isinstance(spec, RevolvedProjectile):
        body = revolved_body_from_scene(spec)
        info = None
    elif isinstance(spec, (RevolvedBody, SphereBody)):
        body, info = spec, None
    else:
        raise TypeError(f"cannot build a projectile from {type(spec).__name__}")
    return build_body(body, preset_elements_per_radius, symmetry, info)


def build_body(body: RevolvedBody | SphereBody, elements_per_radius: int, symmetry: str = "full",
               info: ProjectileInfo | None = None) -> ProjectileMesh:
    densities = part_densities(body.part_materials)
    if isinstance(body, SphereBody):
        mesh = mesh_sphere(body, elements_per_radius, symmetry)
    else:
        mesh = mesh_revolved_body(body, elements_per_radius, symmetry)
    mesh.validate()
    design = design_mass_properties(body, densities)
    if info is None:
        info = _sphere_info(body) if isinstance(body, SphereBody) else _revolved_info(body, design)
    return ProjectileMesh(mesh=mesh, region_materials={r: body.part_materials[r] for r in mesh.region_names},
                          info=info, symmetry=symmetry, design=design, body=body,
                          mass_properties=mass_properties(mesh, densities, symmetry))


# ------------------------------------------------------------------------------ custom profiles

def revolved_body_from_scene(spec: RevolvedProjectile) -> RevolvedBody:
    """Scene profile (z from the nose at 0 towards the base, mm) -> body in the +z-nose frame
    (z ≤ 0, m): one solid layer per segment, regions named after the materials."""
    r = spec.regions
    for i in range(1, len(r)):
        if not math.isclose(r[i].radius_start_mm, r[i - 1].radius_end_mm, rel_tol=1e-9, abs_tol=1e-12):
            raise ValueError(f"revolved profile '{spec.name}': regions[{i}].radius_start_mm "
                             f"({r[i].radius_start_mm:g}) differs from regions[{i - 1}].radius_end_mm "
                             f"({r[i - 1].radius_end_mm:g}); the O-grid revolve needs a continuous outline")
    nose = r[0].z_start_mm       # the scene's nose at z = 0; tolerate an offset start
    segments = tuple(
        ProfileSegment(-(s.z_end_mm - nose) * 1e-3, -(s.z_start_mm - nose) * 1e-3,
                       (ProfileLayer((s.radius_end_mm * 1e-3, s.radius_start_mm * 1e-3), s.material),))
        for s in reversed(r))
    return RevolvedBody(spec.name, segments, {s.material: s.material for s in r},
                        notes="custom revolved profile")


def _revolved_info(body: RevolvedBody, design: DesignMassProperties) -> ProjectileInfo:
    return ProjectileInfo(id="revolved", name=body.name, kind="bullet", diameter=2.0 * body.max_radius(),
                          length=body.length, mass=design.mass, twist=None, axisymmetric=True,
                          materials=tuple(sorted(set(body.part_materials.values()))),
                          description=body.notes or "custom revolved profile")


def _sphere_info(body: SphereBody) -> ProjectileInfo:
    density = part_densities(body.part_materials)[body.part]
    return sphere_info(2.0 * body.radius, body.material, density)


# ------------------------------------------------------------------------------ mesh files

def _from_mesh_file(spec: MeshFileProjectile, symmetry: str) -> ProjectileMesh:
    """Read a hex mesh (nose along +z), scale it by ``unit_m``, put its nose tip at z = 0,
    map its regions to materials; half/quarter cuts only for meshes symmetric about x = 0 / y = 0."""
    full = read_hex_mesh(spec.path, scale=spec.unit_m)
    unmapped = [r for r in full.region_names if r not in spec.region_materials]
    if unmapped:
        raise ValueError(f"mesh file {spec.path}: region(s) {unmapped} have no material in region_materials "
                         f"(mapped: {sorted(spec.region_materials)}; the file's regions: {full.region_names})")
    region_materials = {r: spec.region_materials[r] for r in full.region_names}
    densities = part_densities(region_materials)
    full = full.transformed(translation=(0.0, 0.0, -full.nodes[:, 2].max()))
    full_props = mass_properties(full, densities, "full")
    mesh, props = full, full_props
    if symmetry != "full":
        mesh = cut_to_symmetry(full, symmetry).validate()
        props = mass_properties(mesh, densities, symmetry)
        scale = math.sqrt(np.trace(full_props.inertia) / full_props.mass)    # radius of gyration
        if (abs(props.mass / full_props.mass - 1.0) > 1e-6
                or np.abs(props.center_of_mass - full_props.center_of_mass).max() > 1e-6 * scale
                or np.abs(props.inertia - full_props.inertia).max() > 1e-6 * np.abs(full_props.inertia).max()):
            raise ValueError(f"mesh file {spec.path} is not mirror-symmetric about the {symmetry} model's "
                             "plane(s) (or has no node planes there); use model_extent 'full'")
    radius = float(np.hypot(full.nodes[:, 0], full.nodes[:, 1]).max())
    info = ProjectileInfo(id="mesh_file", name=spec.path, kind="bullet", diameter=2.0 * radius,
                          length=float(np.ptp(full.nodes[:, 2])), mass=full_props.mass, twist=None,
                          axisymmetric=False, materials=tuple(sorted(set(region_materials.values()))),
                          description="hex mesh from file")
    return ProjectileMesh(mesh=mesh, region_materials=region_materials, info=info, symmetry=symmetry,
                          mass_properties=props)
