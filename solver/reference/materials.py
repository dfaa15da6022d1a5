"""Material library: every constant with its source beside it.

Status tags ([V], [C], [D], [A]) are explained in `solver/reference/__init__.py`; the citations
point into `shared/research/physics_reference.md` (section numbers in brackets), which names the
primary papers. SI units throughout: kg/m³, Pa, K, J/(kg·K), m/s.

A material is three independent choices, as in LS-DYNA/Radioss material + EOS cards:
  * strength (deviatoric response): elastic, J2 with linear hardening, or Johnson–Cook;
  * equation of state (pressure): linear bulk modulus, Mie–Grüneisen (Us–Up), linear polynomial;
  * failure: erosion at a critical equivalent plastic strain (None: never erodes on strain).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

CELSIUS_0 = 273.15  # K


# ------------------------------------------------------------------------------------------
# Strength models
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Elastic:
    """Purely elastic deviatoric response (hypoelastic, objective rate in the kernel)."""


@dataclass(frozen=True)
class J2LinearHardening:
    """von Mises plasticity, radial return: σ_y = σ_y0 + H·ε_p (LS-DYNA MAT_010 style)."""
    yield_stress: float          # σ_y0 [Pa]
    hardening_modulus: float     # H = dσ_y/dε_p [Pa]


@dataclass(frozen=True)
class JohnsonCook:
    """σ_y = (A + B ε_pⁿ)(1 + C ln(ε̇*/ε̇0))(1 − T*ᵐ), T* = (T − T_room)/(T_melt − T_room).

    Johnson & Cook 1983 (7th Int. Symp. Ballistics). ε̇* is the equivalent deviatoric strain
    rate; the rate term is only applied above ε̇0 (no softening below the reference rate).
    """
    A: float
    B: float
    n: float
    C: float
    m: float
    reference_strain_rate: float = 1.0   # ε̇0 [1/s]
    room_temperature: float = 293.0      # T_room [K]
    melt_temperature: float = 1811.0     # T_melt [K]


# ------------------------------------------------------------------------------------------
# Equations of state.  μ = ρ/ρ0 − 1;  E = internal energy per unit *initial* volume [Pa].
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class LinearEOS:
    """p = K·μ (with μ = V0/V − 1)."""
    bulk_modulus: float


@dataclass(frozen=True)
class MieGruneisen:
    """Us = c0 + s·up Hugoniot referenced Mie–Grüneisen (LS-DYNA *EOS_GRUNEISEN form).

    compression (μ > 0):
        p = ρ0 c0² μ [1 + (1 − γ0/2) μ − (a/2) μ²] / [1 − (s − 1) μ]² + (γ0 + a μ) E
    tension (μ < 0):
        p = ρ0 c0² μ + (γ0 + a μ) E
    """
    c0: float
    s: float
    gamma0: float
    a: float = 0.0


@dataclass(frozen=True)
class PolynomialEOS:
    """Linear-polynomial EOS (LS-DYNA *EOS_LINEAR_POLYNOMIAL):
    p = C0 + C1 μ + C2 μ² + C3 μ³ + (C4 + C5 μ + C6 μ²) E, with C2 = C6 = 0 in tension (μ < 0).
    """
    C0: float = 0.0
    C1: float = 0.0
    C2: float = 0.0
    C3: float = 0.0
    C4: float = 0.0
    C5: float = 0.0
    C6: float = 0.0


Strength = Elastic | J2LinearHardening | JohnsonCook
EOS = LinearEOS | MieGruneisen | PolynomialEOS


@dataclass(frozen=True)
class Material:
    name: str
    density: float                       # ρ0 [kg/m³]
    shear_modulus: float                 # G [Pa]
    strength: Strength
    eos: EOS
    erosion_plastic_strain: float | None = None   # erode when ε_p ≥ this (None: never)
    # erode when the element's time-step length (volume / largest face) falls below this fraction
    # of its initial length (None: never); LS-DYNA's time-step erosion (*CONTROL_TIMESTEP ERODE=1
    # with *CONTROL_TERMINATION DTMIN), measured on the element's own geometry so that a graded
    # mesh's flat cells are judged against their own shape and a shock's compression does not count
    erosion_distortion: float | None = None
    # erode at once (no ramp) when the element is compressed below this fraction of its initial
    # volume (None: never); LS-DYNA *MAT_ADD_EROSION VOLEPS. For a shock EOS it marks the end of the
    # law's range: a cell crushed towards the Us-Up singularity (V/V0 = 1 - 1/s) has a sound speed
    # that runs away and takes the model's time step with it
    erosion_volume_ratio: float | None = None
    # erode when the Cockcroft-Latham plastic work of the largest principal tensile stress,
    # W = integral of max(sigma_1, 0) d eps_p, reaches this value [Pa] (None: never); a stress-state
    # dependent ductile failure (Cockcroft & Latham 1968; Flores-Johnson et al. 2011 for lead and
    # brass): compressed metal does not fail however far it flows, stretched metal does. Kept per
    # Gauss point, so only selective-reduced materials take it (solver/erosion.py)
    erosion_cockcroft_latham: float | None = None
    pressure_cutoff: float | None = None          # most tensile pressure allowed [Pa] (< 0); None: none
    specific_heat: float = 0.0           # c_p [J/(kg·K)], for adiabatic heating
    taylor_quinney: float = 0.9          # fraction of plastic work turned into heat
    initial_temperature: float = 293.0   # [K]
    # wave speed of the viscous hourglass coefficient (solver/kernels/element_pass.py):
    # "dilatational" sqrt((K + 4G/3)/ρ), Flanagan–Belytschko 1981 as in LS-DYNA IHQ 1-3 and
    # Radioss Isolid 1; "shear" sqrt(4G/(3ρ)) for nearly incompressible soft solids, whose
    # hourglass modes (isochoric to first order) only the shear stiffness resists
    hourglass_wave: str = "dilatational"
    hourglass_scale: float = 1.0         # factor on the model's hourglass coefficient for this material
    # stiffness-form hourglass springs beside the viscous control (FB 1981 stiffness form; LS-DYNA
    # IHQ=4-5), as a fraction of the fully integrated element's deviatoric stiffness against an
    # isochoric hourglass mode (solver/kernels/hex8.hourglass_spring_stiffness); 0: viscous only.
    # A spring stores the mode's energy and gives it back; a viscosity only dissipates it
    hourglass_stiffness: float = 0.0
    # element formulation of this material's hexes (the one documented place; see ELEMENT_FORMULATIONS)
    element_formulation: str = "one_point"
    description: str = ""
    sources: dict[str, str] = field(default_factory=dict)

    def bulk_modulus(self) -> float:
        """Small-strain bulk modulus K0 implied by the EOS (sets the sound speed)."""
        eos = self.eos
        if isinstance(eos, LinearEOS):
            return eos.bulk_modulus
        if isinstance(eos, MieGruneisen):
            return self.density * eos.c0 ** 2
        return eos.C1

    def sound_speed(self) -> float:
        """Longitudinal (dilatational) wave speed sqrt((K + 4G/3)/ρ) [m/s]."""
        return math.sqrt((self.bulk_modulus() + 4.0 * self.shear_modulus / 3.0) / self.density)

    def with_(self, **changes) -> "Material":
        return replace(self, **changes)


# Element formulations (Material.element_formulation), the one place that says which material
# uses which element:
#   "one_point"          8-node hex, one-point integration, Flanagan-Belytschko 1981 viscous
#                        hourglass control (solver/kernels/hex8.py, element_pass.py; LS-DYNA
#                        ELFORM=1 with IHQ=1-3). The gelatin (hundreds of thousands of elements, the
#                        cost of the run) and the polymer tip; the elastic verification steel.
#   "selective_reduced"  8-node hex, deviatoric stress at the 2x2x2 Gauss points, volumetric
#                        strain rate and pressure at the centroid (Hughes 1980 B-bar, mean
#                        dilatation; LS-DYNA ELFORM=2): no hourglass modes, no hourglass control
#                        (solver/kernels/hex8_selective.py). The projectile metals: where they flow
#                        plastically the viscous control of the one-point hex dissipated 0.45-1.45x
#                        the internal work (issue #8: lead sphere, 7N6 at 1500 m/s, V-MAX core).
ELEMENT_FORMULATIONS = ("one_point", "selective_reduced")


class MaterialError(ValueError):
    """A material card that cannot be used; the message names the material and the field."""


def validate_material(mat: Material) -> None:
    """Reject non-physical constants before any time stepping."""
    def need(cond: bool, fld: str, why: str):
        if not cond:
            raise MaterialError(f"material '{mat.name}': {fld} {why}")

    def finite_positive(value, fld):
        need(value is not None and math.isfinite(value) and value > 0.0, fld,
             f"must be a finite positive number (got {value!r})")

    finite_positive(mat.density, "density")
    need(mat.hourglass_wave in ("dilatational", "shear"), "hourglass_wave",
         f"must be 'dilatational' or 'shear' (got {mat.hourglass_wave!r})")
    need(math.isfinite(mat.hourglass_scale) and 0.0 <= mat.hourglass_scale <= 10.0, "hourglass_scale",
         f"must be in [0, 10] (got {mat.hourglass_scale!r})")
    need(math.isfinite(mat.hourglass_stiffness) and 0.0 <= mat.hourglass_stiffness <= 1.0, "hourglass_stiffness",
         f"must be in [0, 1] (got {mat.hourglass_stiffness!r})")
    need(mat.hourglass_stiffness == 0.0 or mat.element_formulation == "one_point", "hourglass_stiffness",
         "acts on the one-point element only (the selective-reduced hex has no hourglass modes); set it to 0")
    need(mat.erosion_distortion is None or 0.0 < mat.erosion_distortion < 1.0, "erosion_distortion",
         f"must be None or in (0, 1) (got {mat.erosion_distortion!r})")
    need(mat.erosion_distortion is None or mat.element_formulation == "one_point", "erosion_distortion",
         "is applied by the one-point element only (solver/kernels/element_pass.py); set it to None")
    need(mat.erosion_volume_ratio is None or 0.0 < mat.erosion_volume_ratio < 1.0, "erosion_volume_ratio",
         f"must be None or in (0, 1) (got {mat.erosion_volume_ratio!r})")
    need(mat.erosion_volume_ratio is None or mat.element_formulation == "one_point", "erosion_volume_ratio",
         "is applied by the one-point element only (solver/kernels/element_pass.py); set it to None")
    need(mat.element_formulation in ELEMENT_FORMULATIONS, "element_formulation",
         f"must be one of {ELEMENT_FORMULATIONS} (got {mat.element_formulation!r})")
    need(math.isfinite(mat.shear_modulus) and mat.shear_modulus >= 0.0, "shear_modulus",
         f"must be finite and >= 0 (got {mat.shear_modulus!r})")
    eos = mat.eos
    if isinstance(eos, LinearEOS):
        finite_positive(eos.bulk_modulus, "eos.bulk_modulus")
    elif isinstance(eos, MieGruneisen):
        finite_positive(eos.c0, "eos.c0")
        need(math.isfinite(eos.s) and eos.s >= 0.0, "eos.s", f"must be >= 0 (got {eos.s!r})")
        need(math.isfinite(eos.gamma0), "eos.gamma0", "must be finite")
        need(math.isfinite(eos.a), "eos.a", "must be finite")
    elif isinstance(eos, PolynomialEOS):
        for k in ("C0", "C1", "C2", "C3", "C4", "C5", "C6"):
            need(math.isfinite(getattr(eos, k)), f"eos.{k}", "must be finite")
        finite_positive(eos.C1, "eos.C1 (the bulk modulus term)")
    else:
        raise MaterialError(f"material '{mat.name}': eos is missing or of unknown type {type(eos).__name__}")
    st = mat.strength
    if isinstance(st, J2LinearHardening):
        finite_positive(st.yield_stress, "strength.yield_stress")
        need(math.isfinite(st.hardening_modulus) and st.hardening_modulus >= 0.0,
             "strength.hardening_modulus", "must be >= 0")
    elif isinstance(st, JohnsonCook):
        finite_positive(st.A, "strength.A")
        for k in ("B", "n", "C", "m"):
            need(math.isfinite(getattr(st, k)) and getattr(st, k) >= 0.0, f"strength.{k}", "must be >= 0")
        finite_positive(st.reference_strain_rate, "strength.reference_strain_rate")
        need(st.melt_temperature > st.room_temperature, "strength.melt_temperature",
             "must exceed room_temperature")
    elif not isinstance(st, Elastic):
        raise MaterialError(f"material '{mat.name}': unknown strength model {type(st).__name__}")
    if mat.erosion_plastic_strain is not None:
        finite_positive(mat.erosion_plastic_strain, "erosion_plastic_strain")
    if mat.erosion_cockcroft_latham is not None:
        finite_positive(mat.erosion_cockcroft_latham, "erosion_cockcroft_latham")
        need(mat.element_formulation == "selective_reduced", "erosion_cockcroft_latham",
             "is kept per Gauss point and needs element_formulation 'selective_reduced'")
    if mat.pressure_cutoff is not None:
        need(math.isfinite(mat.pressure_cutoff) and mat.pressure_cutoff <= 0.0, "pressure_cutoff",
             "is the most tensile pressure allowed and must be <= 0 (LS-DYNA PC is negative)")
    if isinstance(st, JohnsonCook) and st.m > 0 and mat.taylor_quinney > 0:
        finite_positive(mat.specific_heat, "specific_heat (needed for adiabatic heating)")


# ------------------------------------------------------------------------------------------
# The library
# ------------------------------------------------------------------------------------------
GELATIN_10PCT_4C_CARD = Material(
    name="gelatin-10pct-4C-card",
    description="10 % (Fackler) ballistic gelatin, 250 Bloom, 4 °C: the published Zochowski 2019 card",
    density=1030.0,                       # [C] Zochowski 2019 card (§1a)
    shear_modulus=0.85e6,                 # [C] Zochowski 2019, MAT_010 G (§1c)
    strength=J2LinearHardening(
        yield_stress=0.22e6,              # [C] Zochowski 2019, SIGY (§1c)
        hardening_modulus=0.001e6,        # [C] Zochowski 2019, EH (§1c)
    ),
    # [D] c0 = sqrt(C1/ρ0) = 1520 m/s and s = 2.0 reproduce the Zochowski polynomial card exactly
    # (C2 = C1(2s−1), C3 = C1(s−1)(3s−1)); the card has no energy term, hence γ0 = 0 (§1b).
    eos=MieGruneisen(c0=1520.0, s=2.0, gamma0=0.0, a=0.0),
    erosion_plastic_strain=0.9,           # [C] Zochowski FS = 0.9; the seed paper's ε_c = 0.9
    # [A] not in the card: a cell flattened or sheared to a quarter of its time-step length before it
    # reaches FS fails too (time-step erosion, Material.erosion_distortion): 7N6 preview 9 639 -> 5 720
    # steps, BB preview unchanged (never fires), see the README "What accuracy costs"
    erosion_distortion=0.25,
    # [A] not in the card: a cell crushed below 0.6 of its volume fails at once. The Us-Up law
    # (c0 1520 m/s, s 2) is singular at V/V0 = 1 - 1/s = 0.5; on its Hugoniot a rigid 1500 m/s
    # impact (particle speed 1500 m/s) compresses the gel to V/V0 = 1 - up/Us = 0.67, so no shot
    # this tool accepts reaches 0.6 in a shock: only a cell crushed by the mesh's kinematics does.
    # Hard case oblique_45 (full block): a graded cell by the nose went from 0.74 to 0.54 in 8 steps
    # of its erosion ramp, its pressure from 2.6 to 196 GPa and the time step from 139 to 7.6 ns
    erosion_volume_ratio=0.6,
    # [C] Zochowski PC = 0.014 MPa, a tensile cutoff: LS-DYNA expects it negative (§1c note).
    pressure_cutoff=-0.014e6,
    specific_heat=0.0, taylor_quinney=0.0,   # no thermal model for gelatin (isothermal)
    initial_temperature=CELSIUS_0 + 4.0,  # [V] FBI protocol conditioning 4 °C (§1a)
    # [A] G/K = 3.6e-4: hourglass viscosity on the shear wave speed (32 m/s, not 1520 m/s), see
    # Material.hourglass_wave; with the bulk speed the hourglass work was 2-5x the gel's internal
    # energy and stopped the calibration BB at half its depth (notes on issue #3)
    hourglass_wave="shear",
    # [A] a twentieth of the default viscous coefficient plus stiffness-form springs at a tenth of
    # the element's own shear stiffness against an isochoric mode (Material.hourglass_stiffness).
    # The viscosity alone (0.3, sessions 3-5) let hourglass displacement pile up over a long run
    # (2 ms BB: mean hourglass displacement of the live gel cells 0.24 of their size, 0.44 at 0.1)
    # and dissipated 0.14-0.20 of the internal work on the small hard cases; with the springs the
    # modes stay at 0.17 of the size and the hourglass work is 0.03-0.07 (issue #8 notes)
    hourglass_scale=0.05,
    hourglass_stiffness=0.1,
    sources={"card": "Zochowski 2019, 12th Eur. LS-DYNA Conf. (MaterialMap)",
             "eos": "derived from the polynomial card (physics_reference §1b)"},
)

# The default gelatin: the card above with its shear modulus and flow stress calibrated on the FBI
# BB shot (issue #3: "if the published gelatin constants miss it, calibrate the gelatin model on
# this shot"). With the card's 0.22 MPa the 4.5 mm BB at 179.8 m/s goes past the 85 ± 10 mm of the
# protocol: the quasi-static card misses the gel's rate-hardened response at 10^3-10^4 /s, which
# sets the Poncelet strength term that stops a slow BB (R ≈ 1.95 MPa, physics_reference §1d).
# History: sessions 3-15 raised only the yield, to 0.5 MPa (84.6-88.9 mm at the old `standard`,
# d/5 cells within 3 d), but that mesh was not converged (the same gel went 117.7 mm at d/8 and
# 123.9 mm at d/12 within 1 d): the fit held the coarse mesh's extra drag. Re-fitted in session 16
# on the resolved `standard` (d/8 within 1 d, solver/presets.py): with the card's G the flow
# stress alone moved the depth by only ~-25 mm per e-fold and failed the hourglass gate (HG /
# internal work 0.10) before reaching the FBI band (1.9 MPa: 87.0 mm, 0.187); G raised 3x with
# 0.8 MPa gives 84.7 mm (HG 0.060) at standard and 86.8 mm at fine (d/12); as landed in session 17
# (far field kept fine within 5 d, level-0 subcycling zone 6 radii) 84.5 mm and 87.2 mm; with a failing
# cell's step over sqrt(its stress factor) (session 21, solver/erosion.py) 86.2 mm at standard, and 86.7 mm
# since a subcycled cycle's step became the fraction of the stable one that costs least (session 28,
# solver/cycle_step.py), not re-fitted. A stiffer
# gel at ballistic rates goes the way Cronin 2011 reports (strength and stiffness rise with strain
# rate, physics_reference §1c), but the factor 3 is fitted, not measured: the paper's moduli were not
# retrieved. Measured values:
# README "The gelatin model and its calibration"; the check at 150 / 210 m/s is `bb-velocity-trend`.
GELATIN_10PCT_4C = GELATIN_10PCT_4C_CARD.with_(
    name="gelatin-10pct-4C",
    description="10 % ballistic gelatin at 4 °C: Zochowski 2019 card, shear modulus and flow stress calibrated "
                "on the FBI BB shot",
    shear_modulus=2.55e6,                 # [D] calibrated: 3 x the card's 0.85 MPa (fitted, see above)
    strength=J2LinearHardening(
        yield_stress=0.8e6,               # [D] calibrated: BB 179.8 m/s -> 84.5 mm (standard preset;
                                          # 86.7 mm since session 28, not re-fitted)
        hardening_modulus=0.001e6,        # [C] Zochowski 2019, EH (§1c)
    ),
    sources={"card": "Zochowski 2019, 12th Eur. LS-DYNA Conf. (MaterialMap)",
             "eos": "derived from the polynomial card (physics_reference §1b)",
             "shear_modulus": "calibrated on the FBI 4.5 mm BB shot (solver/verify/validation.py bb-calibration)",
             "yield": "calibrated on the FBI 4.5 mm BB shot (solver/verify/validation.py bb-calibration)"},
)

GELATIN_10PCT_4C_POLYNOMIAL = GELATIN_10PCT_4C.with_(
    name="gelatin-10pct-4C-polynomial",
    description="10 % gelatin with the linear-polynomial EOS exactly as in the Zochowski 2019 card",
    eos=PolynomialEOS(C0=0.0, C1=2380e6, C2=7140e6, C3=11900e6),  # [C] Zochowski 2019 (§1b)
)

STEEL_1006 = Material(
    name="steel-1006",
    description="AISI 1006 mild steel (7N6 core and jacket); Johnson–Cook 1983 set",
    density=7896.0,                      # [C] Büyük 2019 card (§2d)
    shear_modulus=81.8e9,                # [C] Büyük 2019 (§2e)
    strength=JohnsonCook(A=350e6, B=275e6, n=0.36, C=0.022, m=1.00,     # [V/C] JC 1983 (§2a)
                         reference_strain_rate=1.0, room_temperature=293.0,
                         melt_temperature=1811.0),
    eos=MieGruneisen(c0=4569.0, s=1.49, gamma0=2.17),   # [C] Büyük 2019 card (§2d)
    specific_heat=462.0,                 # [C] Büyük 2019 (§2e)
    element_formulation="selective_reduced",   # [A] projectile metal: fully integrated S/R hex (issue #8)
    sources={"strength": "Johnson & Cook 1983", "eos": "Büyük, Balaban, Penekli 2019"},
)

LEAD = Material(
    name="lead",
    description="Lead core/filler; Zochowski 2019 JC strength (the softer of the two published sets)",
    density=11340.0,                     # [V] Steinberg handbook value via Uintah (§2b)
    shear_modulus=18.4e9 / (2.0 * 1.42),  # [D] G = E/(2(1+ν)), E 18.4 GPa, ν 0.42 [C] Zochowski (§2e)
    strength=JohnsonCook(A=24e6, B=40e6, n=1.0, C=0.01, m=1.0,          # [C] Zochowski 2019 (§2b)
                         reference_strain_rate=1.0, room_temperature=293.0,
                         melt_temperature=760.0),                     # [C] Flores-Johnson 2011
    eos=MieGruneisen(c0=2010.0, s=1.54, gamma0=2.84, a=0.54),          # [C] Radioss "Plumbum" (§2d)
    specific_heat=124.0,                 # [C] Flores-Johnson 2011 (§2b)
    # [C] Zochowski 2019 MAT_107 failure "D1 = 3" (§2b): the expanding V-MAX core sheds lead
    # instead of crushing single elements until the time step collapses
    erosion_plastic_strain=3.0,
    element_formulation="selective_reduced",   # [A] projectile metal: fully integrated S/R hex (issue #8)
    sources={"strength": "Zochowski 2019", "eos": "Altair Radioss manual (MaterialMap)",
             "erosion": "Zochowski 2019 D1 = 3"},
)

# The other published lead set (§2b), with the failure criterion it was published with: a
# stronger, strain-rate sensitive lead whose stretched parts fail on Cockcroft-Latham work while
# compressed parts flow on. For custom projectiles and sensitivity studies; the library bullets use
# LEAD. Measured on the V-MAX at 918 m/s (preview, quarter model, session 9, before eroded fragments
# shed their mass; the jacket on BRASS_FLORES_JOHNSON at the same time): 59 % of the mass eroded
# against 76 % with LEAD, frontal area 3.1x against 4.4x, depth at 0.94 ms 162 vs 168 mm (still
# moving at 37 / 33 m/s).
LEAD_FLORES_JOHNSON = LEAD.with_(
    name="lead-flores-johnson",
    description="Lead; Flores-Johnson et al. 2011 JC strength with Cockcroft-Latham failure (Wc 175 MPa)",
    strength=JohnsonCook(A=24e6, B=300e6, n=1.0, C=0.1, m=1.0,          # [C] Flores-Johnson 2011 (§2b)
                         reference_strain_rate=5e-4, room_temperature=293.0,
                         melt_temperature=760.0),                     # [C] Flores-Johnson 2011 (§2b)
    # [C] Flores-Johnson 2011 (§2b). Their E = 1 GPa is implausibly low (§2b): LEAD's G and
    # Radioss EOS are kept, and LEAD's density, on which the bullets' masses were fitted
    erosion_cockcroft_latham=175e6,
    erosion_plastic_strain=None,
    sources={"strength": "Flores-Johnson, Saleh, Edwards 2011", "eos": "Altair Radioss manual (MaterialMap)",
             "erosion": "Flores-Johnson 2011 Cockcroft-Latham Wc = 175 MPa"},
)

COPPER_OFHC = Material(
    name="copper-ofhc",
    description="OFHC copper (plating, jackets); Johnson–Cook 1983 set",
    density=8960.0,                      # [V/C] Radioss copper example (§2d)
    shear_modulus=46e9,                  # [C] Uintah (§2e)
    strength=JohnsonCook(A=90e6, B=292e6, n=0.31, C=0.025, m=1.09,      # [V/C] JC 1983 (§2a)
                         reference_strain_rate=1.0, room_temperature=293.0,
                         melt_temperature=1356.0),
    eos=MieGruneisen(c0=3940.0, s=1.489, gamma0=2.02, a=0.47),         # [V/C] Steinberg/Radioss (§2d)
    specific_heat=383.0,                 # (§2e)
    element_formulation="selective_reduced",   # [A] projectile metal: fully integrated S/R hex (issue #8)
)

GILDING_METAL = Material(
    name="gilding-metal",
    description="Gilding-metal jacket; cartridge brass (CuZn30) JC 1983 as surrogate (gilding-metal "
                "constants not found, physics_reference §2c)",
    density=8520.0,                      # [C] Flores-Johnson 2011 brass jacket (§2c)
    shear_modulus=40e9,                  # [C] LSTC deck cartridge brass (§2e)
    strength=JohnsonCook(A=112e6, B=505e6, n=0.42, C=0.009, m=1.68,     # [V/C] JC 1983 brass (§2a)
                         reference_strain_rate=1.0, room_temperature=293.0,
                         melt_temperature=1189.0),
    eos=LinearEOS(bulk_modulus=146.6e9),  # [C] LSTC deck K (§2e); MG card for brass is suspect (§2d)
    specific_heat=385.0,                 # (§2e)
    # [D] no gilding-metal failure data (§2c): the OFHC-copper Johnson-Cook damage of §2f at
    # triaxiality 1/3, 0.54 + 4.89 exp(-3.03/3) = 2.32 (gilding metal is 95 % copper). Without it
    # the V-MAX jacket mouth folds until one element's time step collapses (measured: t = 59 µs)
    erosion_plastic_strain=2.3,
    element_formulation="selective_reduced",   # [A] projectile metal: fully integrated S/R hex (issue #8)
)

# The brass jacket of Flores-Johnson et al. 2011 (§2c), with its Cockcroft-Latham failure; the
# counterpart of LEAD_FLORES_JOHNSON (see there for what it changes on the V-MAX).
BRASS_FLORES_JOHNSON = GILDING_METAL.with_(
    name="brass-flores-johnson",
    description="Brass jacket; Flores-Johnson et al. 2011 JC strength with Cockcroft-Latham failure (Wc 914 MPa)",
    strength=JohnsonCook(A=206e6, B=505e6, n=0.42, C=0.01, m=1.68,      # [C] Flores-Johnson 2011 (§2c)
                         reference_strain_rate=5e-4, room_temperature=293.0,
                         melt_temperature=1189.0),                    # [C] Flores-Johnson 2011 (§2c)
    erosion_cockcroft_latham=914e6,      # [C] Flores-Johnson 2011 (§2c)
    erosion_plastic_strain=None,
)

POLYMER_TIP = Material(
    name="polymer-tip",
    description="Acetal (POM) tip of expanding bullets; datasheet values, V-MAX tip polymer not stated",
    density=1420.0,                      # [C] POM datasheet 1.41–1.43 g/cm³ (§2g)
    # [A] E = 3.0 GPa (flexural modulus, §2g) with ν = 0.35 assumed: G = E/(2(1+ν)), K = E/(3(1−2ν)).
    shear_modulus=3.0e9 / 2.7,
    strength=J2LinearHardening(yield_stress=70e6, hardening_modulus=0.1e9),  # [C] tensile 70 MPa; H [A]
    eos=LinearEOS(bulk_modulus=3.0e9 / 0.9),
    erosion_plastic_strain=0.4,          # [A] elongation at break 30–40 % (§2g)
)

STEEL_42CRMO4 = Material(
    name="steel-42CrMo4",
    description="42CrMo4 steel of the DynELA/Abaqus Taylor-bar benchmark",
    density=7830.0,                      # [V] DynELA v4 docs (§5b)
    shear_modulus=206.9e9 / (2.0 * 1.3),  # [D] E 206.9 GPa, ν 0.3 [V] DynELA (§5b)
    strength=JohnsonCook(A=806e6, B=614e6, n=0.168, C=0.0089, m=1.1,   # [V] DynELA (§5b)
                         reference_strain_rate=1.0, room_temperature=CELSIUS_0 + 20.0,
                         melt_temperature=CELSIUS_0 + 1540.0),
    eos=LinearEOS(bulk_modulus=206.9e9 / (3.0 * (1.0 - 2.0 * 0.3))),   # [D] K = E/(3(1−2ν))
    specific_heat=460.0, taylor_quinney=0.9,                          # [V] DynELA (§5b)
    element_formulation="selective_reduced",   # [A] projectile metal: fully integrated S/R hex (issue #8)
    initial_temperature=CELSIUS_0 + 20.0,
)

STEEL_ELASTIC = Material(
    name="steel-elastic",
    description="Linear-elastic steel for wave-speed verification (E 210 GPa, ν 0.3, ρ 7850)",
    density=7850.0,                      # solver_anchors §5.4
    shear_modulus=210e9 / 2.6,
    strength=Elastic(),
    eos=LinearEOS(bulk_modulus=210e9 / 1.2),
)

STEEL_BB = STEEL_1006.with_(
    name="steel-bb",
    description="Carbon-steel BB of the FBI gelatin calibration (ρ 7850 as in the protocol check)",
    density=7850.0,                      # [D] physics_reference §1d BB mass derivation uses 7850
)

LIBRARY: dict[str, Material] = {m.name: m for m in (
    GELATIN_10PCT_4C, GELATIN_10PCT_4C_CARD, GELATIN_10PCT_4C_POLYNOMIAL, STEEL_1006, LEAD, LEAD_FLORES_JOHNSON,
    COPPER_OFHC, GILDING_METAL, BRASS_FLORES_JOHNSON, POLYMER_TIP, STEEL_42CRMO4, STEEL_ELASTIC, STEEL_BB)}

GELATIN_PRESETS = {"10pct-4C": GELATIN_10PCT_4C, "10pct-4C-card": GELATIN_10PCT_4C_CARD,
                   "10pct-4C-polynomial": GELATIN_10PCT_4C_POLYNOMIAL}


def get_material(name: str) -> Material:
    try:
        return LIBRARY[name]
    except KeyError:
        raise MaterialError(f"unknown material '{name}'; known: {', '.join(sorted(LIBRARY))}") from None
