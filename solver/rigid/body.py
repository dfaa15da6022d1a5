"""A 6-DOF rigid projectile: translation of the centre of mass and rotation, driven by the
contact forces on its nodes.

Mass and inertia come from the lumped nodal masses of its mesh (the same masses the energy
audit uses, so kinetic energy is booked consistently). The update is leapfrog like the nodes:
velocity and angular momentum at half steps, pose at full steps. Angular momentum is
integrated in the world frame (dL/dt = torque) and the rotation by the exact exponential of
omega*dt (Rodrigues), so a torque-free spinning bullet keeps its angular momentum exactly and
precesses correctly (gyroscopic stability of a spinning bullet matters for yaw).

state layout (float64, 25): 0-2 centre of mass X, 3-11 rotation R (row-major, body -> world),
12-14 velocity V, 15-17 angular momentum L (world), 18 mass, 19-21 reserved, 22-24 omega.
"""
import numba
import numpy as np

N_STATE = 25
POS, ROT, VEL, ANG, MASS, OMEGA = 0, 3, 12, 15, 18, 22


def rigid_state(nodes_x: np.ndarray, node_mass: np.ndarray, velocity, omega_world) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(state, offsets r0 in the body frame (n,3), inverse body inertia (3,3))."""
    m = node_mass.sum()
    com = (node_mass[:, None] * nodes_x).sum(axis=0) / m
    r = nodes_x - com
    inertia = (node_mass[:, None, None] * ((r * r).sum(axis=1)[:, None, None] * np.eye(3)
                                          - r[:, :, None] * r[:, None, :])).sum(axis=0)
    state = np.zeros(N_STATE)
    state[POS:POS + 3] = com
    state[ROT:ROT + 9] = np.eye(3).ravel()
    state[VEL:VEL + 3] = velocity
    state[ANG:ANG + 3] = inertia @ np.asarray(omega_world, dtype=float)
    state[MASS] = m
    state[OMEGA:OMEGA + 3] = omega_world
    return state, np.ascontiguousarray(r), np.linalg.inv(inertia)


@numba.njit(cache=True)
def _matmul(A, B):
    C = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            C[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]
    return C


@numba.njit(cache=True)
def _world_omega(R, inv_inertia_body, L):
    """omega = R I_body^-1 R^T L"""
    Lb = np.zeros(3)
    for i in range(3):
        Lb[i] = R[0, i] * L[0] + R[1, i] * L[1] + R[2, i] * L[2]
    wb = np.zeros(3)
    for i in range(3):
        wb[i] = inv_inertia_body[i, 0] * Lb[0] + inv_inertia_body[i, 1] * Lb[1] + inv_inertia_body[i, 2] * Lb[2]
    w = np.zeros(3)
    for i in range(3):
        w[i] = R[i, 0] * wb[0] + R[i, 1] * wb[1] + R[i, 2] * wb[2]
    return w


@numba.njit(cache=True)
def rigid_update(state, inv_inertia_body, offsets, nodes, dof_mask, x, v, f_ext, dt_old, dt_new):
    """Advance the body by one step from the contact forces f_ext on its nodes; writes the
    nodes' positions x_{n+1} and velocities v_{n+1/2}. Returns the kinetic energy at t_n.
    dof_mask (6,) switches off the translations / rotations a symmetry plane forbids."""
    px = state[0]; py = state[1]; pz = state[2]
    fx = 0.0; fy = 0.0; fz = 0.0
    tx = 0.0; ty = 0.0; tz = 0.0
    for i in range(nodes.shape[0]):
        n = nodes[i]
        gx = f_ext[n, 0]; gy = f_ext[n, 1]; gz = f_ext[n, 2]
        if gx == 0.0 and gy == 0.0 and gz == 0.0:
            continue
        rx = x[n, 0] - px; ry = x[n, 1] - py; rz = x[n, 2] - pz
        fx += gx; fy += gy; fz += gz
        tx += ry * gz - rz * gy; ty += rz * gx - rx * gz; tz += rx * gy - ry * gx
    # symmetric models: only the motions the symmetry planes allow
    fx *= dof_mask[0]; fy *= dof_mask[1]; fz *= dof_mask[2]
    tx *= dof_mask[3]; ty *= dof_mask[4]; tz *= dof_mask[5]
    m = state[18]
    dth = 0.5 * (dt_old + dt_new)
    v_old = state[12:15].copy()
    omega_old = state[22:25].copy()
    L_old = state[15:18].copy()
    state[12] += dth * fx / m; state[13] += dth * fy / m; state[14] += dth * fz / m
    state[15] += dth * tx; state[16] += dth * ty; state[17] += dth * tz
    R = state[3:12].reshape((3, 3))
    omega = _world_omega(R, inv_inertia_body, state[15:18])
    state[22:25] = omega
    # kinetic energy at t_n from the averaged half-step values
    va = 0.5 * (v_old + state[12:15])
    wa = 0.5 * (omega_old + omega)
    La = 0.5 * (L_old + state[15:18])
    kinetic = 0.5 * m * (va[0] ** 2 + va[1] ** 2 + va[2] ** 2) + 0.5 * (wa[0] * La[0] + wa[1] * La[1] + wa[2] * La[2])
    # pose update: X += dt V, R <- exp([omega] dt) R
    state[0] += dt_new * state[12]; state[1] += dt_new * state[13]; state[2] += dt_new * state[14]
    angle = np.sqrt(omega[0] ** 2 + omega[1] ** 2 + omega[2] ** 2) * dt_new
    if angle > 0.0:
        kx = omega[0] * dt_new / angle; ky = omega[1] * dt_new / angle; kz = omega[2] * dt_new / angle
        K = np.array([[0.0, -kz, ky], [kz, 0.0, -kx], [-ky, kx, 0.0]])
        dR = np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * _matmul(K, K)
        state[3:12] = _matmul(dR, R).ravel()
    Rn = state[3:12].reshape((3, 3))
    for i in range(nodes.shape[0]):
        n = nodes[i]
        r0x = offsets[i, 0]; r0y = offsets[i, 1]; r0z = offsets[i, 2]
        rx = Rn[0, 0] * r0x + Rn[0, 1] * r0y + Rn[0, 2] * r0z
        ry = Rn[1, 0] * r0x + Rn[1, 1] * r0y + Rn[1, 2] * r0z
        rz = Rn[2, 0] * r0x + Rn[2, 1] * r0y + Rn[2, 2] * r0z
        x[n, 0] = state[0] + rx; x[n, 1] = state[1] + ry; x[n, 2] = state[2] + rz
        # half-step velocity of the material point: V + omega x r (r at mid-step ~ rotated r)
        v[n, 0] = state[12] + omega[1] * rz - omega[2] * ry
        v[n, 1] = state[13] + omega[2] * rx - omega[0] * rz
        v[n, 2] = state[14] + omega[0] * ry - omega[1] * rx
    return kinetic
