"""The nodal update of the central-difference scheme, with deterministic force assembly.

    f_n = f_ext + sum over the node's (element, corner) slots of element_forces   (fixed order)
    v_{n+1/2} = v_{n-1/2} + (dt_old + dt_new)/2 * f_n / m
    x_{n+1}   = x_n + dt_new * v_{n+1/2}

Boundary conditions are velocity constraints per degree of freedom: a constrained DOF keeps the
velocity it has (0 for fixed or symmetry DOFs, a prescribed value for a piston), and the
reaction it needs is booked as external work. A frictionless rigid wall z = wall_z stops nodes
from crossing it (a kinematic constraint; the momentum it removes is booked as wall work).
Reductions go into per-chunk slots of fixed size, so sums do not depend on the thread count.
"""
import numba
from numba import prange

NODE_CHUNK = 2048
# No 'reassoc': with it LLVM vectorises the short, variable-length slot sum below with AVX-512
# gathers, which made this pass ~4x slower (89 vs 17-21 ns per element for the sum alone, Zen 4).
# The node pass is pure memory traffic; reassociation buys nothing here.
NODE_FASTMATH = {"nsz", "arcp", "contract", "afn"}
# per-chunk sums written by node_pass
SUM_KINETIC, SUM_EXTERNAL_WORK, SUM_WALL_WORK, SUM_NONFINITE, SUM_SPEED2_MAX = 0, 1, 2, 3, 4
N_SUMS = 5


@numba.njit(parallel=True, fastmath=NODE_FASTMATH, cache=True)
def node_pass(x, v, mass, constrained, element_forces_flat, node_slot_ptr, node_slots, external_force,
              tie_force, dt_old, dt_new, wall_on, wall_z, chunk_sums, node_level, node_dt_old, phase, level_elapsed):
    """Advance velocities and positions. constrained (nn,) uint8: bit i set = DOF i prescribed;
    bit 3 (value 8): the node belongs to a rigid body and is skipped here; bit 4 (value 16): a
    tied hanging node, skipped here and moved by solver/kernels/ties.tie_scatter.
    tie_force (nn, 3): the forces of tied slaves passed to their masters (tie_gather), or an
    empty (0, 3) array for a model without ties.

    chunk_sums[c] = (kinetic energy at t_n, external work of constraints over the step,
    wall work over the step, count of non-finite velocities, largest squared speed v_{n+1/2}^2
    of a node moved here -- the contact's candidate list needs how far any node can have gone).
    node_level, node_dt_old, level_elapsed (solver/kernels/subcycle.py; empty when off): a node of
    level k moves at the last substep of each of its periods (`phase` + 1 a multiple of 2^k), by
    the time its period took (level_elapsed[k], this substep's dt included) with the central
    difference of its own last step node_dt_old (the force is that of the period's start, held);
    its SUM_SPEED2_MAX entry is then (step / dt_new)^2 |v|^2, so that dt_new sqrt() is still how
    far it went."""
    n_nodes = x.shape[0]
    n_chunks = chunk_sums.shape[0]
    dt_half_sum = 0.5 * (dt_old + dt_new)
    ties_on = tie_force.shape[0] == n_nodes
    subcycling = node_level.shape[0] == n_nodes and n_nodes > 0
    for chunk in prange(n_chunks):
        kinetic = 0.0
        external_work = 0.0
        wall_work = 0.0
        nonfinite = 0.0
        speed2_max = 0.0
        for n in range(chunk * NODE_CHUNK, min((chunk + 1) * NODE_CHUNK, n_nodes)):
            step = dt_new
            half_sum = dt_half_sum
            ratio = 1.0
            if subcycling:
                level = node_level[n]
                if (phase + 1) & ((1 << level) - 1) != 0:
                    continue        # inside its period
                step = level_elapsed[level]
                ratio = step / dt_new
                half_sum = 0.5 * (node_dt_old[n] + step)
                if not (constrained[n] & 24):
                    node_dt_old[n] = step
            fx = external_force[n, 0]; fy = external_force[n, 1]; fz = external_force[n, 2]
            for k in range(node_slot_ptr[n], node_slot_ptr[n + 1]):
                slot = node_slots[k]
                fx += element_forces_flat[slot, 0]
                fy += element_forces_flat[slot, 1]
                fz += element_forces_flat[slot, 2]
            bits = constrained[n]
            if bits & 24:
                continue            # a rigid body's node (moved by the rigid-body update) or a tied one
            if ties_on:
                fx += tie_force[n, 0]; fy += tie_force[n, 1]; fz += tie_force[n, 2]
            m = mass[n]
            inv_m = 1.0 / m
            vx0 = v[n, 0]; vy0 = v[n, 1]; vz0 = v[n, 2]
            vx = vx0 + half_sum * fx * inv_m
            vy = vy0 + half_sum * fy * inv_m
            vz = vz0 + half_sum * fz * inv_m
            if bits != 0:
                # the reaction R = -f keeps the prescribed velocity; its work R v dt
                if bits & 1:
                    vx = vx0
                    external_work -= half_sum * fx * vx0
                if bits & 2:
                    vy = vy0
                    external_work -= half_sum * fy * vy0
                if bits & 4:
                    vz = vz0
                    external_work -= half_sum * fz * vz0
            if wall_on:
                z_next = x[n, 2] + step * vz
                if z_next < wall_z:
                    vz_wall = (wall_z - x[n, 2]) / step
                    if vz_wall > vz:
                        # momentum taken out by the wall, its work over the step
                        wall_work += m * (vz_wall - vz) * 0.5 * (vz0 + vz_wall)
                        vz = vz_wall
            ax = 0.5 * (vx0 + vx); ay = 0.5 * (vy0 + vy); az = 0.5 * (vz0 + vz)
            kinetic += 0.5 * m * (ax * ax + ay * ay + az * az)
            if not (abs(vx) + abs(vy) + abs(vz) < 1e300):
                nonfinite += 1.0
            if subcycling:
                speed2_max = max(speed2_max, ratio * ratio * (vx * vx + vy * vy + vz * vz))
            else:
                speed2_max = max(speed2_max, vx * vx + vy * vy + vz * vz)
            v[n, 0] = vx; v[n, 1] = vy; v[n, 2] = vz
            x[n, 0] += step * vx; x[n, 1] += step * vy; x[n, 2] += step * vz
        chunk_sums[chunk, SUM_KINETIC] = kinetic
        chunk_sums[chunk, SUM_EXTERNAL_WORK] = external_work
        chunk_sums[chunk, SUM_WALL_WORK] = wall_work
        chunk_sums[chunk, SUM_NONFINITE] = nonfinite
        chunk_sums[chunk, SUM_SPEED2_MAX] = speed2_max
