"""The library projectiles as continuous profiles (pure Python): one documented builder each.

Every dimension carries its source tag ([V] read in a primary text, [D] derived, [A] our
assumption; see ``solver/reference/__init__.py``); § numbers point into
``shared/research/physics_reference.md``. The catalogue numbers users see (calibre, length,
mass, twist) live in :mod:`solver.reference.projectiles`; this module adds the internal
construction, which for both bullets is largely *not found* in the sources ([NF], §3) and is
therefore designed here to reproduce the documented total mass and the published construction.

Frame: SI, axis z, nose tip at z = 0, body at z < 0 (nose pointing +z).
Distances written ``x`` below are measured backwards from the nose tip (x = −z).
"""
from __future__ import annotations

from typing import Callable

from solver.reference.materials import LIBRARY as MATERIALS
from solver.reference.projectiles import BB_4_5, BULLET_7N6, BULLET_VMAX, CATALOGUE

from .profile import (ProfileLayer as L, ProfileSegment as S, RevolvedBody, SphereBody,
                      check_continuous, ogive_station, tangent_ogive)

MM = 1e-3

# ------------------------------------------------------------------------------------- 7N6
# Design values of the 7N6 below, in mm from the nose tip (x) unless stated.
N6_RADIUS = BULLET_7N6.diameter / 2      # [V] 5.61 mm diameter, Fackler et al. 1984 (§3a)
N6_LENGTH = BULLET_7N6.length            # [V] 25 mm, Fackler et al. 1984 (§3a)
N6_OGIVE_LENGTH = 17.5 * MM              # [A] tangent ogive, virtual-point length ≈ 3.1 calibres
                                         #     (a long, slender spitzer as in 7N6 photographs)
N6_MEPLAT_RADIUS = 0.50 * MM             # [A] small meplat, Ø 1.0 mm: a drawn steel jacket ends in a
                                         #     blunt point, and a finer point only adds tiny O-grid cells
                                         #     that set the explicit time step (see meshing.py)
N6_BOAT_TAIL_LENGTH = 3.0 * MM           # [A] short boat-tail, as on the 7N6
N6_BASE_RADIUS = 2.25 * MM               # [A] base Ø 4.5 mm (boat-tail half-angle ≈ 11°)
N6_JACKET_WALL = 0.60 * MM               # [A] radial wall of the copper-plated steel jacket (brief: 0.6–0.7)
N6_TIP_SOLID = 2.3 * MM                  # [A] closed jacket nose ahead of the cavity (where the
                                         #     ogive is too thin to hold a cavity inside a 0.6 mm wall)
N6_CAVITY_LENGTH = 5.0 * MM              # [V] "about 5 mm" nose air space (Fackler, §3a)
N6_LEAD_END = 9.65 * MM                  # [D] lead filler / steel core interface: solved so the
                                         #     design mass is 3.420 g (component masses are [NF], §3a)
N6_PLATING_DEFAULT = 0.0                 # [A] plating folded into the steel jacket (see body_7n6)


def body_7n6(copper_plating: float = N6_PLATING_DEFAULT, lead_end: float = N6_LEAD_END) -> RevolvedBody:
    """5.45×39 mm 7N6: copper-plated mild-steel jacket, mild-steel core, lead filler ahead of
    the core, ~5 mm air cavity in the nose, tangent-ogive nose with a small meplat, boat-tail.

    Construction (physics_reference §3a): jacket copper-plated steel [V]; core mild steel with a
    short lead filler ahead of it and an air space in the nose [V]; cavity about 5 mm [V].
    Not found [NF]: component masses, core length and diameter, ogive geometry. Chosen here:

    ====================  =============================================================
    diameter, length      5.61 mm, 25.0 mm [V]
    nose                  tangent ogive, 17.5 mm virtual length, meplat Ø 1.0 mm [A];
                          the ogive meets the bearing 15.9 mm behind the tip
    boat-tail             3.0 mm long to a Ø 4.5 mm base [A]; cylindrical bearing from
                          15.9 to 22.0 mm
    jacket                steel-1006, 0.60 mm radial wall, closed at the nose over the first
                          2.3 mm, open at the base (core heel exposed) [A]
    nose cavity           void from 2.3 to 7.3 mm behind the tip (5.0 mm) [V]
    lead filler           7.3 to 9.65 mm, fills the jacket [A]
    steel core            9.65 mm to the base (15.35 mm long, Ø 4.41 mm in the bearing,
                          ogival front following the jacket) [A]
    ====================  =============================================================

    ``lead_end`` (the lead/core interface) was solved for the total mass 3.420 g [V]. The
    resulting design values (steel-1006 ρ 7896, lead ρ 11 340, plating folded in) are
    jacket 1.484 g, lead 0.244 g, core 1.692 g; centre of mass 15.38 mm behind the tip (61.5 %
    of the length: behind the middle, as published: "the centre of mass is shifted to its
    tail", seed paper; the cavity "moves the centre of mass rearward", Fackler §3a); axial
    inertia I_zz = 1.174e-8 kg m², transverse I_xx = 1.142e-7 kg m² about the CoM. The test
    suite recomputes these from the profile and holds the mesh to them.

    ``copper_plating`` [m]: 0 (default) folds the plating into the steel jacket, which keeps
    the stable time step of the 0.6 mm wall (a real 10–30 µm plating layer as its own element
    layer would cut the projectile's time step ~30-fold, and its strength contribution is
    negligible, §2c). A positive value adds an outer ``plating`` layer (copper-ofhc) of that
    thickness taken out of the jacket wall, so the outside shape is unchanged.
    """
    a, wall = N6_RADIUS, N6_JACKET_WALL
    if not 0.0 <= copper_plating < 0.5 * wall:
        raise ValueError(f"copper_plating must be in [0, {0.5 * wall}) m, got {copper_plating}")
    x_meplat = ogive_station(a, N6_OGIVE_LENGTH, N6_MEPLAT_RADIUS)
    ogive = tangent_ogive(a, N6_OGIVE_LENGTH, z_virtual_tip=x_meplat)   # nose tip (meplat) at z = 0
    z_shoulder = x_meplat - N6_OGIVE_LENGTH
    z_bt = -N6_LENGTH + N6_BOAT_TAIL_LENGTH
    z_tip, z_cav, z_lead = -N6_TIP_SOLID, -(N6_TIP_SOLID + N6_CAVITY_LENGTH), -lead_end
    if not z_shoulder < z_lead < z_cav:
        raise ValueError("7N6: the lead filler must end inside the ogive, behind the cavity")
    inner = lambda z: ogive(z) - wall                                    # noqa: E731 jacket bore
    r_tip_inner = 0.8 * N6_MEPLAT_RADIUS     # mesh-only split of the solid tip (same material);
                                             # 0.8 keeps the smallest tip cells largest

    def layers(core_r, core_part, outer_r, tip_split=None):
        """[core/filler/void, jacket, (plating)] for one segment."""
        if copper_plating == 0.0:
            return (L(core_r, core_part), L(outer_r, "jacket"))
        jacket_r = _shifted(outer_r, -copper_plating)
        return (L(core_r, core_part), L(jacket_r, "jacket"), L(outer_r, "plating"))

    segments = (
        S(-N6_LENGTH, z_bt, layers((N6_BASE_RADIUS - wall, a - wall), "core", (N6_BASE_RADIUS, a))),
        S(z_bt, z_shoulder, layers(a - wall, "core", a)),
        S(z_shoulder, z_lead, layers(inner, "core", ogive)),
        S(z_lead, z_cav, layers(inner, "filler", ogive)),
        S(z_cav, z_tip, layers(inner, None, ogive)),
        S(z_tip, 0.0, layers((inner(z_tip), r_tip_inner), "jacket", ogive)),
    )
    check_continuous(segments, "7N6")
    parts = {"jacket": "steel-1006", "core": "steel-1006", "filler": "lead"}
    if copper_plating:
        parts["plating"] = "copper-ofhc"
    return RevolvedBody("7n6", segments, parts,
                        notes="7N6 construction chosen to match 3.42 g; see body_7n6 docstring",
                        extra={"cavity_front_x": N6_TIP_SOLID, "cavity_back_x": -z_cav,
                               "lead_end_x": lead_end, "shoulder_x": -z_shoulder,
                               "boat_tail_x": -z_bt})


# ------------------------------------------------------------------------------------ V-MAX
VM_RADIUS = BULLET_VMAX.diameter / 2     # [A] 5.61 mm, the 5.45×39 groove diameter (catalogue)
VM_LENGTH = BULLET_VMAX.length           # [A] 19.0 mm (catalogue, [NF] §3b)
VM_OGIVE_LENGTH = 8.64 * MM              # [D] tangent-ogive virtual length: solved for 3.888 g
VM_MEPLAT_RADIUS = 0.40 * MM             # [A] blunted point of the polymer tip, Ø 0.8 mm
VM_TIP_EXPOSED = 3.3 * MM                # [A] tip length ahead of the jacket mouth
VM_SHANK_RADIUS = 0.60 * MM              # [A] tip shank Ø 1.2 mm
VM_SHANK_LENGTH = 2.5 * MM               # [A] shank depth into the core cavity
VM_CAVITY_BEYOND_SHANK = 0.8 * MM        # [A] empty end of the cavity ahead of the lead ("hollow
                                         #     cavity", Hornady text §3b), which the tip is driven into
VM_JACKET_WALL = 0.35 * MM               # [A] thin gilding-metal jacket
VM_BASE_THICKNESS = 0.50 * MM            # [A] closed jacket cup base; flat base [A]


def body_vmax(ogive_length: float = VM_OGIVE_LENGTH) -> RevolvedBody:
    """5.45 mm V-MAX type: polymer tip whose shank sits in a cavity ahead of a lead core, thin
    gilding-metal jacket closed at the base (cup-drawn) and open at the mouth.

    Construction [V]: polymer tip in a hollow cavity ahead of the core (Hornady text, §3b);
    lead core and gilding-metal jacket [C] (§3b). All sizes are [NF] and chosen here [A]:

    ====================  =============================================================
    diameter, length      5.61 mm, 19.0 mm (catalogue [A])
    nose                  tangent ogive, 8.64 mm virtual length [D], tip blunted to Ø 0.8 mm
    polymer tip           exposed 3.3 mm, shank Ø 1.2 mm × 2.5 mm into the core [A]
    cavity                void Ø 1.2 mm × 0.8 mm ahead of the shank end [A]
    jacket                gilding metal, 0.35 mm radial wall, mouth at 3.3 mm, 0.5 mm
                          cup base, flat base [A]
    lead core             from the mouth to the base cup [A]
    ====================  =============================================================

    The ogive length was solved for the total mass 60 gr = 3.888 g [V]. Design values
    (gilding metal ρ 8520, lead 11 340, POM 1420): tip 0.032 g, jacket 0.831 g, lead 3.025 g;
    centre of mass 11.47 mm behind the tip (60.4 % of the length); I_zz = 1.409e-8 kg m²,
    I_xx = 8.11e-8 kg m² about the CoM (recomputed by the tests).

    Mesh note: the tip, lead and jacket share nodes (bonded); only the cavity is free surface.
    """
    a, wall = VM_RADIUS, VM_JACKET_WALL
    x_meplat = ogive_station(a, ogive_length, VM_MEPLAT_RADIUS)
    ogive = tangent_ogive(a, ogive_length, z_virtual_tip=x_meplat)
    z_shoulder = x_meplat - ogive_length
    z_mouth = -VM_TIP_EXPOSED
    z_shank = z_mouth - VM_SHANK_LENGTH
    z_cavity = z_shank - VM_CAVITY_BEYOND_SHANK
    z_cup = -VM_LENGTH + VM_BASE_THICKNESS
    inner = lambda z: ogive(z) - wall                                    # noqa: E731 jacket bore
    r_sh = VM_SHANK_RADIUS
    if not z_cup < z_shoulder:
        raise ValueError("V-MAX: the ogive must end ahead of the base cup")

    segments = [S(-VM_LENGTH, z_cup, (L(r_sh, "jacket"), L(a - wall, "jacket"), L(a, "jacket"))),
                S(z_cup, z_shoulder, (L(r_sh, "core"), L(a - wall, "core"), L(a, "jacket")))]
    for z0, z1, inner_part in ((z_shoulder, z_cavity, "core"), (z_cavity, z_shank, None),
                               (z_shank, z_mouth, "tip")):
        if z1 <= z0:
            raise ValueError("V-MAX: the cavity must lie inside the ogive")
        segments.append(S(z0, z1, (L(r_sh, inner_part), L(inner, "core"), L(ogive, "jacket"))))
    # exposed tip: all three layers polymer; the inner splits only shape the mesh
    segments.append(S(z_mouth, 0.0, (L((r_sh, 0.45 * VM_MEPLAT_RADIUS), "tip"),
                                     L((inner(z_mouth), 0.8 * VM_MEPLAT_RADIUS), "tip"),
                                     L(ogive, "tip"))))
    segments = tuple(segments)
    check_continuous(segments, "V-MAX")
    return RevolvedBody("vmax-5.45", segments,
                        {"tip": "polymer-tip", "core": "lead", "jacket": "gilding-metal"},
                        notes="V-MAX construction chosen to match 3.888 g; see body_vmax docstring",
                        extra={"mouth_x": VM_TIP_EXPOSED, "shank_end_x": -z_shank,
                               "cavity_end_x": -z_cavity, "shoulder_x": -z_shoulder})


# ------------------------------------------------------------------------------------ spheres
def steel_sphere(diameter: float, material: str = "steel-bb") -> SphereBody:
    """Solid sphere of any diameter (4.5 mm BB: 0.375 g at ρ 7850, §1d [D])."""
    return SphereBody(f"sphere-{diameter * 1e3:g}mm", diameter / 2.0, "sphere", material)


# ------------------------------------------------------------------------------------ registry
LIBRARY_BODIES: dict[str, Callable[[], RevolvedBody | SphereBody]] = {
    BULLET_7N6.id: body_7n6,
    BULLET_VMAX.id: body_vmax,
    BB_4_5.id: lambda: steel_sphere(BB_4_5.diameter),
}
assert set(LIBRARY_BODIES) == set(CATALOGUE), "every catalogue entry needs a builder"


def library_body(projectile_id: str) -> RevolvedBody | SphereBody:
    try:
        return LIBRARY_BODIES[projectile_id]()
    except KeyError:
        raise ValueError(f"unknown projectile '{projectile_id}'; known: {', '.join(sorted(LIBRARY_BODIES))}") from None


def part_densities(part_materials: dict[str, str]) -> dict[str, float]:
    """part -> density [kg/m³] from the material library."""
    unknown = sorted(m for m in part_materials.values() if m not in MATERIALS)
    if unknown:
        raise ValueError(f"unknown material(s) {unknown}; known: {', '.join(sorted(MATERIALS))}")
    return {p: MATERIALS[m].density for p, m in part_materials.items()}


def _shifted(r, dr):
    if callable(r):
        return lambda z: r(z) + dr
    if isinstance(r, tuple):
        return (r[0] + dr, r[1] + dr)
    return r + dr
