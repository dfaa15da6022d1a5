"""Effects planner: from a scene, decide which physics to simulate, and say why.

Every decision is recorded with its reason (and whether the user forced it through
`scene.effects`), so the result file, the job status and the result page can show exactly
what was simulated. Pure Python: the API calls it for estimates without importing numba.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from solver.mesh.block import PROTECTED_DIAMETERS, PROTECTED_RADII
from solver.reference.materials import JohnsonCook, J2LinearHardening, LIBRARY as MATERIALS
from solver.scene import Scene

# a projectile is treated as rigid when the mean pressure of the gel flow on its nose (N ρ v²,
# cavity-expansion theory with the nose-shape factor N, ProjectileInfo.nose_factor) stays below
# this fraction of the yield stress of the softest material the gel touches
RIGID_PRESSURE_FRACTION = 0.2
# the shock EOS is used when the linear bulk law misses the Hugoniot pressure by more than this
SHOCK_EOS_TOLERANCE = 0.02
GEL_DENSITY = 1030.0
GEL_C0, GEL_S = 1520.0, 2.0


@dataclass
class Decision:
    name: str
    value: bool | str
    reason: str
    forced: bool = False


@dataclass
class Effects:
    model_extent: str
    rigid_projectile: bool
    shock_eos: bool
    thermal_softening: bool
    strain_rate: bool
    friction: bool
    spin: bool
    decisions: list[Decision] = field(default_factory=list)
    far_field_coarsening: bool = False   # longer z cells far from the shot line (solver/mesh/block.py)
    time_subcycling: bool = False        # 2 or 4 fine steps at once away from the bullet (solver/kernels/subcycle.py)

    def as_list(self) -> list[dict]:
        return [asdict(d) for d in self.decisions]


def softest_yield(material_names) -> tuple[float, str]:
    best = (math.inf, "")
    for name in material_names:
        st = MATERIALS[name].strength
        y = st.A if isinstance(st, JohnsonCook) else st.yield_stress if isinstance(st, J2LinearHardening) else math.inf
        best = min(best, (y, name))
    return best


def expects_tumble(scene: Scene) -> bool:
    """A bullet (not a sphere) that enters yawed tumbles in gel: the overturning moment grows with the yaw
    (the 7N6 at 918 m/s with 1.5° turns after about 10 cm). With no yaw a symmetric model cannot tumble."""
    return scene.yaw_deg > 0.0 and scene.projectile_info().kind != "sphere"


def plan_effects(scene: Scene) -> Effects:
    info = scene.projectile_info()
    v = scene.impact_velocity_m_s
    forced = scene.effects
    decisions: list[Decision] = []

    def decide(name, value, reason):
        if name in forced:
            decisions.append(Decision(name, forced[name], f"forced by the scene (planner: {value}; {reason})", True))
            return forced[name]
        decisions.append(Decision(name, value, reason))
        return value

    # spin: only a yawed, spinning bullet has gyroscopic effects
    twist = scene.twist_mm_per_turn * 1e-3 if scene.twist_mm_per_turn else info.twist
    if info.kind == "sphere" or twist is None or not scene.spin:
        spin = decide("spin", False, "no spin: " + ("a sphere" if info.kind == "sphere" else
                                                    "not requested" if not scene.spin else "no barrel twist"))
    elif scene.yaw_deg == 0.0 and scene.friction_coefficient == 0.0:
        spin = decide("spin", False, "an axisymmetric bullet at zero yaw without friction: spin changes nothing "
                                     "(set a small yaw to see gyroscopic effects)")
    else:
        rate = 2 * math.pi * v / twist
        spin = decide("spin", True, f"yawed bullet: spin {rate:.0f} rad/s from a {twist * 1e3:.0f} mm twist")

    # model extent
    ox, oy = scene.impact_offset_mm
    axisymmetric = (info.axisymmetric and scene.yaw_deg == 0.0 and scene.obliquity_deg == 0.0
                    and ox == 0.0 and oy == 0.0 and not spin
                    and scene.block.width_mm == scene.block.height_mm)
    in_plane = (info.axisymmetric and not spin and oy == 0.0 and scene.yaw_plane_deg in (0.0, 180.0))
    if axisymmetric:
        extent = decide("model_extent", "quarter", "axisymmetric shot (no yaw, no spin effect, normal "
                                                   "incidence, centred, square block): quarter model")
    elif in_plane:
        extent = decide("model_extent", "half", "motion stays in the x–z plane (yaw and obliquity in that "
                                                "plane, no spin): half model")
    else:
        extent = decide("model_extent", "full", "three-dimensional motion (spin, yaw out of plane or offset): "
                                                "full model")

    # rigid or deformable projectile
    nose_pressure = info.nose_factor * GEL_DENSITY * v * v
    exposed = info.exposed_materials or info.materials
    softest, softest_name = softest_yield(exposed)
    if nose_pressure < RIGID_PRESSURE_FRACTION * softest:
        rigid = decide("rigid_projectile", True,
                       f"mean nose pressure ~{nose_pressure / 1e6:.0f} MPa (N ρv², N = {info.nose_factor:g}) stays "
                       f"below {RIGID_PRESSURE_FRACTION:.0%} of the yield of its {softest_name} "
                       f"({softest / 1e6:.0f} MPa): the projectile does not deform")
    else:
        rigid = decide("rigid_projectile", False,
                       f"mean nose pressure ~{nose_pressure / 1e6:.0f} MPa (N ρv², N = {info.nose_factor:g}) reaches "
                       f"{nose_pressure / softest:.0%} of the yield of its {softest_name} "
                       f"({softest / 1e6:.0f} MPa): the projectile deforms")

    # shock EOS: compare the Hugoniot pressure with the linear bulk law at the impact particle speed
    up = v * 0.5          # particle speed in the gel at impact of a much denser projectile (upper estimate: v)
    us = GEL_C0 + GEL_S * up
    p_hugoniot = GEL_DENSITY * us * up
    mu = us / (us - up) - 1.0
    p_linear = GEL_DENSITY * GEL_C0 ** 2 * mu
    mismatch = abs(p_hugoniot - p_linear) / p_hugoniot
    if mismatch > SHOCK_EOS_TOLERANCE:
        shock = decide("shock_eos", True, f"impact shock: the linear bulk law misses the Hugoniot pressure "
                                          f"by {mismatch:.0%} at {up:.0f} m/s particle speed")
    else:
        shock = decide("shock_eos", False, f"weak shock: linear bulk law within {mismatch:.1%} of the Hugoniot")

    metal = not rigid
    thermal = decide("thermal_softening", metal, "deformable metal parts heat adiabatically (Johnson–Cook)"
                     if metal else "rigid projectile: no plastic work in the metal")
    rate = decide("strain_rate", metal, "Johnson–Cook strain-rate hardening of the deforming metal"
                  if metal else "rigid projectile: no metal strength needed")
    friction = decide("friction", scene.friction_coefficient > 0.0,
                      f"Coulomb friction μ = {scene.friction_coefficient:g} requested" if scene.friction_coefficient > 0
                      else "frictionless contact (μ = 0)")
    if expects_tumble(scene):
        # measured (session 10): the yawed 7N6 at 918 m/s tumbles and drifts 50-70 mm off the shot line
        # into the coarsened columns; its standard run exits at 114.2 m/s there against 135.8 m/s on the
        # tensor mesh (neck 94.8 vs 92.6 mm), far outside the 3 % a reduction may cost
        coarsening = decide("far_field_coarsening", False,
                            "a yawed bullet tumbles and can drift far off the shot line, where coarser cells "
                            "change its drag (7N6 918 m/s, standard: exit 114 vs 136 m/s): the whole block keeps "
                            "the fine z spacing")
    else:
        coarsening = decide("far_field_coarsening", True,
                            f"cells farther from the shot line than {PROTECTED_RADII:g} fine-zone radii and "
                            f"{PROTECTED_DIAMETERS:g} projectile diameters are made "
                            "2-8x longer along the shot line (up to their width), their extra nodes tied to the "
                            "longer neighbours: fewer elements; the fine zone and the stressed zone's edge keep "
                            "the fine mesh, and a bullet that drifts out there meets cells of their width")
    # measured (session 11, preview, tests/physics/test_effect_reductions.py, subcycled vs plain): the
    # quarter-model 7N6 918 m/s +0.6 % exit / -0.5 % zone, the quarter-model BB +1.2 / -1.2 %, the 3 deg
    # yawed half-model 7N6 -0.1 / +0.8 %, for 0.60-0.79 of the element updates (the same to the digit in
    # session 13); the one full model measured, the BB at 179.8 m/s, exited at 77.1 instead of 80.1 m/s
    # (-3.7 %, session 11, beyond the 3 % a reduction may cost; -1.7 % with every element kept at level 0:
    # its rigid contact follows the step size) and at 78.0 instead of 79.5 m/s (-1.9 %) in session 13 after
    # a rebuild that changed only round-off. So subcycling is on for the extents where it kept the headlines
    # in every measurement and off for the full model. All those pairs have rigid projectiles; the deforming
    # V-MAX (validation case v-max-918, preview, quarter) subcycled by default stopped at 158.5 mm with a
    # frontal area of 15.0x against 146.3 mm and 3.86x plain (session 10; target < 150 mm): off for
    # deformable projectiles until that is understood. Session 17 (calibrated gel, level-0 zone 6 projectile
    # radii): quarter 7N6 -1.3 / +0.0 %, quarter BB +1.1 / +0.0 %, half 7N6 -0.1 / +1.6 %, for 0.70-0.87 of the
    # element updates on these small blocks; the full-model BB -0.4 / +1.4 % (one measurement: still off)
    if not rigid:
        subcycling = decide("time_subcycling", False,
                            "deformable projectile: subcycled, the V-MAX at 918 m/s (quarter model) stopped at "
                            "158.5 mm with a 15x frontal area instead of 146 mm and 3.9x, so its cells and the "
                            "gel around them are all updated every step; force it on for a faster look")
    elif extent in ("quarter", "half"):
        subcycling = decide("time_subcycling", True,
                            f"{extent} model: cells away from the bullet are updated every 2nd or 4th step "
                            "(nodal partition, Belytschko et al. 1979): 0.45-0.9 of the element updates; measured "
                            "on quarter and half models within 1.6 % of the plain run's exit velocity and "
                            "stressed zone")
    else:
        subcycling = decide("time_subcycling", False,
                            "full model: updating the cells away from the bullet every 2nd or 4th step moved a "
                            "full-model BB's exit velocity by -3.7 % (and by -1.9 % after a round-off-level change), "
                            "not shown to stay within the 3 % a reduction may cost (quarter and half models: within "
                            "1.6 %); force it on for a faster look")
    return Effects(extent, bool(rigid), bool(shock), bool(thermal), bool(rate), bool(friction), bool(spin), decisions,
                   bool(coarsening), bool(subcycling))
