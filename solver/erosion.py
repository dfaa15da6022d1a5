"""Element erosion ("element death", seed paper section 2): criteria and the soft ramp-down.

An element fails when its equivalent plastic strain reaches the material's critical value
(0.9 for gelatin), when the Cockcroft-Latham work of its Gauss points reaches the material's
critical value (selective-reduced metals, Material.erosion_cockcroft_latham), or when its volume
inverts; a gel element next to a rigid projectile also fails when one of its corners inverts
(corner_inverted, checked by the contact, solver/contact/step.py), and a gel cell flattened to a
sliver (Material.erosion_distortion) starts to fail too. A cell
crushed below Material.erosion_volume_ratio of its volume (past the shock EOS's range) and an
inverted one die at once; for the others the stress is not removed at once:
it is scaled by a factor that starts at 0.8 and is multiplied by 0.8 every cycle until it drops
below 0.1 (about 10 cycles), as OpenRadioss does for failed solids (fail_johnson.F, Ifail_so=1),
which avoids the force shock of instant deletion. A failing cell's step is its live step over
sqrt(factor) (failing_element_time_step), so it no longer holds the whole model's step down; it
is updated every fine step (solver/kernels/subcycle.py) and its ramp takes one factor 0.8 per
cycle, whatever the cycle's length. The internal energy it holds when it dies is booked as
eroded energy by the audit.

Its nodes keep their mass (as in LS-DYNA and Radioss), except where a deformable projectile sheds
it (shed_eroded_mass): an eroded lead or jacket element is a fragment that flies off, and its mass
share left on the nodes it shared with the live remnant would ride on with the remnant (measured on
the V-MAX at 918 m/s: live elements 0.96 g, moving mass 1.7 g at 0.3 ms, at rest at 175.6 mm; shed,
1.02 g and 144.5 mm, session 9). There its share leaves those nodes, with the momentum and the
kinetic energy it carries (booked as eroded energy); a node no live element holds any more keeps
the share of its last element and flies on as a free fragment.
"""
import numba
import numpy as np

from solver.kernels.hex8 import FASTMATH
from solver.kernels.scratch import stack_array_8
from solver.materials.params import RHO0

ALIVE = 1.0
FIRST_RAMP = 0.8
RAMP = 0.8
DEAD_BELOW = 0.1


@numba.njit(inline="always", fastmath=FASTMATH, cache=True)
def next_alive_factor(alive, plastic_strain, critical_strain):
    """The element's stress factor for this cycle (1 alive, 0 dead, in between while failing)."""
    if alive >= ALIVE:
        if plastic_strain >= critical_strain:
            return FIRST_RAMP
        return ALIVE
    alive *= RAMP
    if alive < DEAD_BELOW:
        return 0.0
    return alive


@numba.njit(inline="always", fastmath=FASTMATH, cache=True)
def failing_element_time_step(dt_e, factor):
    """Stable time step of an element whose whole force is scaled by its stress factor (0 < factor <= 1).

    A failing element's forces are factor x its stress and bulk viscosity (its hourglass forces are
    off), so its stiffness and its viscous damping both scale by the factor while the nodal masses
    stay: its highest frequency falls by sqrt(factor), and the damped limit
    dt = L / (q + sqrt(q^2 + c^2)) (Belytschko, Liu & Moran 2000, eq. 6.3.24 with the bulk viscosity)
    holds with c and q both scaled by sqrt(factor), i.e. dt_e / sqrt(factor). The factor only falls
    during the ramp, so the step taken next is safe for the next cycle's smaller force too.
    Without it the cells crushed ahead of a fast nose, each failing over ~10 cycles, set the step
    of the whole model: 7N6 at 918 m/s, standard, first 80 us, every 2 us: the element setting the
    step was a failing one (factor 0.1-0.8, V/V0 0.7-0.9, up to 5.5 GPa) in 31 of 38 samples
    (session 19; README "Speed").

    The ramp still takes one factor RAMP per cycle, so with the longer cycles a dying cell fades over
    a little more time than when it set the step. Tried and dropped (session 21): a ramp of one RAMP
    per own live step spanned, which keeps its duration in time but kills a crushed cell (its live
    step short) within a cycle or two, the force shock the ramp is for: the graded hard case
    (graded_ar10 full, 7N6 at 918 m/s nose first, subcycled) then exited at 383 instead of 513 m/s
    with the tip 0.32 of a cell inside an intact axis cell. Session 19's reason for it, the
    subcycled quarter 7N6 and the full-model BB losing 4-6 % (before the contact's cap on held
    projectile pairs), no longer holds: their effect pairs pass without it."""
    if factor < ALIVE:
        return dt_e / np.sqrt(factor)
    return dt_e


@numba.njit(inline="always", fastmath=FASTMATH, cache=True)
def largest_principal_stress(sxx, syy, szz, sxy, syz, szx, pressure):
    """sigma_1 of the stress s - p I (s the deviator, p positive in compression).

    The deviator's eigenvalues are 2 sqrt(J2/3) cos(theta - 2 pi k / 3) with the Lode angle
    cos(3 theta) = (3 sqrt(3) / 2) J3 / J2^(3/2), theta in [0, pi/3]; the largest is k = 0
    (Nayak & Zienkiewicz 1972; Simo & Hughes 1998, section 3.6)."""
    j2 = 0.5 * (sxx * sxx + syy * syy + szz * szz) + sxy * sxy + syz * syz + szx * szx
    if j2 <= 0.0:
        return -pressure
    j3 = (sxx * (syy * szz - syz * syz) - sxy * (sxy * szz - syz * szx) + szx * (sxy * syz - syy * szx))
    r = 1.5 * np.sqrt(3.0) * j3 / (j2 * np.sqrt(j2))
    if r > 1.0:
        r = 1.0
    elif r < -1.0:
        r = -1.0
    theta = np.arccos(r) / 3.0
    return 2.0 * np.sqrt(j2 / 3.0) * np.cos(theta) - pressure


@numba.njit(inline="always", fastmath=FASTMATH, cache=True)
def cockcroft_latham_increment(sxx, syy, szz, sxy, syz, szx, pressure, d_plastic, critical_work):
    """dD = max(sigma_1, 0) d eps_p / W_c: the Cockcroft-Latham (1968) damage of one plastic step;
    the element fails when D reaches 1. Zero when the material has no such criterion
    (critical_work 0) or the step is elastic."""
    if critical_work <= 0.0 or d_plastic <= 0.0:
        return 0.0
    s1 = largest_principal_stress(sxx, syy, szz, sxy, syz, szx, pressure)
    if s1 <= 0.0:
        return 0.0
    return s1 * d_plastic / critical_work


@numba.njit(cache=True)
def shed_eroded_mass(elements, shed, alive, conn, material, mp, vol0, mass, v, node_slot_ptr, node_slots):
    """Take the lumped-mass share (rho0 V0 / 8) of every newly eroded element of `elements` off
    those of its nodes that a live element still holds (module docstring). shed[i] marks elements[i]
    as done. Returns (kinetic energy [J], mass [kg]) taken off."""
    kinetic = 0.0
    taken = 0.0
    for i in range(elements.shape[0]):
        e = elements[i]
        if shed[i] or alive[e] > 0.0:
            continue
        shed[i] = True
        share = mp[material[e], RHO0] * vol0[e] / 8.0
        for a in range(8):
            n = conn[e, a]
            held = False
            for k in range(node_slot_ptr[n], node_slot_ptr[n + 1]):
                if alive[node_slots[k] // 8] > 0.0:
                    held = True
                    break
            if held and mass[n] > share:       # the live elements' shares stay
                mass[n] -= share
                kinetic += 0.5 * share * (v[n, 0] * v[n, 0] + v[n, 1] * v[n, 1] + v[n, 2] * v[n, 2])
                taken += share
    return kinetic, taken


# the three edge neighbours of each hex corner, ordered so that the corner's Jacobian
# det[x_b - x_a, x_c - x_a, x_d - x_a] is positive in an undistorted element (Knupp 2000,
# "Achieving finite element mesh quality via optimization of the Jacobian matrix norm")
CORNER_NEIGHBOURS = np.array([[1, 3, 4], [2, 0, 5], [3, 1, 6], [0, 2, 7],
                              [7, 5, 0], [4, 6, 1], [5, 7, 2], [6, 4, 3]], dtype=np.int64)


CORNER_INVERSION = 0.0      # a corner Jacobian below -this x the mean corner Jacobian counts as inverted


@numba.njit(cache=True)
def corner_inverted(x, conn, e):
    """True when a corner Jacobian of hex e is not positive: a node pushed through the opposite
    side of its element. The one-point element does not see it -- its centroid volume stays
    positive and the mode is mostly hourglass, so neither the plastic strain nor the volume
    criterion fires -- which is how the pointed tip of a bullet pushing a single gel node ahead
    pierced a column of intact elements along the shot line (hard case short_block_exit: tip
    nodes 0.2-0.37 of an element deep inside elements with plastic strain 0.1-0.3)."""
    # (on the stack: the contact checks some hundreds to thousands of cells per pass, and an
    # np.empty here is a heap allocation each time, solver/kernels/scratch.py)
    dets = stack_array_8()
    total = 0.0
    for a in range(8):
        n0 = conn[e, a]
        n1 = conn[e, CORNER_NEIGHBOURS[a, 0]]; n2 = conn[e, CORNER_NEIGHBOURS[a, 1]]; n3 = conn[e, CORNER_NEIGHBOURS[a, 2]]
        ax = x[n1, 0] - x[n0, 0]; ay = x[n1, 1] - x[n0, 1]; az = x[n1, 2] - x[n0, 2]
        bx = x[n2, 0] - x[n0, 0]; by = x[n2, 1] - x[n0, 1]; bz = x[n2, 2] - x[n0, 2]
        cx = x[n3, 0] - x[n0, 0]; cy = x[n3, 1] - x[n0, 1]; cz = x[n3, 2] - x[n0, 2]
        det = ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx)
        dets[a] = det
        total += det
    for a in range(8):
        if not dets[a] > -CORNER_INVERSION * total / 8.0:
            return True
    return False
