"""Packing of a Material into the flat float64 row the kernels read (one row per material).

Kept as named integer slots so the kernels and the packer can never disagree on the layout.
"""
from __future__ import annotations

import math

import numpy as np

from solver.reference.materials import (Elastic, J2LinearHardening, JohnsonCook, LinearEOS, Material,
                                        MieGruneisen, PolynomialEOS, validate_material)

# strength model ids
ELASTIC, J2_LINEAR, JOHNSON_COOK = 0, 1, 2
# EOS ids
EOS_LINEAR, EOS_MIE_GRUNEISEN, EOS_POLYNOMIAL = 0, 1, 2

# slots
RHO0 = 0
SHEAR = 1
STRENGTH = 2
YIELD = 3          # J2: sigma_y0;  JC: A
HARDENING = 4      # J2: H;         JC: B
JC_N = 5
JC_C = 6
JC_RATE0 = 7
JC_M = 8
T_ROOM = 9
T_MELT = 10
CP = 11
TAYLOR_QUINNEY = 12
EOS = 13
EOS_P0 = 14        # linear: K | MG: c0 | poly: C0 ... C6 in EOS_P0 .. EOS_P0 + 6
EOS_P1 = 15        # MG: s
EOS_P2 = 16        # MG: gamma0
EOS_P3 = 17        # MG: a
EOS_P4 = 18
EOS_P5 = 19
EOS_P6 = 20
PRESSURE_CUTOFF = 21
EROSION_STRAIN = 22
BULK0 = 23         # small-strain bulk modulus (sound speed)
RATE_ON = 24       # 1.0: Johnson-Cook strain-rate term active
THERMAL_ON = 25    # 1.0: Johnson-Cook thermal softening active
T_INITIAL = 26
RIGID = 27         # 1.0: element belongs to a rigid body (no stress update)
HOURGLASS_SHEAR = 28   # 1.0: hourglass viscosity scaled by the shear wave speed (Material.hourglass_wave)
HOURGLASS_SCALE = 29   # factor on the model's hourglass coefficient (Material.hourglass_scale)
ELEMENT_FORMULATION = 30   # ONE_POINT or SELECTIVE_REDUCED (Material.element_formulation)
EROSION_DISTORTION = 31    # erode when the time-step length falls below this x its initial one (0: never)
HOURGLASS_STIFFNESS = 32   # stiffness-form hourglass springs, x the element's isochoric stiffness (0: none)
EROSION_VOLUME = 33        # erode at once when the volume falls below this x the initial one (0: never)
EROSION_CL_WORK = 34       # Cockcroft-Latham critical work [Pa] (Material.erosion_cockcroft_latham; 0: never)
NPARAM = 35

# element formulations (solver/kernels/element_pass.py, solver/kernels/hex8_selective.py)
ONE_POINT = 0.0            # one-point hex, Flanagan-Belytschko viscous hourglass control
SELECTIVE_REDUCED = 1.0    # 2x2x2 deviatoric + centroid volumetric (Hughes 1980), no hourglass modes

NO_CUTOFF = -1e300
NEVER = 1e300


def pack_material(mat: Material, *, strain_rate: bool = True, thermal_softening: bool = True) -> np.ndarray:
    """Material -> parameter row; raises MaterialError naming the field if the card is unusable."""
    validate_material(mat)
    row = np.zeros(NPARAM)
    row[RHO0] = mat.density
    row[SHEAR] = mat.shear_modulus
    st = mat.strength
    if isinstance(st, Elastic):
        row[STRENGTH] = ELASTIC
    elif isinstance(st, J2LinearHardening):
        row[STRENGTH] = J2_LINEAR
        row[YIELD] = st.yield_stress
        row[HARDENING] = st.hardening_modulus
    elif isinstance(st, JohnsonCook):
        row[STRENGTH] = JOHNSON_COOK
        row[YIELD] = st.A
        row[HARDENING] = st.B
        row[JC_N] = st.n
        row[JC_C] = st.C
        row[JC_RATE0] = st.reference_strain_rate
        row[JC_M] = st.m
        row[T_ROOM] = st.room_temperature
        row[T_MELT] = st.melt_temperature
        row[RATE_ON] = 1.0 if strain_rate else 0.0
        row[THERMAL_ON] = 1.0 if thermal_softening and st.m > 0.0 else 0.0
    row[HOURGLASS_SHEAR] = 1.0 if mat.hourglass_wave == "shear" else 0.0
    row[HOURGLASS_SCALE] = mat.hourglass_scale
    row[HOURGLASS_STIFFNESS] = mat.hourglass_stiffness
    row[ELEMENT_FORMULATION] = SELECTIVE_REDUCED if mat.element_formulation == "selective_reduced" else ONE_POINT
    row[CP] = mat.specific_heat
    row[TAYLOR_QUINNEY] = mat.taylor_quinney if mat.specific_heat > 0 else 0.0
    eos = mat.eos
    if isinstance(eos, LinearEOS):
        row[EOS] = EOS_LINEAR
        row[EOS_P0] = eos.bulk_modulus
    elif isinstance(eos, MieGruneisen):
        row[EOS] = EOS_MIE_GRUNEISEN
        row[EOS_P0:EOS_P0 + 4] = (eos.c0, eos.s, eos.gamma0, eos.a)
    elif isinstance(eos, PolynomialEOS):
        row[EOS] = EOS_POLYNOMIAL
        row[EOS_P0:EOS_P0 + 7] = (eos.C0, eos.C1, eos.C2, eos.C3, eos.C4, eos.C5, eos.C6)
    row[PRESSURE_CUTOFF] = NO_CUTOFF if mat.pressure_cutoff is None else mat.pressure_cutoff
    row[EROSION_STRAIN] = NEVER if mat.erosion_plastic_strain is None else mat.erosion_plastic_strain
    row[EROSION_DISTORTION] = 0.0 if mat.erosion_distortion is None else mat.erosion_distortion
    row[EROSION_VOLUME] = 0.0 if mat.erosion_volume_ratio is None else mat.erosion_volume_ratio
    row[EROSION_CL_WORK] = 0.0 if mat.erosion_cockcroft_latham is None else mat.erosion_cockcroft_latham
    row[BULK0] = mat.bulk_modulus()
    row[T_INITIAL] = mat.initial_temperature
    assert math.isfinite(row[BULK0]) and row[BULK0] > 0
    return row
