"""The rigid projectile's own check (solver/case_recorder.rigid_assumption_check): the peak mean
pressure m|dv/dt| / A on its presented area against the softest exposed yield."""
import math

import numpy as np

from solver.case_recorder import rigid_assumption_check
from solver.scene import parse_scene

INFO = parse_scene({"projectile": "bb-4.5", "impact_velocity_m_s": 180.0,
                    "block": {"length_mm": 30, "width_mm": 80, "height_mm": 80}}).projectile_info()


def _constant_deceleration(n_samples: int, interval_s: float, deceleration: float):
    t = np.arange(n_samples) * interval_s
    velocity = np.zeros((n_samples, 3))
    velocity[:, 2] = -180.0 + deceleration * t
    return t, velocity, np.zeros(n_samples)


def test_constant_deceleration_gives_m_a_over_the_nose_on_disc():
    deceleration = 2.0e6                                   # m/s^2
    t, v, yaw = _constant_deceleration(40, 1e-6, deceleration)
    check = rigid_assumption_check(INFO, t, v, yaw)
    expected = INFO.mass * deceleration / (math.pi * (0.5 * INFO.diameter) ** 2) / 1e6
    assert math.isclose(check["peak_mean_pressure_MPa"], round(expected, 2), rel_tol=1e-9)
    assert check["holds"] == (check["ratio"] < 1.0)
    assert 0.0 < check["peak_time_ms"] < 0.04


def test_the_peak_is_dated():
    t, v, yaw = _constant_deceleration(40, 1e-6, 1.0e5)
    v[20:, 2] += np.arange(20) * 4e-6 * 1.0e6        # a harder deceleration from 20 us on
    check = rigid_assumption_check(INFO, t, v, yaw)
    assert 0.020 <= check["peak_time_ms"] <= 0.040, check


def test_a_run_shorter_than_the_smoothing_window_is_taken_whole():
    # a user's end_time_ms of a few samples (a 0.01 ms run: 3 samples over 2 us, under the 5 us
    # window) once raised on an empty array
    deceleration = 2.0e6
    t, v, yaw = _constant_deceleration(3, 1e-6, deceleration)
    check = rigid_assumption_check(INFO, t, v, yaw)
    expected = INFO.mass * deceleration / (math.pi * (0.5 * INFO.diameter) ** 2) / 1e6
    assert math.isclose(check["peak_mean_pressure_MPa"], round(expected, 2), rel_tol=1e-9)


def test_the_command_line_cautions_when_the_check_fails(capsys):
    """`woundsim run` and `woundsim report` say in words what the result page's notice says: a rigid
    bullet whose check failed may have deformed, and how to run it deformable."""
    from solver.cli import _print_headline
    t, v, yaw = _constant_deceleration(40, 1e-6, 2.0e9)     # a hard enough stop to exceed the yield
    check = rigid_assumption_check(INFO, t, v, yaw)
    assert check["holds"] is False
    _print_headline({"headline": {"rigid_check": check, "accuracy_cautions": []}})
    out = capsys.readouterr().out
    assert f"{check['peak_mean_pressure_MPa']} MPa" in out and f"{check['ratio']}x the yield" in out
    assert "caution: The bullet was simulated as rigid" in out
    assert "effects: {rigid_projectile: false}" in out
    passed = rigid_assumption_check(INFO, *_constant_deceleration(40, 1e-6, 1.0)[:2], np.zeros(40))
    assert passed["holds"] is True
    _print_headline({"headline": {"rigid_check": passed}})
    assert "caution" not in capsys.readouterr().out
