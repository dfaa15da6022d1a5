"""Geometry of the 8-node hexahedron with one-point integration.

Flanagan & Belytschko 1981 ("A uniform strain hexahedron and quadrilateral with orthogonal
hourglass control", IJNME 17): the gradient vectors b_a = dV/dx_a of the element volume with
respect to its node coordinates give the exact volume V = sum_a x_a b_xa and the mean velocity
gradient L = (1/V) sum_a v_a (x) b_a; the gamma vectors used for hourglass control are
orthogonal to every linear field, so a uniform strain field produces no hourglass force.
Node order as VTK_HEXAHEDRON / LS-DYNA (0-3 bottom counter-clockwise, 4-7 above them).
"""
import numpy as np
import numba

from solver.kernels.scratch import stack_array_3x3, stack_array_3x8

# FB hourglass base vectors h_1..h_4 (the non-linear modes of the trilinear element). The kernels
# use them through _mode_dots and _spread_modes, written out from this table (the tests check them).
HOURGLASS_BASE = np.array([
    [1, 1, -1, -1, -1, -1, 1, 1],
    [1, -1, -1, 1, -1, 1, 1, -1],
    [1, -1, 1, -1, 1, -1, 1, -1],
    [-1, 1, -1, 1, 1, -1, 1, -1]], dtype=np.float64)

FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}   # no 'nnan'/'ninf': the watchdog needs NaN checks
# The small helpers below (_fb, _face_cross2, _larger) are plain njit functions that LLVM inlines;
# numba-level inline="always" at their ~50 call sites gave the same code but took the cold compile of
# the cycle from 30 s to 48 s. The hourglass rows (_mode_row, _mode_dots, _spread_modes) are
# inline="always": LLVM kept _mode_row a call (~20 scalars and 5 arrays each, three calls per
# element); inlined, the full cycle took 0.87-0.96 of the time at 1 thread and 0.55-0.98 at 2
# (`woundsim bench kernel`, 100k elements, 4 interleaved pairs each, session 12; the warm-up compile
# stayed at 200 s).


@numba.njit(fastmath=FASTMATH, cache=True)
def _fb(y2, y3, y4, y5, y6, y8, z2, z3, z4, z5, z6, z8):
    return (y2 * ((z6 - z3) - (z4 - z5)) + y3 * (z2 - z4) + y4 * ((z3 - z8) - (z5 - z2))
            + y5 * ((z8 - z6) - (z2 - z4)) + y6 * (z5 - z2) + y8 * (z4 - z5)) * (1.0 / 12.0)


@numba.njit(inline="always", fastmath=FASTMATH, cache=True)
def volume_gradients(xe, b):
    """b[i, a] = dV/dx_ia for the element with node coordinates xe[i, a]; returns V.

    FB 1981 Appendix: b_x of node a is _fb of the y and z coordinates of the nodes that play the
    roles of FB's nodes 2, 3, 4, 5, 6, 8 for node a; b_y and b_z follow by the cyclic change
    (y, z) -> (z, x) -> (x, y). Node a's six nodes (0-based) are
        0: 1 2 3 4 5 7   1: 2 3 0 5 6 4   2: 3 0 1 6 7 5   3: 0 1 2 7 4 6
        4: 7 6 5 0 3 1   5: 4 7 6 1 0 2   6: 5 4 7 2 1 3   7: 6 5 4 3 2 0
    The 24 lines are written out with constant indices (printed from that table by a one-off
    loop) so that LLVM sees constant offsets and keeps the coordinates in registers; the
    table-driven loop it replaces read the permutation from memory for every term.
    tests/unit/test_kernel_hex8.py checks them against the table form and a 2x2x2 Gauss integral.
    """
    b[0, 0] = _fb(xe[1, 1], xe[1, 2], xe[1, 3], xe[1, 4], xe[1, 5], xe[1, 7],
                  xe[2, 1], xe[2, 2], xe[2, 3], xe[2, 4], xe[2, 5], xe[2, 7])
    b[1, 0] = _fb(xe[2, 1], xe[2, 2], xe[2, 3], xe[2, 4], xe[2, 5], xe[2, 7],
                  xe[0, 1], xe[0, 2], xe[0, 3], xe[0, 4], xe[0, 5], xe[0, 7])
    b[2, 0] = _fb(xe[0, 1], xe[0, 2], xe[0, 3], xe[0, 4], xe[0, 5], xe[0, 7],
                  xe[1, 1], xe[1, 2], xe[1, 3], xe[1, 4], xe[1, 5], xe[1, 7])
    b[0, 1] = _fb(xe[1, 2], xe[1, 3], xe[1, 0], xe[1, 5], xe[1, 6], xe[1, 4],
                  xe[2, 2], xe[2, 3], xe[2, 0], xe[2, 5], xe[2, 6], xe[2, 4])
    b[1, 1] = _fb(xe[2, 2], xe[2, 3], xe[2, 0], xe[2, 5], xe[2, 6], xe[2, 4],
                  xe[0, 2], xe[0, 3], xe[0, 0], xe[0, 5], xe[0, 6], xe[0, 4])
    b[2, 1] = _fb(xe[0, 2], xe[0, 3], xe[0, 0], xe[0, 5], xe[0, 6], xe[0, 4],
                  xe[1, 2], xe[1, 3], xe[1, 0], xe[1, 5], xe[1, 6], xe[1, 4])
    b[0, 2] = _fb(xe[1, 3], xe[1, 0], xe[1, 1], xe[1, 6], xe[1, 7], xe[1, 5],
                  xe[2, 3], xe[2, 0], xe[2, 1], xe[2, 6], xe[2, 7], xe[2, 5])
    b[1, 2] = _fb(xe[2, 3], xe[2, 0], xe[2, 1], xe[2, 6], xe[2, 7], xe[2, 5],
                  xe[0, 3], xe[0, 0], xe[0, 1], xe[0, 6], xe[0, 7], xe[0, 5])
    b[2, 2] = _fb(xe[0, 3], xe[0, 0], xe[0, 1], xe[0, 6], xe[0, 7], xe[0, 5],
                  xe[1, 3], xe[1, 0], xe[1, 1], xe[1, 6], xe[1, 7], xe[1, 5])
    b[0, 3] = _fb(xe[1, 0], xe[1, 1], xe[1, 2], xe[1, 7], xe[1, 4], xe[1, 6],
                  xe[2, 0], xe[2, 1], xe[2, 2], xe[2, 7], xe[2, 4], xe[2, 6])
    b[1, 3] = _fb(xe[2, 0], xe[2, 1], xe[2, 2], xe[2, 7], xe[2, 4], xe[2, 6],
                  xe[0, 0], xe[0, 1], xe[0, 2], xe[0, 7], xe[0, 4], xe[0, 6])
    b[2, 3] = _fb(xe[0, 0], xe[0, 1], xe[0, 2], xe[0, 7], xe[0, 4], xe[0, 6],
                  xe[1, 0], xe[1, 1], xe[1, 2], xe[1, 7], xe[1, 4], xe[1, 6])
    b[0, 4] = _fb(xe[1, 7], xe[1, 6], xe[1, 5], xe[1, 0], xe[1, 3], xe[1, 1],
                  xe[2, 7], xe[2, 6], xe[2, 5], xe[2, 0], xe[2, 3], xe[2, 1])
    b[1, 4] = _fb(xe[2, 7], xe[2, 6], xe[2, 5], xe[2, 0], xe[2, 3], xe[2, 1],
                  xe[0, 7], xe[0, 6], xe[0, 5], xe[0, 0], xe[0, 3], xe[0, 1])
    b[2, 4] = _fb(xe[0, 7], xe[0, 6], xe[0, 5], xe[0, 0], xe[0, 3], xe[0, 1],
                  xe[1, 7], xe[1, 6], xe[1, 5], xe[1, 0], xe[1, 3], xe[1, 1])
    b[0, 5] = _fb(xe[1, 4], xe[1, 7], xe[1, 6], xe[1, 1], xe[1, 0], xe[1, 2],
                  xe[2, 4], xe[2, 7], xe[2, 6], xe[2, 1], xe[2, 0], xe[2, 2])
    b[1, 5] = _fb(xe[2, 4], xe[2, 7], xe[2, 6], xe[2, 1], xe[2, 0], xe[2, 2],
                  xe[0, 4], xe[0, 7], xe[0, 6], xe[0, 1], xe[0, 0], xe[0, 2])
    b[2, 5] = _fb(xe[0, 4], xe[0, 7], xe[0, 6], xe[0, 1], xe[0, 0], xe[0, 2],
                  xe[1, 4], xe[1, 7], xe[1, 6], xe[1, 1], xe[1, 0], xe[1, 2])
    b[0, 6] = _fb(xe[1, 5], xe[1, 4], xe[1, 7], xe[1, 2], xe[1, 1], xe[1, 3],
                  xe[2, 5], xe[2, 4], xe[2, 7], xe[2, 2], xe[2, 1], xe[2, 3])
    b[1, 6] = _fb(xe[2, 5], xe[2, 4], xe[2, 7], xe[2, 2], xe[2, 1], xe[2, 3],
                  xe[0, 5], xe[0, 4], xe[0, 7], xe[0, 2], xe[0, 1], xe[0, 3])
    b[2, 6] = _fb(xe[0, 5], xe[0, 4], xe[0, 7], xe[0, 2], xe[0, 1], xe[0, 3],
                  xe[1, 5], xe[1, 4], xe[1, 7], xe[1, 2], xe[1, 1], xe[1, 3])
    b[0, 7] = _fb(xe[1, 6], xe[1, 5], xe[1, 4], xe[1, 3], xe[1, 2], xe[1, 0],
                  xe[2, 6], xe[2, 5], xe[2, 4], xe[2, 3], xe[2, 2], xe[2, 0])
    b[1, 7] = _fb(xe[2, 6], xe[2, 5], xe[2, 4], xe[2, 3], xe[2, 2], xe[2, 0],
                  xe[0, 6], xe[0, 5], xe[0, 4], xe[0, 3], xe[0, 2], xe[0, 0])
    b[2, 7] = _fb(xe[0, 6], xe[0, 5], xe[0, 4], xe[0, 3], xe[0, 2], xe[0, 0],
                  xe[1, 6], xe[1, 5], xe[1, 4], xe[1, 3], xe[1, 2], xe[1, 0])
    return (xe[0, 0] * b[0, 0] + xe[0, 1] * b[0, 1] + xe[0, 2] * b[0, 2] + xe[0, 3] * b[0, 3]
            + xe[0, 4] * b[0, 4] + xe[0, 5] * b[0, 5] + xe[0, 6] * b[0, 6] + xe[0, 7] * b[0, 7])


@numba.njit(fastmath=FASTMATH, cache=True)
def _face_cross2(xe, n0, n1, n2, n3):
    """|d1 x d2|^2 for the face n0 n1 n2 n3 with diagonals d1 = x2 - x0, d2 = x3 - x1 (= 4 area^2)."""
    d1x = xe[0, n2] - xe[0, n0]; d1y = xe[1, n2] - xe[1, n0]; d1z = xe[2, n2] - xe[2, n0]
    d2x = xe[0, n3] - xe[0, n1]; d2y = xe[1, n3] - xe[1, n1]; d2z = xe[2, n3] - xe[2, n1]
    cx = d1y * d2z - d1z * d2y; cy = d1z * d2x - d1x * d2z; cz = d1x * d2y - d1y * d2x
    return cx * cx + cy * cy + cz * cz


@numba.njit(fastmath=FASTMATH, cache=True)
def _larger(a, b):
    return a if a > b else b


@numba.njit(inline="always", fastmath=FASTMATH, cache=True)
def characteristic_length(xe, volume):
    """L = V / largest face area (LS-DYNA and Radioss sdlen3: for a brick its smallest height).
    The face area is half the norm of the cross product of its diagonals. The six faces are
    written out (constant indices keep the coordinates in registers)."""
    max_cross2 = _larger(_larger(_larger(_face_cross2(xe, 0, 1, 2, 3), _face_cross2(xe, 4, 5, 6, 7)),
                                 _larger(_face_cross2(xe, 0, 1, 5, 4), _face_cross2(xe, 1, 2, 6, 5))),
                         _larger(_face_cross2(xe, 2, 3, 7, 6), _face_cross2(xe, 3, 0, 4, 7)))
    return 2.0 * volume / np.sqrt(max_cross2)


@numba.njit(inline="always", fastmath=FASTMATH, cache=True)
def _mode_dots(w, i):
    """(h_m . w[i, :]) for the four hourglass modes, summed by pairs of nodes (17 adds, not 28)."""
    p01 = w[i, 0] + w[i, 1]; p23 = w[i, 2] + w[i, 3]; p45 = w[i, 4] + w[i, 5]; p67 = w[i, 6] + w[i, 7]
    m01 = w[i, 0] - w[i, 1]; m23 = w[i, 2] - w[i, 3]; m45 = w[i, 4] - w[i, 5]; m67 = w[i, 6] - w[i, 7]
    return ((p01 - p23) + (p67 - p45),      # h_1 = + + - - - - + +
            (m01 - m23) + (m67 - m45),      # h_2 = + - - + - + + -
            (m01 + m23) + (m45 + m67),      # h_3 = + - + - + - + -
            (m45 + m67) - (m01 + m23))      # h_4 = - + - + + - + -


@numba.njit(inline="always", fastmath=FASTMATH, cache=True)
def _spread_modes(g, i, q0, q1, q2, q3):
    """g[i, a] = sum_m q_m h_ma (the transpose of _mode_dots)."""
    s = q0 + q1; d = q0 - q1; t = q2 + q3; u = q2 - q3
    g[i, 0] = s + u; g[i, 1] = d - u; g[i, 2] = u - s; g[i, 3] = -(d + u)
    g[i, 4] = t - s; g[i, 5] = -(d + t); g[i, 6] = s + t; g[i, 7] = d - t


@numba.njit(inline="always", fastmath=FASTMATH, cache=True)
def _mode_row(ve, i, L, coefficient, spring_dt, P, g, X00, X01, X02, X10, X11, X12, X20, X21, X22, X30, X31, X32,
              previous, e):
    """Velocity row i of viscous_hourglass: q_mi, then P[i, :] and g[i, :]. previous[e, 4i+m]
    holds the mode force of the last cycle and is replaced by this cycle's; with spring_dt > 0,
    previous[e, 12 + 4i+m] holds the spring force of the stiffness form (already rotated to this
    cycle) and grows by spring_dt q_mi. Returns (sum_m q_mi^2, sum_m previous_mi q_mi,
    sum_m spring_mi q_mi)."""
    h0, h1, h2, h3 = _mode_dots(ve, i)
    Li0 = L[i, 0]; Li1 = L[i, 1]; Li2 = L[i, 2]
    q0 = h0 - (X00 * Li0 + X01 * Li1 + X02 * Li2)
    q1 = h1 - (X10 * Li0 + X11 * Li1 + X12 * Li2)
    q2 = h2 - (X20 * Li0 + X21 * Li1 + X22 * Li2)
    q3 = h3 - (X30 * Li0 + X31 * Li1 + X32 * Li2)
    c0 = coefficient * q0; c1 = coefficient * q1; c2 = coefficient * q2; c3 = coefficient * q3
    k = 4 * i
    spring_power = 0.0
    if spring_dt > 0.0:
        s0 = previous[e, 12 + k] + spring_dt * q0; s1 = previous[e, 13 + k] + spring_dt * q1
        s2 = previous[e, 14 + k] + spring_dt * q2; s3 = previous[e, 15 + k] + spring_dt * q3
        previous[e, 12 + k] = s0; previous[e, 13 + k] = s1; previous[e, 14 + k] = s2; previous[e, 15 + k] = s3
        spring_power = s0 * q0 + s1 * q1 + s2 * q2 + s3 * q3
        c0 += s0; c1 += s1; c2 += s2; c3 += s3
    cross = previous[e, k] * q0 + previous[e, k + 1] * q1 + previous[e, k + 2] * q2 + previous[e, k + 3] * q3
    previous[e, k] = c0; previous[e, k + 1] = c1; previous[e, k + 2] = c2; previous[e, k + 3] = c3
    P[i, 0] = c0 * X00 + c1 * X10 + c2 * X20 + c3 * X30
    P[i, 1] = c0 * X01 + c1 * X11 + c2 * X21 + c3 * X31
    P[i, 2] = c0 * X02 + c1 * X12 + c2 * X22 + c3 * X32
    _spread_modes(g, i, c0, c1, c2, c3)
    return q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3, cross, spring_power


@numba.njit(fastmath=FASTMATH, cache=True)
def rotate_hourglass_springs(previous, e, R00, R01, R02, R10, R11, R12, R20, R21, R22):
    """Turn the stored spring forces of the stiffness form with the element (Q_m <- R Q_m for each
    mode m; R the incremental rotation of the stress update), so that a rigid rotation of a
    loaded element neither creates nor loses hourglass force (objectivity)."""
    for m in range(4):
        a = previous[e, 12 + m]; b = previous[e, 16 + m]; c = previous[e, 20 + m]
        previous[e, 12 + m] = R00 * a + R01 * b + R02 * c
        previous[e, 16 + m] = R10 * a + R11 * b + R12 * c
        previous[e, 20 + m] = R20 * a + R21 * b + R22 * c


@numba.njit(fastmath=FASTMATH, cache=True)
def hourglass_spring_stiffness(b, volume, shear_modulus, scale):
    """Stiffness k [N/m] of each hourglass mode in the stiffness form: scale x the deviatoric
    stiffness of the fully integrated hex for an isochoric hourglass mode,
        k = scale * 2G * sum_aj b_aj^2 / (64 V)
    For a cube of side h this is 0.047 G h; the 2x2x2-integrated element (hex8_selective, elastic)
    gives 4/3/32 = 0.042 G h for the pure-shear mode-direction pairs of h_1..h_3 (h_1 along x, ...),
    14/9/32 = 0.049 G h for the other six, and 0.023 G h for h_4. This is the FB 1981 stiffness
    form, kappa 2 mu b.b / V, with the normalisation of the mode vectors (sum_a h_a^2 = 8) folded in.
    tests/unit/test_hourglass_stiffness.py holds it against hex8_selective."""
    bb = 0.0
    for j in range(3):
        for a in range(8):
            bb += b[j, a] * b[j, a]
    return scale * 2.0 * shear_modulus * bb / (64.0 * volume)


@numba.njit(inline="always", fastmath=FASTMATH, cache=True)
def viscous_hourglass(xe, ve, L, coefficient, spring_dt, P, g, previous, e):
    """Flanagan-Belytschko viscous hourglass (FB 1981 eq. 3.19-3.21) without forming gamma.

    With gamma_ma = h_ma - (1/V) sum_j X_mj b_ja, X_mj = h_m . x_j, and sum_a b_ja v_ia = V L_ij
    (L the velocity gradient of the current configuration), the mode rates are
        q_mi = sum_a gamma_ma v_ia = h_m . v_i - sum_j X_mj L_ij
    and the forces f_ia = -c sum_m q_mi gamma_ma split into
        f_ia = -g[i, a] + (1/V) sum_j P[i, j] b_ja,  g[i, a] = c sum_m q_mi h_ma,  P[i, j] = c sum_m q_mi X_mj,
    i.e. a per-node term plus a (non-symmetric) stress-like term that joins sigma b. This is the
    same force as the gamma form up to rounding, at about a third of its operations.
    Fills P and g; returns the work rate to book over the step ending now [W]: the trapezoid
    1/2 (f_{n-1} + f_n) . v_{n-1/2}, i.e. 1/2 sum (c_{n-1} q_{n-1} + c q) . q, which is what the
    central-difference kinetic energy sees (a viscous force lags half a step; booking only
    c |q|^2 overstates the dissipation when hourglass modes are damped within a few cycles).
    `previous` (ne, 24) keeps each element's mode forces for the next cycle (0-11) and, for the
    stiffness form (spring_dt = k dt > 0, k from hourglass_spring_stiffness), the spring forces
    Q_mi (12-23), accumulated as Q += k q dt (FB 1981 stiffness form; rotated with the element by
    rotate_hourglass_springs before this call). The mode force is then c q + Q, and the returned
    work rate the same trapezoid: for the spring part 1/2 (Q_{n-1} + Q_n) . q, i.e. exactly the
    change of its stored energy 1/2 Q^2 / k (recoverable: the hourglass energy falls again when a
    loaded mode springs back).
    """
    X00, X10, X20, X30 = _mode_dots(xe, 0)
    X01, X11, X21, X31 = _mode_dots(xe, 1)
    X02, X12, X22, X32 = _mode_dots(xe, 2)
    # one row i of velocities at a time, with constant i (keeps every index a constant)
    s0, r0, k0 = _mode_row(ve, 0, L, coefficient, spring_dt, P, g, X00, X01, X02, X10, X11, X12, X20, X21, X22, X30, X31, X32,
                       previous, e)
    s1, r1, k1 = _mode_row(ve, 1, L, coefficient, spring_dt, P, g, X00, X01, X02, X10, X11, X12, X20, X21, X22, X30, X31, X32,
                       previous, e)
    s2, r2, k2 = _mode_row(ve, 2, L, coefficient, spring_dt, P, g, X00, X01, X02, X10, X11, X12, X20, X21, X22, X30, X31, X32,
                       previous, e)
    if spring_dt > 0.0:
        return 0.5 * (coefficient * (s0 + s1 + s2) + (k0 + k1 + k2) + (r0 + r1 + r2))
    return 0.5 * (coefficient * (s0 + s1 + s2) + (r0 + r1 + r2))


@numba.njit(inline="always", fastmath=FASTMATH, cache=True)
def add_viscous_hourglass(xe, ve, b, inv_volume, coefficient, fe):
    """Add the viscous hourglass forces of viscous_hourglass to fe (the element pass folds P
    into its stress instead); returns c sum |q|^2 (no previous cycle). For checks and probes."""
    previous = np.zeros((1, 24))
    L = stack_array_3x3()
    P = stack_array_3x3()
    g = stack_array_3x8()
    for i in range(3):
        for j in range(3):
            L[i, j] = 0.0
            for a in range(8):
                L[i, j] += ve[i, a] * b[j, a] * inv_volume
    power = 2.0 * viscous_hourglass(xe, ve, L, coefficient, 0.0, P, g, previous, 0)
    for i in range(3):
        for a in range(8):
            fe[i, a] += inv_volume * (P[i, 0] * b[0, a] + P[i, 1] * b[1, a] + P[i, 2] * b[2, a]) - g[i, a]
    return power
