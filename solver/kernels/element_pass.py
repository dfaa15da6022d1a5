"""The fused element pass of the explicit cycle (one loop over elements, OpenRadioss sforc3 order):

    gather -> volume gradients (FB 1981) -> velocity gradient -> midpoint strain rate and spin
    -> objective rotation of the stress -> deviatoric trial -> radial return -> EOS + energy
    -> bulk viscosity -> element time step -> erosion -> B^T sigma -> hourglass -> store forces.

Objective stress rate: Jaumann, integrated with the Hughes & Winget (1980) incrementally
objective algorithm. The strain rate and spin are taken at the midpoint configuration of the
step, L_mid = (I - dt/2 L)^-1 L (exact for the uniform-gradient part), and the stress is rotated
by the Cayley transform R = (I - dt/2 W)^-1 (I + dt/2 W). For a rigid rotation this gives D = 0
and R equal to the incremental rotation exactly, so invariants are preserved to round-off
(a first-order Jaumann update would grow them by (1 + w^2 dt^2) per step). Green-Naghdi would
need a polar decomposition per element per step for no gain at these strain levels.

Forces are written per element and corner (`element_forces[e, a]`) and summed per node in a
fixed order by the node pass (OpenRadioss Parith/ON): results are bitwise identical whatever
the thread count. Work is split into fixed chunks of CHUNK elements, so reductions (time step,
erosion count) do not depend on the thread count either.
"""
import numpy as np
import numba
from numba import prange

from solver.erosion import FIRST_RAMP, failing_element_time_step, next_alive_factor
from solver.kernels.hex8 import (FASTMATH, characteristic_length, hourglass_spring_stiffness, rotate_hourglass_springs,
                                 viscous_hourglass, volume_gradients)
from solver.kernels.hex8_selective import selective_reduced_range
from solver.kernels.schedule import substep_stride
from solver.kernels.scratch import stack_array_3x3, stack_array_3x8
from solver.kernels.subcycle import SUB_ELEMENT_COUNTS, SUB_MAX_LEVEL
from solver.materials import params as P
from solver.materials.eos import cold_pressure, update_pressure
from solver.materials.strength import radial_return

CHUNK = 512


@numba.njit(parallel=True, fastmath=FASTMATH, cache=True)
def element_pass(x, v, conn, material, mp, vol0, length0, vol, dev_stress, pressure, plastic_strain,
                 energy, temperature, alive, bulk_visc_energy, hourglass_energy, element_forces,
                 hourglass_previous, bulk_visc_previous,
                 dt_old, hourglass_coef, q_quadratic, q_linear, chunk_dt, chunk_dt_element, chunk_died,
                 integration_points, subcycle, phase, time_now):
    """One element pass at time n (coordinates x_n, velocities v_{n-1/2}, step dt_old = t_n - t_{n-1}).

    State updated in place: dev_stress (ne,6: xx yy zz xy yz zx), pressure (EOS, no q), plastic
    strain, energy (internal energy per unit initial volume, incl. bulk-viscous work), temperature,
    vol, alive (stress factor), bulk_visc_energy and hourglass_energy (J, cumulative).
    element_forces (ne,8,3) receives the internal + hourglass nodal forces.
    Per chunk: chunk_dt (stable step), chunk_dt_element (the element that sets it; -1 if none),
    chunk_died (elements that died in this pass).
    Elements of a material with ELEMENT_FORMULATION = SELECTIVE_REDUCED (the deforming metals,
    solver/reference/materials.py) are skipped by the one-point loop and done after it, chunk by
    chunk, by the fully integrated element of hex8_selective.py, with their Gauss-point state in
    integration_points = (slot per element, deviatoric stress, plastic strain, temperature,
    Cockcroft-Latham damage; Model.integration_point_arrays); they have no hourglass modes and take
    no hourglass control.
    subcycle: the arrays of solver/kernels/subcycle.py (empty when off). With it, only the elements
    whose level divides the substep `phase` are updated; each uses its own step since its last
    update (time_now - its time then) and, after more than one fine step, the displacement over that
    interval (from its level's position snapshot) as its velocity field; chunk_dt then holds
    min(dt_e / 2^level) (min dt_e at phase 0, where every element is updated and the cycle's levels are
    set after this pass).
    """
    n_elements = conn.shape[0]
    n_chunks = chunk_dt.shape[0]
    (sub_state, elem_level, elem_t_last, elem_dt_stable, x_snapshot, _, _) = subcycle
    subcycling = elem_level.shape[0] == n_elements and n_elements > 0
    # a substep that updates only the fine cells near the bullet and the cavity visits the chunks in an
    # order that gives each thread its share of them (schedule.py); a pass over (nearly) all elements keeps
    # the plain order, whose neighbouring chunks share nodes in the cache (5 % faster)
    stride = 1
    if subcycling:
        max_level = int(sub_state[SUB_MAX_LEVEL])
        stride = substep_stride(n_chunks, sub_state[SUB_ELEMENT_COUNTS:SUB_ELEMENT_COUNTS + max_level + 1], phase)
    for visit in prange(n_chunks):
        chunk = (visit * stride) % n_chunks
        xe = stack_array_3x8()
        ve = stack_array_3x8()
        b = stack_array_3x8()
        L = stack_array_3x3()
        hg_tensor = stack_array_3x3()
        hg_node = stack_array_3x8()
        dt_min = 1e300
        dt_element = -1
        died = 0
        has_selective = False
        for e in range(chunk * CHUNK, min((chunk + 1) * CHUNK, n_elements)):
            factor = alive[e]
            if factor <= 0.0:
                continue
            level = 0
            if subcycling:
                level = elem_level[e]
                if phase & ((1 << level) - 1) != 0:
                    continue               # held: not this element's substep (metal is at level 0)
            mi = material[e]
            if mp[mi, P.ELEMENT_FORMULATION] == P.SELECTIVE_REDUCED:
                has_selective = True       # done after this loop (selective_reduced_range)
                continue
            dte = dt_old
            from_displacement = False
            if subcycling:
                dte = time_now - elem_t_last[e]
                from_displacement = dte > 1.5 * dt_old
            for a in range(8):
                node = conn[e, a]
                xe[0, a] = x[node, 0]; xe[1, a] = x[node, 1]; xe[2, a] = x[node, 2]
                ve[0, a] = v[node, 0]; ve[1, a] = v[node, 1]; ve[2, a] = v[node, 2]
            if from_displacement and level > 0:
                # more than one fine step since the last update: the mean velocity over it, from the
                # node positions at that update (every element of a level is updated at the same
                # substeps, so one snapshot per level holds them: subcycle.snapshot_positions)
                inv_dte = 1.0 / dte
                snapshot = x_snapshot[level - 1]
                for a in range(8):
                    node = conn[e, a]
                    ve[0, a] = (xe[0, a] - snapshot[node, 0]) * inv_dte
                    ve[1, a] = (xe[1, a] - snapshot[node, 1]) * inv_dte
                    ve[2, a] = (xe[2, a] - snapshot[node, 2]) * inv_dte
            half_dt = 0.5 * dte
            volume = volume_gradients(xe, b)
            if not (volume > 1e-6 * vol0[e]):
                # inverted (or NaN): the element can carry no stress any more -> erode it now
                alive[e] = 0.0
                died += 1
                for a in range(8):
                    element_forces[e, a, 0] = 0.0; element_forces[e, a, 1] = 0.0; element_forces[e, a, 2] = 0.0
                continue
            inv_volume = 1.0 / volume

            # ---- velocity gradient L = (1/V) sum v (x) b, current configuration
            L00 = 0.0; L01 = 0.0; L02 = 0.0; L10 = 0.0; L11 = 0.0; L12 = 0.0; L20 = 0.0; L21 = 0.0; L22 = 0.0
            for a in range(8):
                bx = b[0, a]; by = b[1, a]; bz = b[2, a]
                vx = ve[0, a]; vy = ve[1, a]; vz = ve[2, a]
                L00 += vx * bx; L01 += vx * by; L02 += vx * bz
                L10 += vy * bx; L11 += vy * by; L12 += vy * bz
                L20 += vz * bx; L21 += vz * by; L22 += vz * bz
            L00 *= inv_volume; L01 *= inv_volume; L02 *= inv_volume
            L10 *= inv_volume; L11 *= inv_volume; L12 *= inv_volume
            L20 *= inv_volume; L21 *= inv_volume; L22 *= inv_volume
            L[0, 0] = L00; L[0, 1] = L01; L[0, 2] = L02
            L[1, 0] = L10; L[1, 1] = L11; L[1, 2] = L12
            L[2, 0] = L20; L[2, 1] = L21; L[2, 2] = L22
            rate_volumetric = L00 + L11 + L22

            # ---- midpoint gradient Lm = M^-1 L, M = I - dt/2 L (Hughes-Winget)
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
            # half-step spin angles: a_ij = dt/2 W_ij
            w01 = 0.25 * dte * (A01 - A10); w02 = 0.25 * dte * (A02 - A20); w12 = 0.25 * dte * (A12 - A21)

            # ---- rotate the deviatoric stress: s' = R s R^T, R = I + 2k(A + A^2) (Cayley)
            k2 = 2.0 / (1.0 + w01 * w01 + w02 * w02 + w12 * w12)
            # A = [[0, w01, w02], [-w01, 0, w12], [-w02, -w12, 0]]; A^2 below
            S00 = -(w01 * w01 + w02 * w02); S11 = -(w01 * w01 + w12 * w12); S22 = -(w02 * w02 + w12 * w12)
            S01 = -w02 * w12; S02 = w01 * w12; S12 = -w01 * w02
            R00 = 1.0 + k2 * S00; R01 = k2 * (w01 + S01); R02 = k2 * (w02 + S02)
            R10 = k2 * (-w01 + S01); R11 = 1.0 + k2 * S11; R12 = k2 * (w12 + S12)
            R20 = k2 * (-w02 + S02); R21 = k2 * (-w12 + S12); R22 = 1.0 + k2 * S22
            sxx = dev_stress[e, 0]; syy = dev_stress[e, 1]; szz = dev_stress[e, 2]
            sxy = dev_stress[e, 3]; syz = dev_stress[e, 4]; szx = dev_stress[e, 5]
            # T = R s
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

            # ---- deviatoric trial stress and radial return
            G2dt = 2.0 * mp[mi, P.SHEAR] * dte
            third = (Dxx + Dyy + Dzz) * (1.0 / 3.0)
            exx = Dxx - third; eyy = Dyy - third; ezz = Dzz - third
            txx = rxx + G2dt * exx; tyy = ryy + G2dt * eyy; tzz = rzz + G2dt * ezz
            txy = rxy + G2dt * Dxy; tyz = ryz + G2dt * Dyz; tzx = rzx + G2dt * Dzx
            j2 = txx * txx + tyy * tyy + tzz * tzz + 2.0 * (txy * txy + tyz * tyz + tzx * tzx)
            seq = np.sqrt(1.5 * j2)
            strain_rate_squared = (2.0 / 3.0) * (exx * exx + eyy * eyy + ezz * ezz
                                                 + 2.0 * (Dxy * Dxy + Dyz * Dyz + Dzx * Dzx))
            scale = 1.0
            d_plastic = 0.0
            flow = 0.0
            if seq > 0.0:
                scale, d_plastic, flow = radial_return(mp, mi, seq, plastic_strain[e], strain_rate_squared,
                                                         temperature[e])
            txx *= scale; tyy *= scale; tzz *= scale; txy *= scale; tyz *= scale; tzx *= scale
            ep_new = plastic_strain[e] + d_plastic
            relative_density = vol0[e] * inv_volume
            rho = mp[mi, P.RHO0] * relative_density
            if d_plastic > 0.0 and mp[mi, P.TAYLOR_QUINNEY] > 0.0:
                # adiabatic heating: rho c_p dT = beta sigma_y d eps_p
                temperature[e] += mp[mi, P.TAYLOR_QUINNEY] * flow * d_plastic / (rho * mp[mi, P.CP])

            # ---- erosion factor for this cycle
            factor = next_alive_factor(factor, ep_new, mp[mi, P.EROSION_STRAIN])

            # ---- deviatoric work per unit initial volume (trapezoidal in stress, midpoint rate)
            dev_power = ((rxx + txx) * Dxx + (ryy + tyy) * Dyy + (rzz + tzz) * Dzz
                         + 2.0 * ((rxy + txy) * Dxy + (ryz + tyz) * Dyz + (rzx + tzx) * Dzx)) * 0.5
            dvol_over_v0 = (volume - vol[e]) / vol0[e]
            work_dev = dev_power * dte * (0.5 * (volume + vol[e]) / vol0[e])

            # ---- EOS tangent, sound speed, bulk viscosity (von Neumann-Richtmyer + linear)
            mu = relative_density - 1.0
            p_cold, gruneisen, dp_dmu = cold_pressure(mp, mi, mu)
            bulk_tangent = max(dp_dmu, 0.5 * mp[mi, P.BULK0])
            c2 = bulk_tangent / mp[mi, P.RHO0] + (4.0 / 3.0) * mp[mi, P.SHEAR] / rho
            c = np.sqrt(c2)
            length = characteristic_length(xe, volume)
            if factor >= 1.0 and length < mp[mi, P.EROSION_DISTORTION] * length0[e]:
                # flattened or sheared to a sliver without reaching the failure strain (one-point
                # hourglass-type distortion at the cavity wall): it would set the time step of the
                # whole model, falling for hundreds of microseconds (7N6 preview: one cell at
                # L/L0 = 0.1-0.2 held the step at 100-220 ns, against ~1 us undeformed)
                factor = FIRST_RAMP
            q = 0.0
            q_speed = 0.0
            if rate_volumetric < 0.0:
                q = rho * length * (q_quadratic * length * rate_volumetric * rate_volumetric
                                    - q_linear * c * rate_volumetric)
                q_speed = q_linear * c - q_quadratic * length * rate_volumetric
            dt_e = length / (q_speed + np.sqrt(q_speed * q_speed + c2))

            # ---- energy-coupled EOS (the work of a failing element is scaled by its factor)
            work_dvol = factor * dvol_over_v0
            # bulk viscosity work: trapezoid in q over the step, like the pressure (a viscous
            # stress acts half a step late in the central-difference energy)
            q_work = 0.5 * (bulk_visc_previous[e] + q) * work_dvol
            bulk_visc_previous[e] = q
            energy_star = energy[e] + factor * work_dev - 0.5 * pressure[e] * work_dvol - q_work
            p_new, energy_new = update_pressure(p_cold, gruneisen, mp[mi, P.PRESSURE_CUTOFF], energy_star, work_dvol)
            bulk_visc_energy[e] -= q_work * vol0[e]

            dev_stress[e, 0] = txx; dev_stress[e, 1] = tyy; dev_stress[e, 2] = tzz
            dev_stress[e, 3] = txy; dev_stress[e, 4] = tyz; dev_stress[e, 5] = tzx
            plastic_strain[e] = ep_new
            pressure[e] = p_new
            energy[e] = energy_new
            vol[e] = volume
            if volume < mp[mi, P.EROSION_VOLUME] * vol0[e]:
                # crushed past the EOS's range (Material.erosion_volume_ratio): fails at once, after
                # its energy took this step's work, so the audit books all it received as eroded
                factor = 0.0

            if factor <= 0.0:
                alive[e] = 0.0
                died += 1
                for a in range(8):
                    element_forces[e, a, 0] = 0.0; element_forces[e, a, 1] = 0.0; element_forces[e, a, 2] = 0.0
                continue
            alive[e] = factor
            dt_e = failing_element_time_step(dt_e, factor)
            if subcycling:
                elem_dt_stable[e] = dt_e
                # stored here, not where dte is read: the early store cost the subcycled pass more
                # than the work it orders (subcycle.py, session 13)
                elem_t_last[e] = time_now
                if phase > 0:
                    dt_e = dt_e / (1 << level)
            if dt_e < dt_min:
                dt_min = dt_e
                dt_element = e

            # ---- nodal forces f_a = -sigma b_a (+ hourglass), sigma = factor (s - (p + q) I)
            pq = p_new + q
            T00 = factor * (txx - pq); T11 = factor * (tyy - pq); T22 = factor * (tzz - pq)
            T01 = factor * txy; T12 = factor * tyz; T02 = factor * tzx
            T10 = T01; T21 = T12; T20 = T02
            if factor >= 1.0 and hourglass_coef > 0.0:
                # FB viscous hourglass, Radioss shvis3: c = h/4 rho c V^(2/3); off for failing elements.
                # its force is -hg_node + hg_tensor b / V (hex8.viscous_hourglass), so the tensor part
                # joins the stress: T = sigma - hg_tensor / V
                c_hourglass = c
                if mp[mi, P.HOURGLASS_SHEAR] > 0.0:
                    # soft, nearly incompressible solid (gelatin: G/K ~ 4e-4): the hourglass modes
                    # are isochoric to first order and only its shear stiffness resists them
                    # (Flanagan & Belytschko 1981 stiffness form with 2G; Belytschko & Bindeman
                    # 1993); a bulk-speed viscosity, 50x larger, damps the gel's real flow
                    c_hourglass = np.sqrt((4.0 / 3.0) * mp[mi, P.SHEAR] / rho)
                coefficient = (0.25 * hourglass_coef * mp[mi, P.HOURGLASS_SCALE] * rho * c_hourglass
                               * np.cbrt(volume * volume))
                spring_dt = 0.0
                if mp[mi, P.HOURGLASS_STIFFNESS] > 0.0:
                    # FB 1981 stiffness form beside the viscous one: the spring forces turn with the
                    # element, then grow by k q dt (hex8.viscous_hourglass)
                    rotate_hourglass_springs(hourglass_previous, e, R00, R01, R02, R10, R11, R12, R20, R21, R22)
                    spring_dt = hourglass_spring_stiffness(b, volume, mp[mi, P.SHEAR],
                                                           mp[mi, P.HOURGLASS_STIFFNESS]) * dte
                hourglass_energy[e] += viscous_hourglass(xe, ve, L, coefficient, spring_dt, hg_tensor, hg_node,
                                                         hourglass_previous, e) * dte
                T00 -= hg_tensor[0, 0] * inv_volume; T01 -= hg_tensor[0, 1] * inv_volume
                T02 -= hg_tensor[0, 2] * inv_volume; T10 -= hg_tensor[1, 0] * inv_volume
                T11 -= hg_tensor[1, 1] * inv_volume; T12 -= hg_tensor[1, 2] * inv_volume
                T20 -= hg_tensor[2, 0] * inv_volume; T21 -= hg_tensor[2, 1] * inv_volume
                T22 -= hg_tensor[2, 2] * inv_volume
            else:
                for a in range(8):
                    hg_node[0, a] = 0.0; hg_node[1, a] = 0.0; hg_node[2, a] = 0.0
                for k in range(24):
                    hourglass_previous[e, k] = 0.0
            for a in range(8):
                bx = b[0, a]; by = b[1, a]; bz = b[2, a]
                element_forces[e, a, 0] = -(T00 * bx + T01 * by + T02 * bz) - hg_node[0, a]
                element_forces[e, a, 1] = -(T10 * bx + T11 * by + T12 * bz) - hg_node[1, a]
                element_forces[e, a, 2] = -(T20 * bx + T21 * by + T22 * bz) - hg_node[2, a]
        if has_selective:
            # the chunk's selective-reduced (metal) elements, in a loop of their own so that the
            # one-point loop above keeps its code (and speed) as it was
            dt_selective, selective_element, died_selective = selective_reduced_range(
                chunk * CHUNK, min((chunk + 1) * CHUNK, n_elements), x, v, conn, material, mp, vol0, vol,
                dev_stress, pressure, plastic_strain, energy, temperature, alive, bulk_visc_energy,
                bulk_visc_previous, element_forces, integration_points, dt_old, q_quadratic, q_linear)
            died += died_selective
            if dt_selective < dt_min:
                dt_min = dt_selective
                dt_element = selective_element
        chunk_dt[chunk] = dt_min
        chunk_dt_element[chunk] = dt_element
        chunk_died[chunk] = died
