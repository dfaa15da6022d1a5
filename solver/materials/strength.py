"""Deviatoric strength: elastic, J2 with linear hardening, Johnson-Cook; radial return.

All functions work on the von Mises equivalent of the trial deviatoric stress and return the
factor that scales the trial deviator back onto the yield surface (Wilkins 1964 radial return;
Simo & Hughes 1998, Box 3.2), so the kernel needs no tensors here.
"""
import numpy as np
import numba

from solver.kernels.hex8 import FASTMATH
from solver.materials import params as P


@numba.njit(inline="always", fastmath=FASTMATH, cache=True)
def johnson_cook_factors(mp, mi, strain_rate, temperature):
    """(1 + C ln(rate/rate0)) * (1 - T*^m): the rate and thermal multipliers of Johnson-Cook.
    The rate term is clipped at the reference rate (no softening below it); at or above the
    melt temperature the strength vanishes."""
    rate_factor = 1.0
    if mp[mi, P.RATE_ON] > 0.0:
        ratio = strain_rate / mp[mi, P.JC_RATE0]
        if ratio > 1.0:
            rate_factor = 1.0 + mp[mi, P.JC_C] * np.log(ratio)
    thermal_factor = 1.0
    if mp[mi, P.THERMAL_ON] > 0.0:
        t_star = (temperature - mp[mi, P.T_ROOM]) / (mp[mi, P.T_MELT] - mp[mi, P.T_ROOM])
        if t_star >= 1.0:
            thermal_factor = 0.0
        elif t_star > 0.0:
            thermal_factor = 1.0 - t_star ** mp[mi, P.JC_M]
    return rate_factor * thermal_factor


@numba.njit(inline="always", fastmath=FASTMATH, cache=True)
def johnson_cook_hardening(mp, mi, plastic_strain):
    """A + B eps_p^n"""
    if plastic_strain <= 0.0:
        return mp[mi, P.YIELD]
    return mp[mi, P.YIELD] + mp[mi, P.HARDENING] * plastic_strain ** mp[mi, P.JC_N]


@numba.njit(inline="always", fastmath=FASTMATH, cache=True)
def radial_return(mp, mi, seq_trial, plastic_strain, strain_rate_squared, temperature):
    """Return (scale, d_plastic_strain, flow_stress) for the trial von Mises stress seq_trial.

    Consistency f(dl) = seq_trial - 3 G dl - sigma_y(eps_p + dl) = 0. Linear hardening has the
    closed form dl = (seq - sigma_y)/(3G + H). Johnson-Cook is solved by johnson_cook_return,
    a separate (not inlined) function: its Newton loop would otherwise sit in the element loop
    and cost every material registers and code size. strain_rate_squared = (2/3) D':D' (the
    square root is only taken for Johnson-Cook).
    """
    model = mp[mi, P.STRENGTH]
    if model == P.J2_LINEAR:
        sy = mp[mi, P.YIELD] + mp[mi, P.HARDENING] * plastic_strain
        if seq_trial <= sy:
            return 1.0, 0.0, sy
        dl = (seq_trial - sy) / (3.0 * mp[mi, P.SHEAR] + mp[mi, P.HARDENING])
        return 1.0 - 3.0 * mp[mi, P.SHEAR] * dl / seq_trial, dl, sy + mp[mi, P.HARDENING] * dl
    if model == P.JOHNSON_COOK:
        return johnson_cook_return(mp, mi, seq_trial, plastic_strain, np.sqrt(strain_rate_squared), temperature)
    return 1.0, 0.0, 1e300   # elastic


@numba.njit(fastmath=FASTMATH, cache=True)
def johnson_cook_return(mp, mi, seq_trial, plastic_strain, strain_rate, temperature):
    """Radial return for Johnson-Cook: f is convex and decreasing in dl, so safeguarded Newton
    inside [0, (seq - sigma_y(eps_p))/3G] converges; the bracket protects the first plastic step
    where d sigma_y/d eps_p = inf for n < 1. Rate and temperature are held at their values at
    the start of the step (explicit in time)."""
    G = mp[mi, P.SHEAR]
    factor = johnson_cook_factors(mp, mi, strain_rate, temperature)
    sy = johnson_cook_hardening(mp, mi, plastic_strain) * factor
    if seq_trial <= sy:
        return 1.0, 0.0, sy
    if factor <= 0.0:      # molten: no deviatoric stress
        return 0.0, seq_trial / (3.0 * G), 0.0
    lo = 0.0
    hi = (seq_trial - sy) / (3.0 * G)
    dl = 0.5 * hi
    B = mp[mi, P.HARDENING]; n = mp[mi, P.JC_N]
    tol = 1e-13 * seq_trial / (3.0 * G)
    for _ in range(60):
        ep = plastic_strain + dl
        sy_dl = johnson_cook_hardening(mp, mi, ep) * factor
        f = seq_trial - 3.0 * G * dl - sy_dl
        if f > 0.0:
            lo = dl
        else:
            hi = dl
        dsy = B * n * ep ** (n - 1.0) * factor if ep > 0.0 else 1e300
        step = f / (3.0 * G + dsy)
        new = dl + step
        if new <= lo or new >= hi:
            new = 0.5 * (lo + hi)
        if abs(new - dl) <= tol:
            dl = new
            break
        dl = new
    flow = johnson_cook_hardening(mp, mi, plastic_strain + dl) * factor
    return 1.0 - 3.0 * G * dl / seq_trial, dl, flow
