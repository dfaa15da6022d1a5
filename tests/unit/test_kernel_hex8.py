"""The written-out hex8 kernels against their table / textbook forms (fast: small numba functions)."""
import numba
import numpy as np
import pytest

from solver.kernels.hex8 import (HOURGLASS_BASE, _mode_dots, _spread_modes, add_viscous_hourglass,
                                 characteristic_length, viscous_hourglass, volume_gradients)

# FB 1981 Appendix, 0-based: for node a, the nodes in the roles of FB's 2, 3, 4, 5, 6, 8
B_PERMUTATION = np.array([
    [1, 2, 3, 4, 5, 7], [2, 3, 0, 5, 6, 4], [3, 0, 1, 6, 7, 5], [0, 1, 2, 7, 4, 6],
    [7, 6, 5, 0, 3, 1], [4, 7, 6, 1, 0, 2], [5, 4, 7, 2, 1, 3], [6, 5, 4, 3, 2, 0]])
FACES = [[0, 1, 2, 3], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]]
XI = np.array([-1, 1, 1, -1, -1, 1, 1, -1.0])
ETA = np.array([-1, -1, 1, 1, -1, -1, 1, 1.0])
ZETA = np.array([-1, -1, -1, -1, 1, 1, 1, 1.0])


def _table_b(xe):
    def fb(y, z):
        y2, y3, y4, y5, y6, y8 = y
        z2, z3, z4, z5, z6, z8 = z
        return (y2 * ((z6 - z3) - (z4 - z5)) + y3 * (z2 - z4) + y4 * ((z3 - z8) - (z5 - z2))
                + y5 * ((z8 - z6) - (z2 - z4)) + y6 * (z5 - z2) + y8 * (z4 - z5)) / 12.0
    b = np.zeros((3, 8))
    for a in range(8):
        p = B_PERMUTATION[a]
        for d, (cy, cz) in enumerate(((1, 2), (2, 0), (0, 1))):
            b[d, a] = fb(xe[cy, p], xe[cz, p])
    return b


def _gauss_b(xe):
    """dV/dx_ia = integral of dN_a/dx_i det J: exact with 2x2x2 Gauss points for a trilinear hex."""
    b = np.zeros((3, 8))
    volume = 0.0
    g = np.array([-1.0, 1.0]) / np.sqrt(3.0)
    for r in g:
        for s in g:
            for t in g:
                dN = np.stack([XI * (1 + ETA * s) * (1 + ZETA * t), ETA * (1 + XI * r) * (1 + ZETA * t),
                               ZETA * (1 + XI * r) * (1 + ETA * s)]) / 8.0
                J = dN @ xe.T
                det = np.linalg.det(J)
                b += np.linalg.solve(J, dN) * det
                volume += det
    return b, volume


@numba.njit
def _kernel_b(xe):
    b = np.empty((3, 8))
    volume = volume_gradients(xe, b)
    return b, volume, characteristic_length(xe, volume)


def _distorted_hex(seed):
    rng = np.random.default_rng(seed)
    xe = np.stack([(XI + 1) / 2, (ETA + 1) / 2, (ZETA + 1) / 2]) * np.array([[1.0], [1.3], [0.7]])
    return np.ascontiguousarray(xe + 0.15 * rng.uniform(-1, 1, (3, 8)))


@pytest.mark.parametrize("seed", range(5))
def test_unrolled_volume_gradients_match_table_and_gauss(seed):
    xe = _distorted_hex(seed)
    b, volume, length = _kernel_b(xe)
    scale = np.abs(b).max()
    assert np.abs(b - _table_b(xe)).max() <= 1e-14 * scale
    b_gauss, v_gauss = _gauss_b(xe)
    assert np.abs(b - b_gauss).max() <= 1e-14 * scale
    assert volume == pytest.approx(v_gauss, rel=1e-14)
    # V / largest face area, face area = |d1 x d2| / 2
    areas = [0.5 * np.linalg.norm(np.cross(xe[:, f[2]] - xe[:, f[0]], xe[:, f[3]] - xe[:, f[1]])) for f in FACES]
    assert length == pytest.approx(volume / max(areas), rel=1e-14)


@numba.njit
def _modes(w):
    out = np.empty((4, 3))
    g = np.empty((3, 8))
    for i in range(3):
        d = _mode_dots(w, i)
        for m in range(4):
            out[m, i] = d[m]
        _spread_modes(g, i, w[i, 0], w[i, 1], w[i, 2], w[i, 3])
    return out, g


def test_mode_sums_are_the_hourglass_base_vectors():
    w = np.random.default_rng(1).normal(size=(3, 8))
    dots, spread = _modes(w)
    assert np.abs(dots - HOURGLASS_BASE @ w.T).max() <= 1e-14 * np.abs(w).max()
    assert np.abs(spread - w[:, :4] @ HOURGLASS_BASE).max() <= 1e-14 * np.abs(w).max()


@numba.njit
def _hourglass(xe, ve, coefficient):
    b = np.empty((3, 8))
    fe = np.zeros((3, 8))
    volume = volume_gradients(xe, b)
    power = add_viscous_hourglass(xe, ve, b, 1.0 / volume, coefficient, fe)
    return fe, power


def _gamma_form(xe, ve, coefficient):
    """FB 1981 eq. 3.19-3.21 as written: gamma vectors, mode rates, forces."""
    b = _table_b(xe)
    volume = (xe[0] * b[0]).sum()
    gamma = HOURGLASS_BASE - (HOURGLASS_BASE @ xe.T) @ b / volume      # (4, 8)
    q = gamma @ ve.T                                                    # (4, 3)
    return -coefficient * (q.T @ gamma), coefficient * (q * q).sum()


@pytest.mark.parametrize("seed", range(3))
def test_hourglass_without_gamma_equals_gamma_form(seed):
    xe = _distorted_hex(seed)
    ve = np.random.default_rng(10 + seed).normal(size=(3, 8))
    fe, power = _hourglass(xe, ve, 0.7)
    fe_ref, power_ref = _gamma_form(xe, ve, 0.7)
    assert np.abs(fe - fe_ref).max() <= 1e-13 * np.abs(fe_ref).max()
    assert power == pytest.approx(power_ref, rel=1e-13)


def test_linear_velocity_field_has_no_hourglass_force():
    xe = _distorted_hex(7)
    grad = np.random.default_rng(3).normal(size=(3, 3))
    ve = np.ascontiguousarray(grad @ xe + np.array([[1.0], [-2.0], [0.5]]))
    fe, power = _hourglass(xe, ve, 1.0)
    assert np.abs(fe).max() <= 1e-13 * np.abs(ve).max()
    assert power <= 1e-24 * (ve * ve).sum()
