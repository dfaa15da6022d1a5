"""dE/dx against the analytic Poncelet deceleration F = k v^2 + A R (so dKE/dz = -F)."""
import numpy as np
import pytest

from solver.analysis.energy_deposit import energy_deposit_profile, total_energy_deposited

MASS = 3.4e-3                     # kg, 5.45 mm bullet
AREA = np.pi * (5.6e-3 / 2) ** 2  # m^2
K = 0.5 * 1030 * 0.3 * AREA       # 1/2 rho Cd A, kg/m
R = 5e6                           # Pa, strength term
V0 = 900.0


def poncelet_speed(z):
    b = AREA * R / K
    return np.sqrt(np.clip((V0**2 + b) * np.exp(-2 * K * z / MASS) - b, 0, None))


def poncelet_history(n=3000, noise=0.0, seed=1):
    """Samples uneven in depth (denser at depth, as a slowing bullet gives); optional relative KE noise."""
    z = 0.3 * np.linspace(0, 1, n) ** 0.7
    ke = 0.5 * MASS * poncelet_speed(z) ** 2
    ke *= 1 + noise * np.random.default_rng(seed).standard_normal(n)
    return z, ke


def test_matches_poncelet_drag_force():
    z, ke = poncelet_history()
    depth, dedx = energy_deposit_profile(z, ke, bin_width=0.005)
    expected = K * poncelet_speed(depth) ** 2 + AREA * R
    np.testing.assert_allclose(dedx, expected, rtol=0.01)
    assert depth[0] == pytest.approx(0.005) and depth[-1] < 0.3


def test_robust_to_noise():
    z, ke = poncelet_history(noise=0.002)
    depth, dedx = energy_deposit_profile(z, ke, bin_width=0.01)
    expected = K * poncelet_speed(depth) ** 2 + AREA * R
    np.testing.assert_allclose(dedx, expected, rtol=0.1)


def test_energy_lost_while_not_advancing_is_put_at_that_depth():
    """A tumble at 0.1 m: depth stalls (even steps back) while 300 J are lost."""
    z = np.concatenate([np.linspace(0, 0.1, 200), 0.1 - 0.002 * np.sin(np.linspace(0, np.pi, 50)),
                        np.linspace(0.1, 0.2, 200)])
    ke = np.concatenate([np.full(200, 1000.0), np.linspace(1000, 700, 50), np.full(200, 700.0)])
    depth, dedx = energy_deposit_profile(z, ke, bin_width=0.01)
    peak = depth[np.argmax(dedx)]
    assert peak == pytest.approx(0.1, abs=0.01)
    assert np.sum(dedx) * 0.01 == pytest.approx(300.0, rel=1e-6)
    assert total_energy_deposited(ke) == 300.0
    assert np.all(dedx[np.abs(depth - 0.1) > 0.015] == pytest.approx(0.0, abs=1e-9))
