"""Equations of state: pressure from compression mu = V0/V - 1 and internal energy E per unit
initial volume, with the energy equation solved implicitly for the new pressure.

Energy update over a step (trapezoidal pressure work, Wilkins 1964):
    E_new = E_star - 1/2 p_new dV/V0, with E_star = E_old - 1/2 p_old dV/V0 + other work,
and every EOS here is affine in E, p = P(mu) + Gamma(mu) E, so
    p_new = (P(mu) + Gamma E_star) / (1 + 1/2 Gamma dV/V0).
"""
import numba

from solver.kernels.hex8 import FASTMATH
from solver.materials import params as P


@numba.njit(inline="always", fastmath=FASTMATH, cache=True)
def cold_pressure(mp, mi, mu):
    """(P(mu), Gamma(mu), dP/dmu) of the material's EOS (P and Gamma as in p = P + Gamma E)."""
    kind = mp[mi, P.EOS]
    if kind == P.EOS_MIE_GRUNEISEN:
        # LS-DYNA *EOS_GRUNEISEN; rho0 c0^2 mu [1 + (1 - g0/2) mu - a/2 mu^2] / [1 - (s-1) mu]^2
        c0 = mp[mi, P.EOS_P0]; s = mp[mi, P.EOS_P1]; g0 = mp[mi, P.EOS_P2]; a = mp[mi, P.EOS_P3]
        A = mp[mi, P.RHO0] * c0 * c0
        gamma = g0 + a * mu
        if mu > 0.0:
            N = 1.0 + (1.0 - 0.5 * g0) * mu - 0.5 * a * mu * mu
            dN = (1.0 - 0.5 * g0) - a * mu
            Dn = 1.0 - (s - 1.0) * mu
            if Dn < 0.05:           # beyond the Hugoniot's singularity: hold the last slope
                Dn = 0.05
            p = A * mu * N / (Dn * Dn)
            dp = A * ((N + mu * dN) * Dn + 2.0 * (s - 1.0) * mu * N) / (Dn * Dn * Dn)
            return p, gamma, dp
        return A * mu, gamma, A
    if kind == P.EOS_POLYNOMIAL:
        C0 = mp[mi, P.EOS_P0]; C1 = mp[mi, P.EOS_P1]; C2 = mp[mi, P.EOS_P2]; C3 = mp[mi, P.EOS_P3]
        C4 = mp[mi, P.EOS_P4]; C5 = mp[mi, P.EOS_P5]; C6 = mp[mi, P.EOS_P6]
        if mu < 0.0:               # LS-DYNA: C2 and C6 are zero in expansion
            C2 = 0.0; C6 = 0.0
        p = C0 + mu * (C1 + mu * (C2 + mu * C3))
        dp = C1 + mu * (2.0 * C2 + 3.0 * C3 * mu)
        return p, C4 + mu * (C5 + C6 * mu), dp
    K = mp[mi, P.EOS_P0]
    return K * mu, 0.0, K


@numba.njit(inline="always", fastmath=FASTMATH, cache=True)
def update_pressure(p_cold, gamma, cutoff, energy_star, work_dvol):
    """Solve the energy-coupled EOS for (p_new, E_new) and apply the tensile cutoff.

    work_dvol is dV/V0 times the fraction of the stress that does work (1 for a live element,
    the erosion ramp factor while it fails), so the energy stays consistent with the forces."""
    p = (p_cold + gamma * energy_star) / (1.0 + 0.5 * gamma * work_dvol)
    if p < cutoff:
        p = cutoff
    return p, energy_star - 0.5 * p * work_dvol
