"""The explicit time loop in numba: element pass, stable time step, nodal update, repeated.

Running many cycles inside one compiled call avoids Python overhead per step; the Python
driver (`solver.simulation`) calls it for chunks of steps and does output, audit, progress,
cancellation and the watchdog in between.

Time step (LS-DYNA/Radioss): dt_e = L / (Q + sqrt(Q^2 + c^2)) per element inside the element
pass, dt = safety * min_e dt_e (safety 0.9 by default).
"""
import numpy as np
import numba

from solver.contact.step import contact_step, contact_work
from solver.kernels.element_pass import element_pass
from solver.contact.step import SEARCH_TRAVEL, STAT_TOO_MANY
from solver.kernels.node_pass import (N_SUMS, SUM_EXTERNAL_WORK, SUM_KINETIC, SUM_NONFINITE, SUM_SPEED2_MAX,
                                      SUM_WALL_WORK, node_pass)
from solver.kernels.subcycle import (SUB_COARSEST, SUB_DT, SUB_ELAPSED, SUB_ELEMENT_COUNTS, SUB_FULL_UPDATES,
                                     SUB_MAX_LEVEL, SUB_PHASE, SUB_UPDATES, assign_levels, level_counts,
                                     snapshot_positions)
from solver.kernels.ties import tie_gather, tie_scatter
from solver.rigid.body import rigid_update

# work_totals slots
WORK_EXTERNAL, WORK_WALL, KINETIC_NOW, WORK_CONTACT, CONTACT_DT, MAX_PENETRATION = 0, 1, 2, 3, 4, 5
N_WORK = 6
# contact_params slots
C_MARGIN, C_SEARCH_SLACK, C_FRICTION, C_STEP_FRACTION, C_MIN_SIZE, C_RADIUS, C_RIGID = 0, 1, 2, 3, 4, 5, 6
C_INITIAL_STEP_LIMIT = 7         # the contact's time-step limit before its first pass (simulation.py)
C_PROJECTILE_NORMAL = 8          # ContactSet.projectile_normal (solver/contact/pairs.align_with_projectile_normals)
N_CONTACT_PARAMS = 9

STATUS_OK = 0
STATUS_DT_COLLAPSE = 1
STATUS_NONFINITE = 2
STATUS_NO_ELEMENT = 3
STATUS_CONTACT_OVERFLOW = 4    # a contact buffer overflowed (contact_stats[STAT_TOO_MANY] says which)


@numba.njit(cache=True)
def run_cycles(max_steps, t_end, time, dt_old, safety, dt_floor, dt_cap,
               x, v, mass, constrained, external_force, node_slot_ptr, node_slots,
               conn, material, mat_params, vol0, length0, vol, dev_stress, pressure, plastic_strain, energy,
               temperature, alive, bulk_visc_energy, hourglass_energy, element_forces,
               hourglass_previous, bulk_visc_previous, hourglass_coef, q_quadratic, q_linear, wall_on, wall_z,
               chunk_dt, chunk_dt_element, chunk_died, chunk_sums, work_totals,
               contact_on, contact, contact_params, contact_count, contact_stats,
               rigid_on, rigid, integration_points, ties, subcycle):
    """Advance until max_steps cycles are done or time reaches t_end.

    work_totals (N_WORK,) accumulates external work, wall work, contact work; holds the kinetic
    energy of the last cycle, the contact time-step limit and the worst penetration seen.
    contact: tuple of the contact arrays (solver.simulation builds it), contact_count[0] the
    number of nodes carrying contact forces; rigid: (state, inverse inertia, offsets, nodes,
    dof mask) of a rigid projectile; integration_points: the state of the selective-reduced
    elements (Model.integration_point_arrays, solver/kernels/hex8_selective.py); ties: (slaves,
    masters, weights, tie_force, contact mass) of tied hanging nodes (Model.tie_arrays,
    solver/kernels/ties.py); subcycle: the state and arrays of time subcycling (solver/kernels/subcycle.py;
    empty arrays when off). With subcycling a call ends only where all nodes are synchronised (the
    end of a major cycle), so it may run up to 2^MAX_LEVEL - 1 steps past max_steps or t_end.
    Returns (time, dt_old, steps, status, element, died): status STATUS_*; element is the
    element setting the time step (or at fault); died counts elements eroded in these cycles.
    """
    element_forces_flat = element_forces.reshape((element_forces.shape[0] * 8, 3))
    (face_nodes, face_owner, face_other, tf_origin, tf_cell, tf_dims, tf_ptr, tf_ids,
     tn_origin, tn_cell, tn_dims, tn_ptr, tn_ids, projectile_faces, projectile_nodes,
     touched, touched_flag, v_old, masters, signs, slaves, g_origin, g_dims, g_ptr, g_ids, g_fill,
     pairs, contact_state, candidates, search, predicted_x, sweep_disp, node_candidates, element_checked) = contact
    tie_slaves, tie_masters, tie_weights, tie_force, tie_contact_mass = ties
    ties_on = tie_slaves.shape[0] > 0
    # the contact sees a tied node with its own lumped mass (ties.py); its contact force goes to
    # the masters through tie_gather
    contact_mass = tie_contact_mass if ties_on else mass
    (sub_state, elem_level, _, elem_dt_stable, x_snapshot, node_level, node_dt_old) = subcycle
    subcycling = elem_level.shape[0] == conn.shape[0] and conn.shape[0] > 0
    max_level = int(sub_state[SUB_MAX_LEVEL])
    period = 1 << max_level if subcycling else 1
    level_elapsed = sub_state[SUB_ELAPSED:SUB_ELAPSED + max_level + 1]
    steps = 0
    died = 0
    dt_element = -1
    phase = int(sub_state[SUB_PHASE]) if subcycling else 0
    if max_steps <= 0 or (time >= t_end and phase == 0):
        return time, dt_old, steps, STATUS_OK, dt_element, died
    while True:
        element_pass(x, v, conn, material, mat_params, vol0, length0, vol, dev_stress, pressure, plastic_strain,
                     energy, temperature, alive, bulk_visc_energy, hourglass_energy, element_forces,
                     hourglass_previous, bulk_visc_previous, dt_old, hourglass_coef, q_quadratic, q_linear, chunk_dt, chunk_dt_element, chunk_died,
                     integration_points, subcycle, phase, time)
        if subcycling:
            snapshot_positions(x_snapshot, x, phase)
        dt_min = 1e300
        dt_element = -1
        for c in range(chunk_dt.shape[0]):
            died += chunk_died[c]
            if chunk_dt[c] < dt_min:
                dt_min = chunk_dt[c]
                dt_element = chunk_dt_element[c]
        if dt_element < 0:
            dt_new = dt_cap            # no live element left (free flight)
        else:
            dt_new = min(safety * dt_min, dt_cap)
        if contact_on:
            dt_new = min(dt_new, work_totals[CONTACT_DT])
        if subcycling:
            if phase == 0:
                # every element was updated with its fresh stable step: the levels of this cycle, so
                # that 2^k dt_new stays 1/LEVEL_MARGIN inside each element's own limit (subcycle.py)
                # (at the stable step or the fraction of it that costs least: assign_levels)
                dt_new *= assign_levels(sub_state, elem_level, elem_dt_stable, node_level, alive, material, mat_params,
                                        conn, x, node_slot_ptr, node_slots, projectile_nodes, tie_slaves, tie_masters,
                                        dt_new / safety)
                counts = level_counts(elem_level, alive, max_level)
                for k in range(counts.shape[0]):
                    sub_state[SUB_ELEMENT_COUNTS + k] = counts[k]
                # a cycle with no coarse node ends after this step (below): its updates count once
                steps_in_cycle = 1 if sub_state[SUB_COARSEST] == 0 else period
                for k in range(counts.shape[0]):
                    sub_state[SUB_UPDATES] += counts[k] * max(steps_in_cycle >> k, 1)
                    sub_state[SUB_FULL_UPDATES] += counts[k] * steps_in_cycle
            else:
                # never longer than the cycle's earlier substeps: a held element's period is the sum
                # of the substeps it spans
                dt_new = min(dt_new, sub_state[SUB_DT])
            sub_state[SUB_DT] = dt_new
            for k in range(max_level + 1):
                level_elapsed[k] += dt_new
        if not (dt_new < 1e300):
            return time, dt_old, steps, STATUS_NONFINITE, dt_element, died
        if dt_new < dt_floor:
            return time, dt_old, steps, STATUS_DT_COLLAPSE, dt_element, died
        # no shortened last step to land on t_end: a sudden small step would scale the contact
        # forces (m / dt^2 on the predicted penetration) up by orders of magnitude; the loop may
        # overshoot t_end by less than one step instead
        if contact_on:
            n_touched, dt_limit = contact_step(
                x, v, contact_mass, alive, node_slot_ptr, node_slots, face_nodes, face_owner, face_other,
                tf_origin, tf_cell, tf_dims, tf_ptr, tf_ids, tn_origin, tn_cell, tn_dims, tn_ptr, tn_ids,
                projectile_faces, projectile_nodes, contact_params[C_RIGID] > 0.0,
                contact_params[C_PROJECTILE_NORMAL] > 0.0, contact_params[C_RADIUS],
                contact_params[C_MARGIN], contact_params[C_SEARCH_SLACK], contact_params[C_FRICTION], dt_new,
                contact_params[C_STEP_FRACTION], contact_params[C_MIN_SIZE],
                external_force, touched, touched_flag, contact_count[0], v_old,
                masters, signs, slaves, g_origin, g_dims, g_ptr, g_ids, g_fill, contact_stats,
                pairs, contact_state, candidates, search, constrained, element_forces_flat, dt_old,
                predicted_x, sweep_disp, conn, node_candidates, element_checked)
            contact_count[0] = n_touched
            work_totals[CONTACT_DT] = dt_limit
            work_totals[MAX_PENETRATION] = max(work_totals[MAX_PENETRATION], contact_stats[1])
            if contact_stats[STAT_TOO_MANY] > 0.0:
                # stop on the step it happened (the next contact pass resets the stats)
                return time, dt_old, steps, STATUS_CONTACT_OVERFLOW, dt_element, died
        if ties_on:
            tie_gather(tie_slaves, tie_masters, tie_weights, element_forces_flat, node_slot_ptr, node_slots,
                       external_force, tie_force)
        node_pass(x, v, mass, constrained, element_forces_flat, node_slot_ptr, node_slots, external_force,
                  tie_force, dt_old, dt_new, wall_on, wall_z, chunk_sums, node_level, node_dt_old, phase, level_elapsed)
        if subcycling:
            for k in range(max_level + 1):
                if (phase + 1) & ((1 << k) - 1) == 0:
                    level_elapsed[k] = 0.0      # its nodes moved: a new period starts
        if ties_on:
            tie_scatter(tie_slaves, tie_masters, tie_weights, x, v)
        rigid_kinetic = 0.0
        if rigid_on:
            state, inv_inertia, offsets, rigid_nodes, dof_mask = rigid
            rigid_kinetic = rigid_update(state, inv_inertia, offsets, rigid_nodes, dof_mask, x, v,
                                         external_force, dt_old, dt_new)
        if contact_on:
            work_totals[WORK_CONTACT] += contact_work(touched, contact_count[0], external_force, v, v_old,
                                                      0.5 * (dt_old + dt_new))
        kinetic = rigid_kinetic
        nonfinite = 0.0
        speed2_max = 0.0
        for c in range(chunk_sums.shape[0]):
            kinetic += chunk_sums[c, SUM_KINETIC]
            work_totals[WORK_EXTERNAL] += chunk_sums[c, SUM_EXTERNAL_WORK]
            work_totals[WORK_WALL] += chunk_sums[c, SUM_WALL_WORK]
            nonfinite += chunk_sums[c, SUM_NONFINITE]
            speed2_max = max(speed2_max, chunk_sums[c, SUM_SPEED2_MAX])
        if contact_on:
            # how far any node (other than a rigid body's) can have moved since the contact's
            # candidate list was built (solver/contact/step.py)
            search[SEARCH_TRAVEL] += dt_new * np.sqrt(speed2_max)
        synchronised = phase == period - 1 or (subcycling and sub_state[SUB_COARSEST] == 0)
        if synchronised:
            # (with subcycling every node moved in this substep, each with the kinetic energy of its
            # last update)
            work_totals[KINETIC_NOW] = kinetic
        time += dt_new
        dt_old = dt_new
        steps += 1
        if nonfinite > 0.0:
            return time, dt_old, steps, STATUS_NONFINITE, dt_element, died
        done = synchronised and (steps >= max_steps or time >= t_end)
        if subcycling:
            phase = (phase + 1) % period
            if sub_state[SUB_COARSEST] == 0:
                # no node is coarse (the projectile's zone covers the block): the cycle ends after its
                # first step, which updated every element, and the next one re-assigns the levels, so
                # such a block steps as without subcycling (a cycle held the step to its first
                # substep's for 3 more steps: the short-block hard case ran 22 % shorter steps than
                # plain and its tip crossed an axis cell that plain eroded first, session 17)
                phase = 0
                for k in range(max_level + 1):
                    level_elapsed[k] = 0.0
            sub_state[SUB_PHASE] = phase
        if done:
            break
    return time, dt_old, steps, STATUS_OK, dt_element, died


@numba.njit(cache=True)
def energy_sums(vol0, energy, alive, bulk_visc_energy, hourglass_energy, conn, mass, v):
    """(internal of live elements, eroded internal, bulk-viscous, hourglass, kinetic of free nodes).

    Internal energy excludes the bulk-viscous work (reported on its own line). Free nodes are
    nodes no live element holds any more (their kinetic energy is the eroded kinetic energy).
    Serial sums: called at output intervals only, deterministic.
    """
    internal = 0.0
    eroded = 0.0
    viscous = 0.0
    hourglass = 0.0
    held = np.zeros(mass.shape[0], dtype=np.uint8)
    for e in range(vol0.shape[0]):
        stored = energy[e] * vol0[e] - bulk_visc_energy[e]
        viscous += bulk_visc_energy[e]
        hourglass += hourglass_energy[e]
        if alive[e] > 0.0:
            internal += stored
            for a in range(8):
                held[conn[e, a]] = 1
        else:
            eroded += stored + bulk_visc_energy[e]
            viscous -= bulk_visc_energy[e]
    free_kinetic = 0.0
    for n in range(mass.shape[0]):
        if held[n] == 0:
            free_kinetic += 0.5 * mass[n] * (v[n, 0] ** 2 + v[n, 1] ** 2 + v[n, 2] ** 2)
    return internal, eroded, viscous, hourglass, free_kinetic
