"""Projectile meshes and mass properties (see ``build_projectile``).

``profile``: continuous bodies of revolution and their design mass properties (pure Python);
``library``: the documented 7N6, V-MAX and sphere constructions (pure Python); ``meshing``:
profile -> hex mesh; ``mass``: mass, CoM and inertia from the hexes; ``build``: the entry
point; ``outline``: 2-D drawings for ``GET /bullets`` (pure Python).

Names are imported lazily so that the API can use ``projectile_outline`` without importing
numpy, meshio or the mesh generators.
"""
from importlib import import_module

_EXPORTS = {
    "ProjectileMesh": "build", "build_body": "build", "build_projectile": "build",
    "revolved_body_from_scene": "build",
    "body_7n6": "library", "body_vmax": "library", "library_body": "library", "steel_sphere": "library",
    "MassProperties": "mass", "mass_properties": "mass",
    "outline_svg_paths": "outline", "projectile_outline": "outline", "svg_path": "outline",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        return getattr(import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
