"""Contact forces on the predicted configuration: a penalty of stiffness m_eff / dt^2 acting on
the penetration the pair would have at the END of the step, which is the kinematic contact of
Taylor & Flanagan (1989, "PRONTO 3D", SAND87-1912, section 5; LS-DYNA's constraint-method
contact works the same way).

Why: a penalty on the current penetration (k = alpha m / dt^2 on today's depth) acts one step
late. A fresh gel node at rest hit by a 918 m/s bullet is already 0.2-0.4 of an element deep
before any force acts, and the spring then throws it ahead at up to twice the bullet's speed
(an elastic collision), which is where the penetration gate of issues #3/#8 failed (0.26-0.74
of the element size) and where gel nodes flew ahead of the 7N6 tip. Here the nodes' free motion
over the step is predicted first (x* = x + dt (v + dt_avg f_int / m)), the pairs are searched on
x*, and each pair gets the force that puts its slave back on the face at the end of the step:
for one pair F = g* / (dt_new dt_avg (1/m_s + sum_a w_a^2 / m_a)) along the face normal, the
lumped-mass form of eq. 5.12 of the PRONTO report. The impact is then perfectly plastic, as a
gel surface that moves on with the bullet is; the kinetic energy it takes (1/2 m v^2 per gel
node brought up to speed) is booked as contact work in the energy audit.

Several pairs share nodes (a gel face pushed by four bullet nodes, a gel node that is both a
slave and a face node), so the forces are found by projected sweeps over the pairs (each force
>= 0: contact pushes, never pulls): damped Jacobi sweeps first, each pair updated from the same
state and divided by the most pairs any of its nodes is in, so that the answer does not depend
on the order of the pairs (sequential sweeps alone favoured the pairs visited first and pushed a
centred ball sideways in a full model: quarter-vs-full exit velocity +5.3 %, +4.0 % now), then a
few Gauss-Seidel sweeps for what the damped sweeps leave where many pairs share a node (Jacobi
alone left the short-block hard case 0.22 deep). The pairs are serial and in the fixed order
they were collected, so the result does not depend on the thread count. A rigid body's nodes take no displacement
in the sweeps (it is far heavier than the gel nodes it touches); the sum of the reactions goes
to the body through its nodes' forces. Constrained degrees of freedom (symmetry planes) take no
displacement either (_normal_compliance).

History per slave node (solver/contact/pairs.py state columns): a slave found behind a face
by more than its predicted approach over the step explains (a face just switched on by erosion,
a node coming back from beyond the depth limit, a jump to a deeper face) keeps that older
penetration as an offset that is not pushed out in one step -- that would fire the node out at
depth / dt, tens of km/s, creating energy -- but released at release_speed. The correction is
at most the approach: the pair ends the step at rest relative to the face (a perfectly plastic
impact), never bouncing.

A projectile node held that way for most of its depth (offset > HELD_DEPTH_SHARE of it) is inside
the element behind the face; its pair's force is capped at what the pair alone would need to stop
this step's approach (row 17, the cap). Without the cap such a pair pushed the face from inside,
against the other pass (the element's nodes held off the projectile's faces), and where the two
disagree -- coarse or warped gel faces straddling the bullet's surface -- the sweeps' forces grew to
1e5-1e6 N and threw gel nodes off at 1-3.4 km/s. Hard case oblique_45 (7N6 at 918 m/s, 45 degrees,
full block, where the shot line leaves the refined column for 3-4 mm cells; full-model figures):
the booked contact energy fell to -363 J against an initial 1437 J, i.e. the contact created a
quarter of the initial energy, which the balance cannot see (it counts contact work as an energy of
the system, as LS-DYNA counts sliding energy), and the balance error reached 2.9 %. Over steps
150-330 of that run without subcycling (half model) the held projectile pairs' forces did +1890 J
of work, the other projectile pairs -956 J, the target pairs +32 J. With the cap the contact only
takes energy (at least +2.3 J, 357 J at the exit) and the balance error is 0.25 % (session 20).
Dropping the held pairs instead (no force at all) did as well there but let the 7N6's tip into
live gel on the short-block hard case (0.32 of the element, gate 0.2) and slowed the 40 mm
quarter-model 7N6 from 849 to 812 m/s: the held pairs carry the nose's load through faces that
erosion exposes; only the part other pairs pile on them is cut.
"""
import numba
import numpy as np

from solver.contact.pairs import H_COUNTER, H_MEMORY, H_RELEASE, S_OFFSET, S_SCRATCH, S_STAMP

SWEEPS = 100                # most projected Jacobi sweeps per step
CLEANUP_SWEEPS = 4          # sequential sweeps after them
SWEEP_TOLERANCE = 1e-3      # stop when no pair's remaining penetration changed by this x its face size
HELD_DEPTH_SHARE = 0.5      # a projectile pair holding more of its depth than this as offset has its force capped


@numba.njit(inline="always", cache=True)
def predict_node(n, x, v, mass, constrained, element_forces_flat, node_slot_ptr, node_slots, f_ext,
                 dt_avg, dt_new, xp):
    """xp[n] = where node n goes this step without new contact forces (node_pass's update with
    the internal forces already computed by the element pass; constrained DOFs keep their
    velocity; a rigid body's node moves with the body's velocity of the last half step)."""
    bits = constrained[n]
    if bits & 8:
        xp[n, 0] = x[n, 0] + dt_new * v[n, 0]
        xp[n, 1] = x[n, 1] + dt_new * v[n, 1]
        xp[n, 2] = x[n, 2] + dt_new * v[n, 2]
        return
    fx = f_ext[n, 0]; fy = f_ext[n, 1]; fz = f_ext[n, 2]
    for k in range(node_slot_ptr[n], node_slot_ptr[n + 1]):
        slot = node_slots[k]
        fx += element_forces_flat[slot, 0]
        fy += element_forces_flat[slot, 1]
        fz += element_forces_flat[slot, 2]
    scale = dt_avg / mass[n]
    vx = v[n, 0] if bits & 1 else v[n, 0] + scale * fx
    vy = v[n, 1] if bits & 2 else v[n, 1] + scale * fy
    vz = v[n, 2] if bits & 4 else v[n, 2] + scale * fz
    xp[n, 0] = x[n, 0] + dt_new * vx
    xp[n, 1] = x[n, 1] + dt_new * vy
    xp[n, 2] = x[n, 2] + dt_new * vz


@numba.njit(inline="always", cache=True)
def _normal_compliance(n, nx, ny, nz, mass, constrained):
    """Displacement of node n along the normal (nx, ny, nz) per unit force and per dt_new dt_avg:
    0 for a rigid body's node, (sum of n_d^2 over its free DOFs) / m otherwise. On a symmetry
    plane this is what makes a quarter model behave as the full one: there the node (of half the
    full model's mass) is pushed by the pair and its mirror image, whose components across the
    plane cancel and whose in-plane ones add, 2 n_in^2 / m = n_in^2 / (m / 2)."""
    bits = constrained[n]
    if bits & 8:
        return 0.0
    c = 0.0
    if not bits & 1:
        c += nx * nx
    if not bits & 2:
        c += ny * ny
    if not bits & 4:
        c += nz * nz
    return c / mass[n]


@numba.njit(inline="always", cache=True)
def _move(n, amount, nx, ny, nz, mass, constrained, disp):
    """disp[n] += amount * n / m on the free DOFs of node n (amount = force x dt_new dt_avg)."""
    bits = constrained[n]
    if bits & 8:
        return
    s = amount / mass[n]
    if not bits & 1:
        disp[n, 0] += s * nx
    if not bits & 2:
        disp[n, 1] += s * ny
    if not bits & 4:
        disp[n, 2] += s * nz


@numba.njit(inline="always", cache=True)
def _separation_gained(row, s, f, nx, ny, nz, face_nodes, disp):
    """How far the sweeps' displacements so far have moved slave s out of its face f along the
    normal (slave's displacement minus the weighted face point's)."""
    gained = disp[s, 0] * nx + disp[s, 1] * ny + disp[s, 2] * nz
    for m in range(4):
        a = face_nodes[f, m]
        gained -= row[2 + m] * (disp[a, 0] * nx + disp[a, 1] * ny + disp[a, 2] * nz)
    return gained


@numba.njit(cache=True)
def solve_pairs(x, xp, v, mass, constrained, face_nodes, pairs, n_pairs, n_projectile_pairs, friction,
                dt_old, dt_new, state, disp, f_ext, touched, n_touched, touched_flag, stats):
    """Contact forces of the pairs collected on the predicted configuration xp (columns of a
    pair row: pairs.N_PAIR_COLUMNS); adds them to f_ext and lists the loaded nodes in touched.
    Returns the new n_touched. stats[1] gets the worst remaining end-of-step penetration of a
    projectile node (pairs[:n_projectile_pairs]) over its face size."""
    hdr = state.shape[0] - 1
    state[hdr, H_COUNTER] += 1.0
    step = state[hdr, H_COUNTER]
    release = state[hdr, H_RELEASE]
    memory = state[hdr, H_MEMORY]
    dt_avg = 0.5 * (dt_old + dt_new)
    coef = dt_new * dt_avg
    # ---- the penetration each pair must lose this step (its older part excepted) and its compliance
    for i in range(n_pairs):
        row = pairs[i]
        s = int(row[0]); f = int(row[1])
        nx = row[7]; ny = row[8]; nz = row[9]
        depth = row[6]
        # predicted approach over the step: how much of the depth this step's motion accounts for
        approach = -((xp[s, 0] - x[s, 0]) * nx + (xp[s, 1] - x[s, 1]) * ny + (xp[s, 2] - x[s, 2]) * nz)
        compliance = _normal_compliance(s, nx, ny, nz, mass, constrained)
        for m in range(4):
            a = face_nodes[f, m]
            w = row[2 + m]
            approach += w * ((xp[a, 0] - x[a, 0]) * nx + (xp[a, 1] - x[a, 1]) * ny + (xp[a, 2] - x[a, 2]) * nz)
            compliance += w * w * _normal_compliance(a, nx, ny, nz, mass, constrained)
        # the correction never exceeds what this step's approach explains (plus the release): a
        # node found deeper -- a face just switched on, a jump to a deeper face, a folded face --
        # keeps the rest as offset instead of being fired out of it
        offset = max(0.0, depth - max(approach, 0.0) - release * dt_new)
        if step - state[s, S_STAMP] <= memory:          # contact goes on: its offset only shrinks
            offset = max(offset, min(state[s, S_OFFSET] - release * dt_new, depth))
        state[s, S_OFFSET] = offset
        state[s, S_STAMP] = step
        row[13] = offset
        row[14] = 0.0                                   # force (the sweeps' unknown)
        row[12] = compliance * coef                     # (the master-rigid flag is not needed past here)
        row[17] = 1e300                                 # most force the sweeps may give the pair
        if i < n_projectile_pairs and offset > HELD_DEPTH_SHARE * depth and row[12] > 0.0:
            # a projectile node inside the element behind the face: no more than it needs alone
            # to stop this step's approach (module text)
            row[17] = max(depth - offset, 0.0) / row[12]
    # ---- projected Jacobi sweeps on the pairs' end-of-step penetrations: every pair's update
    # from the same state, so that the result does not depend on the pairs' order (a sequential,
    # Gauss-Seidel sweep favours the pairs it visits first and pushed a centred ball sideways in
    # a full model); each update is divided by the most pairs any of its nodes is in, so that
    # the pairs sharing a node do not over-correct it together
    for i in range(n_pairs):
        row = pairs[i]
        s = int(row[0]); f = int(row[1])
        state[s, S_SCRATCH] += 1.0
        for m in range(4):
            state[face_nodes[f, m], S_SCRATCH] += 1.0
    for i in range(n_pairs):
        row = pairs[i]
        s = int(row[0]); f = int(row[1])
        most = state[s, S_SCRATCH]
        for m in range(4):
            most = max(most, state[face_nodes[f, m], S_SCRATCH])
        row[15] = 1.0 / most
    for sweep in range(SWEEPS):
        worst = 0.0
        for i in range(n_pairs):
            row = pairs[i]
            row[16] = 0.0
            if row[12] <= 0.0:
                continue
            s = int(row[0]); f = int(row[1])
            nx = row[7]; ny = row[8]; nz = row[9]
            gained = _separation_gained(row, s, f, nx, ny, nz, face_nodes, disp)
            remaining = row[6] - row[13] - gained
            force = min(max(0.0, row[14] + row[15] * remaining / row[12]), row[17])
            row[16] = force - row[14]
            worst = max(worst, abs(row[16]) * row[12] / row[11])
        for i in range(n_pairs):
            row = pairs[i]
            if row[16] == 0.0:
                continue
            s = int(row[0]); f = int(row[1])
            nx = row[7]; ny = row[8]; nz = row[9]
            row[14] += row[16]
            amount = row[16] * coef
            _move(s, amount, nx, ny, nz, mass, constrained, disp)
            for m in range(4):
                _move(face_nodes[f, m], -row[2 + m] * amount, nx, ny, nz, mass, constrained, disp)
        if worst < SWEEP_TOLERANCE:
            break
    # then a few sequential (Gauss-Seidel) sweeps for what the damped Jacobi sweeps leave where
    # many pairs share nodes (the pointed tip pushing one gel node); they start from the
    # order-independent solution, so little depends on the order here
    for sweep in range(CLEANUP_SWEEPS):
        for i in range(n_pairs):
            row = pairs[i]
            if row[12] <= 0.0:
                continue
            s = int(row[0]); f = int(row[1])
            nx = row[7]; ny = row[8]; nz = row[9]
            gained = _separation_gained(row, s, f, nx, ny, nz, face_nodes, disp)
            remaining = row[6] - row[13] - gained
            force = min(max(0.0, row[14] + remaining / row[12]), row[17])
            change = force - row[14]
            if change == 0.0:
                continue
            row[14] = force
            amount = change * coef
            _move(s, amount, nx, ny, nz, mass, constrained, disp)
            for m in range(4):
                _move(face_nodes[f, m], -row[2 + m] * amount, nx, ny, nz, mass, constrained, disp)
    for i in range(n_pairs):
        row = pairs[i]
        state[int(row[0]), S_SCRATCH] = 0.0
        for m in range(4):
            state[face_nodes[int(row[1]), m], S_SCRATCH] = 0.0
    # ---- what is left, the forces (with Coulomb friction on the relative tangential velocity)
    for i in range(n_pairs):
        row = pairs[i]
        s = int(row[0]); f = int(row[1])
        nx = row[7]; ny = row[8]; nz = row[9]
        if i < n_projectile_pairs:
            gained = _separation_gained(row, s, f, nx, ny, nz, face_nodes, disp)
            stats[1] = max(stats[1], (row[6] - gained) / row[11])
        force = row[14]
        fx = force * nx; fy = force * ny; fz = force * nz
        if friction > 0.0 and force > 0.0:
            vfx = 0.0; vfy = 0.0; vfz = 0.0
            for m in range(4):
                a = face_nodes[f, m]
                vfx += row[2 + m] * v[a, 0]; vfy += row[2 + m] * v[a, 1]; vfz += row[2 + m] * v[a, 2]
            rvx = v[s, 0] - vfx; rvy = v[s, 1] - vfy; rvz = v[s, 2] - vfz
            rn = rvx * nx + rvy * ny + rvz * nz
            tx = rvx - rn * nx; ty = rvy - rn * ny; tz = rvz - rn * nz
            vt = np.sqrt(tx * tx + ty * ty + tz * tz)
            if vt > 0.0:
                ft = min(friction * force, row[10] * vt / dt_avg)
                fx -= ft * tx / vt; fy -= ft * ty / vt; fz -= ft * tz / vt
        if touched_flag[s] == 0:
            touched_flag[s] = 1; touched[n_touched] = s; n_touched += 1
        f_ext[s, 0] += fx; f_ext[s, 1] += fy; f_ext[s, 2] += fz
        for m in range(4):
            a = face_nodes[f, m]
            w = row[2 + m]
            if touched_flag[a] == 0:
                touched_flag[a] = 1; touched[n_touched] = a; n_touched += 1
            f_ext[a, 0] -= w * fx; f_ext[a, 1] -= w * fy; f_ext[a, 2] -= w * fz
        stats[2] += 1.0
    for i in range(n_pairs):
        row = pairs[i]
        s = int(row[0])
        disp[s, 0] = 0.0; disp[s, 1] = 0.0; disp[s, 2] = 0.0
        for m in range(4):
            a = face_nodes[int(row[1]), m]
            disp[a, 0] = 0.0; disp[a, 1] = 0.0; disp[a, 2] = 0.0
    return n_touched
