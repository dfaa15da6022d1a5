"""Tied hanging nodes: the two halves of the constraint around the nodal update.

A slave node s lies on the edge between masters a and b at the fraction w and moves with them,
u_s = (1 - w) u_a + w u_b (the constraint of a non-conforming 2:1 interface, LS-DYNA
*CONSTRAINED_NODE_INTERPOLATION / *CONTACT_TIED_NODES_TO_SURFACE; Belytschko, Liu & Moran,
"Nonlinear Finite Elements", 2nd ed., sec. 6.3 on constraints in explicit methods). With the
transformation u = T u_master the reduced equations are T^T M T a = T^T f:

* mass: the slave's lumped mass goes to its masters, (1 - w) m_s and w m_s (row-sum lumping of
  T^T M T, done once by Model.tie_hanging_nodes; the slave keeps mass 0, and its own share as
  the mass the contact sees, Model.contact_mass);
* force (tie_gather, before node_pass): the slave's assembled force, contact force included,
  goes to its masters with the same weights, into tie_force, which node_pass adds to theirs;
* motion (tie_scatter, after node_pass): the slave's velocity and position are interpolated
  from the masters' new ones.

Momentum is conserved exactly, and the work the slave's force does equals the work its share
does on the masters, so the energy audit needs no extra term. The loops are serial and in a
fixed order (a master collects from several slaves): a few thousand slaves cost microseconds
per step against milliseconds for the element pass.
"""
import numba


@numba.njit(cache=True)
def tie_gather(slaves, masters, weights, element_forces_flat, node_slot_ptr, node_slots, external_force,
               tie_force):
    """tie_force[master] = the sum of its slaves' assembled forces times their weights."""
    for i in range(slaves.shape[0]):
        for side in range(2):
            m = masters[i, side]
            tie_force[m, 0] = 0.0
            tie_force[m, 1] = 0.0
            tie_force[m, 2] = 0.0
    for i in range(slaves.shape[0]):
        s = slaves[i]
        fx = external_force[s, 0]; fy = external_force[s, 1]; fz = external_force[s, 2]
        for k in range(node_slot_ptr[s], node_slot_ptr[s + 1]):
            slot = node_slots[k]
            fx += element_forces_flat[slot, 0]
            fy += element_forces_flat[slot, 1]
            fz += element_forces_flat[slot, 2]
        w = weights[i]
        a = masters[i, 0]
        b = masters[i, 1]
        tie_force[a, 0] += (1.0 - w) * fx; tie_force[a, 1] += (1.0 - w) * fy; tie_force[a, 2] += (1.0 - w) * fz
        tie_force[b, 0] += w * fx; tie_force[b, 1] += w * fy; tie_force[b, 2] += w * fz


@numba.njit(cache=True)
def tie_scatter(slaves, masters, weights, x, v):
    """Slaves' velocity and position interpolated from their masters' (after node_pass)."""
    for i in range(slaves.shape[0]):
        s = slaves[i]
        a = masters[i, 0]
        b = masters[i, 1]
        w = weights[i]
        for d in range(3):
            v[s, d] = (1.0 - w) * v[a, d] + w * v[b, d]
            x[s, d] = (1.0 - w) * x[a, d] + w * x[b, d]
