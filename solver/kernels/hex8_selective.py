"""Fully integrated, selective-reduced 8-node hexahedron for the deforming metals.

Why: the one-point hex with Flanagan-Belytschko viscous hourglass control (hex8.py) has four
hourglass modes per direction that its single integration point cannot see. In a metal
projectile that flows plastically (a lead sphere flattening, a 7N6 core and lead at 1500 m/s,
a V-MAX core mushrooming) the modes are driven hard and the viscous control dissipated 0.45-1.45
times the internal work (issue #8). Integrating the deviatoric stress at the 2x2x2 Gauss points
leaves no zero-energy mode, so these elements need no hourglass control at all: their hourglass
energy is zero by construction. Integrating the volumetric part the same way would lock (plastic
flow is isochoric), so the volumetric strain rate and the pressure stay one-point at the
centroid: the selective-reduced / B-bar element of Hughes 1980 ("Generalization of selective
integration procedures to anisotropic and nonlinear media", IJNME 15), in its mean-dilatation
form (Nagtegaal, Parks & Rice 1974), LS-DYNA ELFORM=2 ("fully integrated S/R solid"), Radioss
Isolid=14 with Icpre=1.

Per Gauss point g (weight 1, xi = +-1/sqrt(3)) with J_g = dx/dxi and dN_a/dx at g:
    L_g        = sum_a v_a (x) grad N_a(g)                           (current configuration)
    Lbar_g     = L_g + 1/3 (tr Lbar - tr L_g) I                      (Hughes 1980 eq. 33: B-bar)
    tr Lbar    = (1/V) sum_a v_a . b_a = dV/dt / V                   (b_a = dV/dx_a, FB 1981)
    s_g        : Hughes-Winget midpoint update of the one-point element (element_pass.py), with
                 Lbar_g in place of L, then radial return with the point's own plastic strain and
                 temperature (Johnson-Cook rate from the point's deviatoric rate)
    f_a        = -sum_g det J_g s_g grad N_a(g) + (p + q) b_a
The 2x2x2 rule integrates det J and det J grad N_a of a trilinear hex exactly (each is at most
quadratic in every natural coordinate), so sum_g det J_g = V and sum_g det J_g grad N_a(g) = b_a:
the pressure term above is the exact mean-dilatation force, and the deviatoric stress power
sum_a f_a . v_a = -sum_g det J_g s_g : L_g (s_g is traceless, so the B-bar trace change does not
enter) matches the work booked from the same s_g.

State per point (deviatoric stress, plastic strain, temperature) lives in flat arrays indexed by
the element's slot (Model.integration_point_slot); the element's own dev_stress, plastic_strain
and temperature hold the volume averages over its points (output, erosion, analysis read those).
The EOS, energy, bulk viscosity, time step and erosion are the one-point element's, on the
centroid quantities, so a metal does the same things as before minus the hourglass dissipation.
"""
import math

import numpy as np
import numba

from solver.erosion import ALIVE, FIRST_RAMP, cockcroft_latham_increment, failing_element_time_step, next_alive_factor
from solver.kernels.hex8 import FASTMATH, characteristic_length, volume_gradients
from solver.kernels.scratch import stack_array_3x8
from solver.materials import params as P
from solver.materials.eos import cold_pressure, update_pressure
from solver.materials.strength import radial_return

N_POINTS = 8
# natural coordinates of the nodes (VTK_HEXAHEDRON order, hex8.py); Gauss point g sits at
# NODE_SIGNS[:, g] / sqrt(3), i.e. in the corner region of node g
NODE_SIGNS = np.array([[-1, 1, 1, -1, -1, 1, 1, -1],
                       [-1, -1, 1, 1, -1, -1, 1, 1],
                       [-1, -1, -1, -1, 1, 1, 1, 1]], dtype=np.float64)


def _gauss_shape_derivatives() -> np.ndarray:
    """dN_a/dxi_j at the 2x2x2 Gauss points: [g, j, a], N_a = 1/8 (1 + xi xi_a)(1 + eta eta_a)(1 + zeta zeta_a)."""
    d = np.zeros((N_POINTS, 3, 8))
    r = 1.0 / math.sqrt(3.0)
    for g in range(N_POINTS):
        xi, eta, zeta = NODE_SIGNS[:, g] * r
        for a in range(8):
            xa, ea, za = NODE_SIGNS[:, a]
            d[g, 0, a] = 0.125 * xa * (1.0 + ea * eta) * (1.0 + za * zeta)
            d[g, 1, a] = 0.125 * ea * (1.0 + xa * xi) * (1.0 + za * zeta)
            d[g, 2, a] = 0.125 * za * (1.0 + xa * xi) * (1.0 + ea * eta)
    return d


GAUSS_SHAPE_DERIVATIVES = _gauss_shape_derivatives()


@numba.njit(fastmath=FASTMATH, cache=True)
def gauss_point_gradients(xe, g, grad):
    """grad[k, a] = dN_a/dx_k at Gauss point g of the element with node coordinates xe; returns det J."""
    d = GAUSS_SHAPE_DERIVATIVES
    J00 = 0.0; J01 = 0.0; J02 = 0.0; J10 = 0.0; J11 = 0.0; J12 = 0.0; J20 = 0.0; J21 = 0.0; J22 = 0.0
    for a in range(8):
        d0 = d[g, 0, a]; d1 = d[g, 1, a]; d2 = d[g, 2, a]
        x0 = xe[0, a]; x1 = xe[1, a]; x2 = xe[2, a]
        J00 += x0 * d0; J01 += x0 * d1; J02 += x0 * d2
        J10 += x1 * d0; J11 += x1 * d1; J12 += x1 * d2
        J20 += x2 * d0; J21 += x2 * d1; J22 += x2 * d2
    C00 = J11 * J22 - J12 * J21; C01 = J02 * J21 - J01 * J22; C02 = J01 * J12 - J02 * J11
    C10 = J12 * J20 - J10 * J22; C11 = J00 * J22 - J02 * J20; C12 = J02 * J10 - J00 * J12
    C20 = J10 * J21 - J11 * J20; C21 = J01 * J20 - J00 * J21; C22 = J00 * J11 - J01 * J10
    det = J00 * C00 + J01 * C10 + J02 * C20
    inv = 1.0 / det
    # dN/dx_k = sum_j dN/dxi_j (J^-1)_jk, J^-1 = C / det
    for a in range(8):
        d0 = d[g, 0, a]; d1 = d[g, 1, a]; d2 = d[g, 2, a]
        grad[0, a] = (d0 * C00 + d1 * C10 + d2 * C20) * inv
        grad[1, a] = (d0 * C01 + d1 * C11 + d2 * C21) * inv
        grad[2, a] = (d0 * C02 + d1 * C12 + d2 * C22) * inv
    return det


@numba.njit(fastmath=FASTMATH, cache=True)
def selective_reduced_element(e, slot, xe, ve, b, volume, mi, mp, vol0, vol, dev_stress, pressure,
                              plastic_strain, energy, temperature, bulk_visc_energy, bulk_visc_previous,
                              element_forces, ip_dev_stress, ip_plastic_strain, ip_temperature, ip_damage,
                              factor, dt_old, q_quadratic, q_linear):
    """One cycle of a selective-reduced element e (its points at ip_*[slot]); xe, ve, b and the
    volume come from the caller (element_pass), which has checked that the volume is positive.

    Writes the element's state and element_forces[e]; returns (new stress factor, dt_e). A
    factor of 0 means the element died in this pass (its forces are then zeroed here).

    Erosion. As the one-point element: the soft ramp-down of solver/erosion.py once the mean
    plastic strain reaches the erosion strain; the same ramp-down once the mean Cockcroft-Latham
    damage of the points reaches 1 (each point's damage grows with its plastic step times its
    largest principal stress, taken with the element's pressure of the previous cycle: the EOS is
    updated after the points); and at once when the whole volume inverts (the
    caller's check). Besides, the ramp-down starts when a Gauss point's Jacobian is no longer
    positive: the element is folded over around that corner, which the 2x2x2 rule cannot
    integrate (the one-point element's inverted-volume test, taken at each of the eight points;
    LS-DYNA stops with "negative volume" there, or deletes the solid with ERODE=1). During the
    ramp-down (about ten cycles) a folded point takes the element's mean gradient b/V and an
    eighth of the volume, so its force and its booked work still come from one gradient.
    Measured on the small hard cases (issue #8), against the alternatives:
      * eroding at once on a folded point: 7N6 1500 m/s 74 projectile elements eroded (one-point
        element: 4), lead sphere 16 of 40 (one-point: 0); hourglass/internal work 0.007, 0.021;
      * ramp-down on a folded point (this): 75 and 15 eroded; 0.007 and 0.020; time step never
        below 84 % and 31 % of the initial one (one-point element: 54 % and 32 %);
      * keeping folded points alive on the mean gradient, no new criterion: the lead sphere ran
        (7 eroded, all on strain) but the 7N6 nose-tip jacket elements were crushed without end,
        the time step collapsed at 14 us (a stop on 5 % / 25 % of the element's own initial step
        instead cost 9x / 2x the steps and left elements with plastic strains of 140-800);
      * switching a folded element to the one-point element with viscous hourglass control for
        good: it became the soft spot the strain concentrated in (time step down 20x, energy
        balance +51 % at 15 us); to the one-point element with the Flanagan-Belytschko stiffness
        hourglass (Q += k dt q, k = 0.1 2G b.b/V) for good: 36 and 5 switched, 8 and 1 eroded, but
        hourglass/internal work 0.053 and 0.16 (lead sphere over the 0.1 gate), 7N6 twice the steps;
      * no selective-reduced element at all, the one-point element with that stiffness hourglass
        for the metals (option 2 of issue #8): 7N6 / lead sphere hourglass/internal work 0.16 /
        0.44 (k factor 0.1), 0.19 / 0.54 (0.02), 0.16 / 0.48 (0.005): no erosion, but over the gate.
    The one-point element lost fewer elements because its viscous hourglass forces (about
    0.025 rho c V^(2/3) per unit mode rate: of the order of a GPa at these rates, far above the
    metals' flow stress) held the distorting elements together, which is the dissipation the
    issue is about: without them the metals flow further (7N6 plastic strain up to 10 instead
    of 4.5 at 20 us) and more of their elements reach a criterion.
    """
    grad = stack_array_3x8()
    f_dev = stack_array_3x8()
    inv_volume = 1.0 / volume
    half_dt = 0.5 * dt_old
    relative_density = vol0[e] * inv_volume
    rho = mp[mi, P.RHO0] * relative_density
    G2dt = 2.0 * mp[mi, P.SHEAR] * dt_old
    heat_per_work = 0.0
    if mp[mi, P.TAYLOR_QUINNEY] > 0.0:
        heat_per_work = mp[mi, P.TAYLOR_QUINNEY] / (rho * mp[mi, P.CP])

    # mean dilatation rate tr Lbar = (1/V) sum_a v_a . b_a (exact dV/dt / V of the trilinear hex)
    rate_volumetric = 0.0
    for a in range(8):
        rate_volumetric += ve[0, a] * b[0, a] + ve[1, a] * b[1, a] + ve[2, a] * b[2, a]
    rate_volumetric *= inv_volume

    for a in range(8):
        f_dev[0, a] = 0.0; f_dev[1, a] = 0.0; f_dev[2, a] = 0.0
    dev_power = 0.0          # sum_g (det J_g / V) s:D trapezoidal, per unit current volume
    mean_sxx = 0.0; mean_syy = 0.0; mean_szz = 0.0; mean_sxy = 0.0; mean_syz = 0.0; mean_szx = 0.0
    mean_plastic = 0.0
    mean_temperature = 0.0
    mean_damage = 0.0
    critical_work = mp[mi, P.EROSION_CL_WORK]
    folded = False
    for g in range(N_POINTS):
        det = gauss_point_gradients(xe, g, grad)
        if not (det > 0.0):
            folded = True
            # folded around this point: the mean gradient and an eighth of the volume (docstring)
            det = 0.125 * volume
            for a in range(8):
                grad[0, a] = b[0, a] * inv_volume; grad[1, a] = b[1, a] * inv_volume
                grad[2, a] = b[2, a] * inv_volume
        weight = det * inv_volume
        # ---- velocity gradient at the point, its trace replaced by the mean dilatation rate
        L00 = 0.0; L01 = 0.0; L02 = 0.0; L10 = 0.0; L11 = 0.0; L12 = 0.0; L20 = 0.0; L21 = 0.0; L22 = 0.0
        for a in range(8):
            gx = grad[0, a]; gy = grad[1, a]; gz = grad[2, a]
            vx = ve[0, a]; vy = ve[1, a]; vz = ve[2, a]
            L00 += vx * gx; L01 += vx * gy; L02 += vx * gz
            L10 += vy * gx; L11 += vy * gy; L12 += vy * gz
            L20 += vz * gx; L21 += vz * gy; L22 += vz * gz
        trace_shift = (rate_volumetric - (L00 + L11 + L22)) * (1.0 / 3.0)
        L00 += trace_shift; L11 += trace_shift; L22 += trace_shift

        # ---- midpoint gradient A = M^-1 L, M = I - dt/2 L (Hughes-Winget, as element_pass.py)
        M00 = 1.0 - half_dt * L00; M01 = -half_dt * L01; M02 = -half_dt * L02
        M10 = -half_dt * L10; M11 = 1.0 - half_dt * L11; M12 = -half_dt * L12
        M20 = -half_dt * L20; M21 = -half_dt * L21; M22 = 1.0 - half_dt * L22
        C00 = M11 * M22 - M12 * M21; C01 = M02 * M21 - M01 * M22; C02 = M01 * M12 - M02 * M11
        C10 = M12 * M20 - M10 * M22; C11 = M00 * M22 - M02 * M20; C12 = M02 * M10 - M00 * M12
        C20 = M10 * M21 - M11 * M20; C21 = M01 * M20 - M00 * M21; C22 = M00 * M11 - M01 * M10
        inv_det = 1.0 / (M00 * C00 + M01 * C10 + M02 * C20)
        A00 = (C00 * L00 + C01 * L10 + C02 * L20) * inv_det
        A01 = (C00 * L01 + C01 * L11 + C02 * L21) * inv_det
        A02 = (C00 * L02 + C01 * L12 + C02 * L22) * inv_det
        A10 = (C10 * L00 + C11 * L10 + C12 * L20) * inv_det
        A11 = (C10 * L01 + C11 * L11 + C12 * L21) * inv_det
        A12 = (C10 * L02 + C11 * L12 + C12 * L22) * inv_det
        A20 = (C20 * L00 + C21 * L10 + C22 * L20) * inv_det
        A21 = (C20 * L01 + C21 * L11 + C22 * L21) * inv_det
        A22 = (C20 * L02 + C21 * L12 + C22 * L22) * inv_det
        Dxx = A00; Dyy = A11; Dzz = A22
        Dxy = 0.5 * (A01 + A10); Dyz = 0.5 * (A12 + A21); Dzx = 0.5 * (A02 + A20)
        w01 = 0.25 * dt_old * (A01 - A10); w02 = 0.25 * dt_old * (A02 - A20); w12 = 0.25 * dt_old * (A12 - A21)

        # ---- rotate the point's deviatoric stress by the Cayley transform of the half-step spin
        k2 = 2.0 / (1.0 + w01 * w01 + w02 * w02 + w12 * w12)
        S00 = -(w01 * w01 + w02 * w02); S11 = -(w01 * w01 + w12 * w12); S22 = -(w02 * w02 + w12 * w12)
        S01 = -w02 * w12; S02 = w01 * w12; S12 = -w01 * w02
        R00 = 1.0 + k2 * S00; R01 = k2 * (w01 + S01); R02 = k2 * (w02 + S02)
        R10 = k2 * (-w01 + S01); R11 = 1.0 + k2 * S11; R12 = k2 * (w12 + S12)
        R20 = k2 * (-w02 + S02); R21 = k2 * (-w12 + S12); R22 = 1.0 + k2 * S22
        sxx = ip_dev_stress[slot, g, 0]; syy = ip_dev_stress[slot, g, 1]; szz = ip_dev_stress[slot, g, 2]
        sxy = ip_dev_stress[slot, g, 3]; syz = ip_dev_stress[slot, g, 4]; szx = ip_dev_stress[slot, g, 5]
        T00 = R00 * sxx + R01 * sxy + R02 * szx; T01 = R00 * sxy + R01 * syy + R02 * syz
        T02 = R00 * szx + R01 * syz + R02 * szz
        T10 = R10 * sxx + R11 * sxy + R12 * szx; T11 = R10 * sxy + R11 * syy + R12 * syz
        T12 = R10 * szx + R11 * syz + R12 * szz
        T20 = R20 * sxx + R21 * sxy + R22 * szx; T21 = R20 * sxy + R21 * syy + R22 * syz
        T22 = R20 * szx + R21 * syz + R22 * szz
        rxx = T00 * R00 + T01 * R01 + T02 * R02
        ryy = T10 * R10 + T11 * R11 + T12 * R12
        rzz = T20 * R20 + T21 * R21 + T22 * R22
        rxy = T00 * R10 + T01 * R11 + T02 * R12
        ryz = T10 * R20 + T11 * R21 + T12 * R22
        rzx = T00 * R20 + T01 * R21 + T02 * R22

        # ---- deviatoric trial and radial return at the point
        third = (Dxx + Dyy + Dzz) * (1.0 / 3.0)
        exx = Dxx - third; eyy = Dyy - third; ezz = Dzz - third
        txx = rxx + G2dt * exx; tyy = ryy + G2dt * eyy; tzz = rzz + G2dt * ezz
        txy = rxy + G2dt * Dxy; tyz = ryz + G2dt * Dyz; tzx = rzx + G2dt * Dzx
        j2 = txx * txx + tyy * tyy + tzz * tzz + 2.0 * (txy * txy + tyz * tyz + tzx * tzx)
        seq = np.sqrt(1.5 * j2)
        strain_rate_squared = (2.0 / 3.0) * (exx * exx + eyy * eyy + ezz * ezz
                                             + 2.0 * (Dxy * Dxy + Dyz * Dyz + Dzx * Dzx))
        point_plastic = ip_plastic_strain[slot, g]
        point_temperature = ip_temperature[slot, g]
        scale = 1.0
        d_plastic = 0.0
        flow = 0.0
        if seq > 0.0:
            scale, d_plastic, flow = radial_return(mp, mi, seq, point_plastic, strain_rate_squared,
                                                     point_temperature)
        txx *= scale; tyy *= scale; tzz *= scale; txy *= scale; tyz *= scale; tzx *= scale
        point_plastic += d_plastic
        if d_plastic > 0.0:
            # adiabatic heating at the point: rho c_p dT = beta sigma_y d eps_p
            point_temperature += heat_per_work * flow * d_plastic
        ip_plastic_strain[slot, g] = point_plastic
        ip_temperature[slot, g] = point_temperature
        if critical_work > 0.0:
            point_damage = ip_damage[slot, g] + cockcroft_latham_increment(
                txx, tyy, tzz, txy, tyz, tzx, pressure[e], d_plastic, critical_work)
            ip_damage[slot, g] = point_damage
            mean_damage += weight * point_damage
        ip_dev_stress[slot, g, 0] = txx; ip_dev_stress[slot, g, 1] = tyy; ip_dev_stress[slot, g, 2] = tzz
        ip_dev_stress[slot, g, 3] = txy; ip_dev_stress[slot, g, 4] = tyz; ip_dev_stress[slot, g, 5] = tzx

        dev_power += weight * 0.5 * ((rxx + txx) * Dxx + (ryy + tyy) * Dyy + (rzz + tzz) * Dzz
                                     + 2.0 * ((rxy + txy) * Dxy + (ryz + tyz) * Dyz + (rzx + tzx) * Dzx))
        mean_sxx += weight * txx; mean_syy += weight * tyy; mean_szz += weight * tzz
        mean_sxy += weight * txy; mean_syz += weight * tyz; mean_szx += weight * tzx
        mean_plastic += weight * point_plastic
        mean_temperature += weight * point_temperature
        # ---- deviatoric nodal forces: det J_g s_g grad N_a(g) (sign applied at the end)
        for a in range(8):
            gx = grad[0, a]; gy = grad[1, a]; gz = grad[2, a]
            f_dev[0, a] += det * (txx * gx + txy * gy + tzx * gz)
            f_dev[1, a] += det * (txy * gx + tyy * gy + tyz * gz)
            f_dev[2, a] += det * (tzx * gx + tyz * gy + tzz * gz)

    # ---- EOS tangent, sound speed, bulk viscosity, time step: the one-point element's, at the centroid
    dvol_over_v0 = (volume - vol[e]) / vol0[e]
    work_dev = dev_power * dt_old * (0.5 * (volume + vol[e]) / vol0[e])
    mu = relative_density - 1.0
    p_cold, gruneisen, dp_dmu = cold_pressure(mp, mi, mu)
    bulk_tangent = max(dp_dmu, 0.5 * mp[mi, P.BULK0])
    c2 = bulk_tangent / mp[mi, P.RHO0] + (4.0 / 3.0) * mp[mi, P.SHEAR] / rho
    c = np.sqrt(c2)
    length = characteristic_length(xe, volume)
    q = 0.0
    q_speed = 0.0
    if rate_volumetric < 0.0:
        q = rho * length * (q_quadratic * length * rate_volumetric * rate_volumetric
                            - q_linear * c * rate_volumetric)
        q_speed = q_linear * c - q_quadratic * length * rate_volumetric
    dt_e = length / (q_speed + np.sqrt(q_speed * q_speed + c2))

    # ---- erosion: on the mean plastic strain (the one-point element's criterion), or, when a
    # Gauss point has folded over, the same soft ramp-down (docstring)
    factor = next_alive_factor(factor, mean_plastic, mp[mi, P.EROSION_STRAIN])
    if factor >= ALIVE and (folded or mean_damage >= 1.0):
        factor = FIRST_RAMP

    # ---- energy-coupled EOS, as the one-point element
    work_dvol = factor * dvol_over_v0
    q_work = 0.5 * (bulk_visc_previous[e] + q) * work_dvol
    bulk_visc_previous[e] = q
    energy_star = energy[e] + factor * work_dev - 0.5 * pressure[e] * work_dvol - q_work
    p_new, energy_new = update_pressure(p_cold, gruneisen, mp[mi, P.PRESSURE_CUTOFF], energy_star, work_dvol)
    bulk_visc_energy[e] -= q_work * vol0[e]

    dev_stress[e, 0] = mean_sxx; dev_stress[e, 1] = mean_syy; dev_stress[e, 2] = mean_szz
    dev_stress[e, 3] = mean_sxy; dev_stress[e, 4] = mean_syz; dev_stress[e, 5] = mean_szx
    plastic_strain[e] = mean_plastic
    temperature[e] = mean_temperature
    pressure[e] = p_new
    energy[e] = energy_new
    vol[e] = volume

    if factor <= 0.0:
        for a in range(8):
            element_forces[e, a, 0] = 0.0; element_forces[e, a, 1] = 0.0; element_forces[e, a, 2] = 0.0
        return 0.0, dt_e
    # ---- nodal forces f_a = factor (-sum_g det J_g s_g grad N_a(g) + (p + q) b_a)
    pq = p_new + q
    for a in range(8):
        element_forces[e, a, 0] = factor * (pq * b[0, a] - f_dev[0, a])
        element_forces[e, a, 1] = factor * (pq * b[1, a] - f_dev[1, a])
        element_forces[e, a, 2] = factor * (pq * b[2, a] - f_dev[2, a])
    return factor, failing_element_time_step(dt_e, factor)


@numba.njit(fastmath=FASTMATH, cache=True)
def selective_reduced_range(start, stop, x, v, conn, material, mp, vol0, vol, dev_stress, pressure,
                            plastic_strain, energy, temperature, alive, bulk_visc_energy, bulk_visc_previous,
                            element_forces, integration_points, dt_old, q_quadratic, q_linear):
    """The selective-reduced elements among elements start..stop-1 (one chunk of element_pass),
    in element order: gather, volume check (an inverted or NaN volume erodes at once, as in the
    one-point loop), selective_reduced_element. Returns (stable step, the element setting it or
    -1, elements that died in this pass)."""
    slot_of, ip_dev_stress, ip_plastic_strain, ip_temperature, ip_damage = integration_points
    xe = stack_array_3x8()
    ve = stack_array_3x8()
    b = stack_array_3x8()
    dt_min = 1e300
    dt_element = -1
    died = 0
    for e in range(start, stop):
        factor = alive[e]
        if factor <= 0.0:
            continue
        mi = material[e]
        if mp[mi, P.ELEMENT_FORMULATION] != P.SELECTIVE_REDUCED:
            continue
        for a in range(8):
            node = conn[e, a]
            xe[0, a] = x[node, 0]; xe[1, a] = x[node, 1]; xe[2, a] = x[node, 2]
            ve[0, a] = v[node, 0]; ve[1, a] = v[node, 1]; ve[2, a] = v[node, 2]
        volume = volume_gradients(xe, b)
        if not (volume > 1e-6 * vol0[e]):
            alive[e] = 0.0
            died += 1
            for a in range(8):
                element_forces[e, a, 0] = 0.0; element_forces[e, a, 1] = 0.0; element_forces[e, a, 2] = 0.0
            continue
        factor, dt_e = selective_reduced_element(
            e, slot_of[e], xe, ve, b, volume, mi, mp, vol0, vol, dev_stress, pressure, plastic_strain, energy,
            temperature, bulk_visc_energy, bulk_visc_previous, element_forces, ip_dev_stress, ip_plastic_strain,
            ip_temperature, ip_damage, factor, dt_old, q_quadratic, q_linear)
        alive[e] = factor
        if factor <= 0.0:
            died += 1
        elif dt_e < dt_min:
            dt_min = dt_e
            dt_element = e
    return dt_min, dt_element, died
