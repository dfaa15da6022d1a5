"""Projectile catalogue: the documented numbers of each library projectile, with sources.

This module holds the reference numbers only (what users and the API see: calibre, length,
mass, twist). The hex meshes are built from these numbers in `solver/projectiles/`, whose tests
hold the meshed mass, centre of mass and inertia against the values here.
Tags as in `solver/reference/__init__.py`; § numbers point into physics_reference.md.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

GRAIN = 64.79891e-6  # kg


@dataclass(frozen=True)
class ProjectileInfo:
    id: str
    name: str
    kind: str                      # "bullet" | "sphere"
    diameter: float                # [m]
    length: float                  # [m]
    mass: float                    # [kg]
    twist: float | None            # barrel twist, length per turn [m]; None: no spin
    axisymmetric: bool
    materials: tuple[str, ...]     # material library names of its parts
    description: str
    sources: dict[str, str] = field(default_factory=dict)
    # Forrestal nose-shape factor N: the mean normal pressure of the target flow on the nose is
    # N ρ v² (cavity-expansion penetration theory, Forrestal, Altman, Cargile, Hanchak 1994,
    # Int J Impact Eng 15(4): tangent ogive of calibre-radius-head ψ: N = (8ψ − 1)/(24ψ²);
    # hemisphere 0.5; flat 1). Used by the effects planner to decide rigid or deformable.
    nose_factor: float = 1.0
    # materials the gel touches (the nose and outside); () means all of `materials`
    exposed_materials: tuple[str, ...] = ()

    def public(self) -> dict:
        """The catalogue entry in edge units (mm, g), as the API and CLI show it."""
        return {
            "id": self.id, "name": self.name, "kind": self.kind,
            "diameter_mm": round(self.diameter * 1e3, 4), "length_mm": round(self.length * 1e3, 4),
            "mass_g": round(self.mass * 1e3, 4),
            "twist_mm_per_turn": None if self.twist is None else round(self.twist * 1e3, 3),
            "axisymmetric": self.axisymmetric, "materials": list(self.materials),
            "description": self.description, "sources": dict(self.sources),
        }


BULLET_7N6 = ProjectileInfo(
    id="7n6", name="5.45×39 mm 7N6 (steel core)", kind="bullet",
    diameter=5.61e-3,              # [V] Fackler et al. 1984 (§3a)
    length=25.0e-3,                # [V] Fackler et al. 1984: 2.5 cm (§3a)
    mass=3.42e-3,                  # [V] 3.4 g Fackler 1984; 3.43 g Wikipedia/DiMaio (§3a)
    twist=255e-3,                  # [V] Wikipedia cartridge data, 1 turn in 255 mm (§3a)
    axisymmetric=True,
    materials=("steel-1006", "lead", "copper-ofhc"),
    description="Copper-plated steel jacket, mild-steel core, lead filler ahead of the core and a "
                "~5 mm air cavity in the nose: the centre of mass lies towards the tail.",
    sources={"dimensions": "Fackler, Surinchak, Malinowski, Bowen 1984, J Trauma 24(3)",
             "construction": "DiMaio, Gunshot Wounds; Fackler's AK-74 description (nose cavity ~5 mm)"},
    # [D] tangent ogive of 17.5 mm virtual length on a 2.805 mm radius (solver/projectiles/library.py):
    # ogive radius (17.5² + 2.805²)/(2·2.805) = 56.0 mm, ψ = 9.98, N = (8ψ − 1)/(24ψ²) = 0.033
    nose_factor=0.033,
    exposed_materials=("steel-1006",),   # [V] copper-plated steel jacket (plating folded in, library.py)
)

BULLET_VMAX = ProjectileInfo(
    id="vmax-5.45", name="5.45 mm V-MAX type (polymer tip, lead core)", kind="bullet",
    diameter=5.61e-3,              # [A] same groove diameter as the 7N6 (5.45×39 barrel)
    length=19.0e-3,                # [A] not found (§3b [NF]); typical of 60 gr .22 V-MAX profiles
    mass=60 * GRAIN,               # [V] the 5.45×39 V-MAX is sold as 60 gr = 3.888 g (§3b)
    twist=255e-3,                  # [A] fired from the same AK-74 barrel
    axisymmetric=True,
    materials=("polymer-tip", "lead", "gilding-metal"),
    description="Expanding varmint bullet: polymer tip in a cavity ahead of a lead core, thin "
                "gilding-metal jacket; expands violently on impact.",
    sources={"construction": "Hornady product text (§3b)", "mass": "60 gr 5.45×39 V-MAX"},
    # [D] tangent ogive of 8.64 mm virtual length on 2.805 mm: ogive radius 14.7 mm, ψ = 2.62, N = 0.121
    nose_factor=0.121,
    exposed_materials=("polymer-tip", "gilding-metal"),   # [C] polymer tip ahead of the jacket mouth
)


def sphere_info(diameter: float, material: str = "steel-bb", density: float = 7850.0) -> ProjectileInfo:
    """A solid sphere of any diameter and library material; mass = ρ·π·d³/6 [D]. The material
    matters beyond the mass: the effects planner judges rigid vs deformable on its yield."""
    label = "steel" if material.startswith("steel") else material
    return ProjectileInfo(
        id=f"{label}-sphere", name=f"{label} sphere Ø{diameter * 1e3:g} mm", kind="sphere",
        diameter=diameter, length=diameter, mass=density * math.pi * diameter ** 3 / 6.0,
        twist=None, axisymmetric=True, materials=(material,),
        description=f"Solid {label} sphere" + (" (gelatin calibration BB when 4.5 mm)." if label == "steel" else "."),
        sources={"mass": f"[D] ρ {density:g} kg/m³ × sphere volume (physics_reference §1d)"},
        nose_factor=0.5,               # [D] hemispherical nose (Forrestal 1994)
    )


BB_4_5 = ProjectileInfo(**{**sphere_info(4.5e-3).__dict__, "id": "bb-4.5",
                           "name": "4.5 mm steel BB (FBI gelatin calibration)",
                           "sources": {"standard": "FBI protocol, Hornady LE catalogue (§1d)",
                                       "mass": "[D] 0.375 g = 7850 kg/m³ × π(4.5 mm)³/6"}})

CATALOGUE: dict[str, ProjectileInfo] = {p.id: p for p in (BULLET_7N6, BULLET_VMAX, BB_4_5)}
