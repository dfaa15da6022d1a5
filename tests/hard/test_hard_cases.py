"""Numerical hard cases of issue #8: each case runs the real solver (`run_case`) and every gate of
the issue is its own test, so a gate that a case fails does not hide the gates it passes.

Default suite: the small variant of every case (short block, preview preset, tens of µs; a few
seconds each once numba's cache is warm) and the 1-vs-2-thread check of two representative
cases. `pytest -m slow`: the same gates on the full variants and the thread check of every small
variant.

A (case, gate) that fails because of a solver shortcoming measured on the small variant is
marked xfail(strict=True) in KNOWN_FAILURES with the measured figure: it turns into a failure
the moment the solver is fixed, so the mark is then removed. Thresholds are the issue's and are
never loosened here.
"""
from __future__ import annotations

import dataclasses

import numba
import numpy as np
import pytest

from solver.case_recorder import SYMMETRY_FACTOR
from hard_cases import (BY_NAME, CASES, MAX_BALANCE_ERROR, MAX_HOURGLASS_FRACTION, MAX_PENETRATION_RATIO,
                        MIN_DT_FRACTION, health, max_edge_aspect, nonfinite_arrays, run_hard)

# (case, variant, gate) -> what was measured (small variants, preview preset, 1 thread; issue #8
# note to the lead). Full variants carry a mark only where one was measured.
_PEN = ("measured {:.3f} (gate 0.2): projectile nodes inside live gel elements (geometric check, "
        "solver/analysis/penetration.py); see issue #8 note")
_HG = "measured hourglass / internal work {:.3f} (gate 0.1){}; see issue #8 note"
KNOWN_FAILURES: dict[tuple[str, str, str], str] = {
    # re-measured 2026-12-16 (session 4) with the kinematic contact (solver/contact/kinematic.py,
    # with corner-inversion erosion by the projectile), the selective-reduced hex for the metals
    # (solver/kernels/hex8_selective.py) and the penetration measured on faces split around their
    # centres, probing the deforming projectiles' live nodes only (solver/case_recorder.py): all 8
    # pass the penetration gate (were 1 of 8; the 7N6 at 1500 m/s gave 0.42 while the nodes of its
    # eroded elements were counted) and the metals' hourglass marks went (7N6 at 1500 m/s 0.722 ->
    # 0.004, lead sphere 1.45 -> 0.015)
    # (session 5, with the gel's time-step erosion: short block 0.138 -> 0.136, 2 ms 0.194 -> 0.191;
    # session 6, with the gel's stiffness-form hourglass springs, Material.hourglass_stiffness: short
    # block 0.136 -> 0.033, graded 0.203 -> 0.037, 2 ms 0.191 -> 0.074: their marks went)
    # full variants, re-measured 2026-12-16 (session 4, same code; lead sphere 18 s, graded 5 s, 2 ms
    # 160 s, short block 16 s): graded 0.067, 2 ms 0.012, short block 0.058, lead sphere 0.008 (live
    # nodes; 0.488 counting its eroded elements' nodes) pass the penetration gate (were 0.426, 0.215,
    # 0.476, 0.314); the 7N6 at 1500 m/s, oblique, side-on and spinning full variants were not run.
    # Session 6 (gel hourglass springs, 2 threads): 2 ms hourglass 0.151 -> 0.053 (its mark went), short
    # block 0.031, graded 0.019, lead sphere 0.005; penetration 0.012 / 0.060 / 0.100 / 0.008
    # Session 7, the other four full variants, all gates pass (1 thread): 7N6 at 1500 m/s HG 0.004,
    # penetration 0.007, balance 0.05 %, dt >= 19 % (51 294 steps, 1435 s); oblique 0.038 / 0.122 / 0.36 % /
    # 15 % (378 s) once the gel's crush erosion stopped a crushed cell from collapsing the step (watchdog
    # at 12 us before); spinning 0.020 / 0.117 / 0.63 % / 14 % (865 s) once the contact's master-face grid
    # grew its cell instead of overflowing; side-on (session 6) 0.028 / 0.086 / 0.41 % / 22 %
    # Session 20, all eight full variants (2 threads, README "Hard cases"), with the contact's cap on held
    # projectile pairs (solver/contact/kinematic.py) and the contact-energy gate: every gate passes; the
    # contact created nothing in any. Before the cap oblique_45 full missed the balance gate (2.9 %) and its
    # contact had created 25 % of the initial energy
}
# thread checks in the default suite: a rigid bullet in a full 3D model (spin, contact, rigid
# body) and a deformable one (metal plasticity, thousands of steps)
DEFAULT_DETERMINISM = ("spin_yaw_5", "7n6_1500")


def _params(gate: str, variants=("small", "full")):
    out = []
    for variant in variants:
        for case in CASES:
            marks = [pytest.mark.slow] if variant == "full" else []
            reason = KNOWN_FAILURES.get((case.name, variant, gate))
            if reason:
                marks.append(pytest.mark.xfail(strict=True, reason=reason))
            out.append(pytest.param((case.name, variant), id=f"{case.name}-{variant}", marks=marks))
    return out


@pytest.fixture(scope="module")
def run(request, tmp_path_factory):
    """One run of a (case, variant) at 1 thread, shared by all gate tests of that case (pytest
    groups the tests by this module-scoped parameter, so one run is alive at a time)."""
    name, variant = request.param
    folder = tmp_path_factory.mktemp(f"{name}-{variant}")
    r = run_hard(BY_NAME[name], variant, folder, threads=1)
    print(f"\n[hard case] {health(r)}")
    return r


def _parametrize(gate: str):
    return pytest.mark.parametrize("run", _params(gate), indirect=True, scope="module")


@_parametrize("finite")
def test_no_nan_or_inf_anywhere(run):
    bad = nonfinite_arrays(run)
    if run.case_model.rigid is not None and not np.isfinite(run.case_model.rigid.state).all():
        bad.append("rigid.state")
    assert not bad, f"non-finite values in {bad}"
    h = run.summary["headline"]
    for key in ("max_energy_balance_error", "hourglass_to_internal_work", "max_penetration_to_element_size",
                "max_depth_mm", "energy_deposited_J"):
        assert h[key] is not None, f"headline {key} is missing (a NaN or Inf is reported as null)"


@_parametrize("energy_balance")
def test_energy_balance_error_below_2_percent(run):
    worst = run.summary["headline"]["max_energy_balance_error"]
    assert np.abs(run.histories["energy_balance_error"]).max() == pytest.approx(worst, abs=1e-5)
    assert worst < MAX_BALANCE_ERROR, f"energy balance error {worst:.2%}"


@_parametrize("contact_energy")
def test_contact_creates_at_most_2_percent_of_the_energy(run):
    # the balance books contact work as an energy of the system (LS-DYNA's sliding energy), so it
    # cannot see energy the contact creates: measured on its own against the balance's 2 %. The
    # oblique full variant's contact created 25 % of the initial energy (booked contact energy
    # -363 J of 1437 J) until session 20 (solver/contact/kinematic.py, HELD_DEPTH_SHARE)
    created = run.summary["headline"]["contact_energy_created_fraction"]
    booked = run.histories["energy_contact"]             # full-model figures
    initial = run.sim.initial_energy * SYMMETRY_FACTOR[run.case_model.symmetry]
    assert created == pytest.approx(max(0.0, -booked.min()) / abs(initial), abs=1e-5)
    assert created < MAX_BALANCE_ERROR, f"the contact created {created:.2%} of the initial energy"


@_parametrize("hourglass")
def test_hourglass_energy_below_10_percent_of_internal(run):
    # gated against all internal work done, live + eroded internal energy (headline
    # hourglass_to_internal_work), not the live internal energy alone: the gel's internal energy
    # lives mostly in the channel elements that erode (solver/case_recorder.py, issues #3/#8)
    ratio = run.summary["headline"]["hourglass_to_internal_work"]
    assert ratio < MAX_HOURGLASS_FRACTION, f"hourglass / internal work {ratio:.3f}"


@_parametrize("penetration")
def test_no_projectile_node_deeper_than_20_percent_of_the_element(run):
    # geometric: projectile surface nodes inside live gel elements, depth over the element size,
    # every history sample (solver/analysis/penetration.py); the contact's pair-depth proxy is
    # reported beside it and is no upper bound (it misses nodes the contact did not pair)
    h = run.summary["headline"]
    ratio = h["max_penetration_to_element_size"]
    assert ratio < MAX_PENETRATION_RATIO, (f"worst penetration / element size {ratio:.3f} at "
                                           f"{h['max_penetration_at']} (contact proxy "
                                           f"{h['max_contact_pair_depth_to_face_size']:.3f})")


@_parametrize("time_step")
def test_time_step_stays_above_1_percent_of_initial(run):
    dt = run.histories["time_step"]
    dt0 = run.sim.dt_initial
    assert dt0 is not None and dt0 > 0.0
    assert dt[0] == dt0                           # the first sample is taken after the first cycle
    assert dt.min() >= MIN_DT_FRACTION * dt0, f"time step fell to {dt.min() / dt0:.2%} of its initial value"
    assert run.sim.dt_floor_fraction == MIN_DT_FRACTION     # and the watchdog would have stopped it there


@_parametrize("setup")
def test_case_is_as_hard_as_it_claims(run):
    """The scene does what the case is about (it reached its end, it hit the gel, it exited, the
    mesh is graded, the planner decisions it relies on held)."""
    case, variant, s = run.case, run.variant, run.summary
    scene = case.scene_dict(variant)
    if scene.get("end_time_ms") is not None:
        assert run.sim.time >= scene["end_time_ms"] * 1e-3 * (1 - 1e-9), s["timings"]["stop_reason"]
    assert s["headline"]["max_depth_mm"] > 5.0, "the projectile did not get into the gel"
    decisions = {e["name"]: e["value"] for e in s["effects"]}
    for name, value in case.effects.items():
        assert decisions[name] == value, (name, decisions[name])
    if case.exit_flight_ms is not None:
        h = s["headline"]
        assert h["exited"] and h["exit_velocity_m_s"] > 0.0, h
        flight = run.sim.time * 1e3 - h["exit_time_ms"]
        assert flight >= case.exit_flight_ms[0 if variant == "small" else 1], f"flew {flight:.3f} ms after exit"
        assert np.linalg.norm([run.histories[k][-1] for k in ("bullet_vx", "bullet_vy", "bullet_vz")]) > 0.5 * \
            h["exit_velocity_m_s"], "the projectile slowed down in free flight"
    if case.min_edge_aspect is not None:
        aspect = max_edge_aspect(run.model, run.case_model.gel_element_ids)
        assert aspect >= case.min_edge_aspect, f"gel mesh aspect ratio only {aspect:.2f}"


# ------------------------------------------------------------------------------- 1 vs 2 threads
_STATE = ("x", "v", "dev_stress", "pressure", "plastic_strain", "energy", "alive", "hourglass_energy",
          "bulk_visc_energy", "temperature")


def _determinism_params():
    return [pytest.param(c.name, id=c.name, marks=[] if c.name in DEFAULT_DETERMINISM else [pytest.mark.slow])
            for c in CASES]


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 numba threads")
@pytest.mark.parametrize("name", _determinism_params())
def test_one_and_two_threads_bitwise_identical(name, tmp_path):
    a = run_hard(BY_NAME[name], "small", tmp_path / "t1", threads=1)
    b = run_hard(BY_NAME[name], "small", tmp_path / "t2", threads=2)
    assert a.summary["timings"]["threads"] == 1 and b.summary["timings"]["threads"] == 2
    assert a.sim.steps == b.sim.steps and a.sim.time == b.sim.time
    assert a.sim.eroded_count == b.sim.eroded_count
    assert a.histories.keys() == b.histories.keys()
    different = [k for k in a.histories if not np.array_equal(a.histories[k], b.histories[k], equal_nan=True)]
    different += [f"model.{k}" for k in _STATE
                  if not np.array_equal(getattr(a.model, k), getattr(b.model, k), equal_nan=True)]
    if a.case_model.rigid is not None:
        if not np.array_equal(a.case_model.rigid.state, b.case_model.rigid.state, equal_nan=True):
            different.append("rigid.state")
    assert not different, f"1 and 2 threads differ in {different}"
    assert a.summary["headline"] == b.summary["headline"]
    assert a.summary["histories"] == b.summary["histories"]


# ------------------------------------------------------------------------------- default preset
# (was stopped by the energy watchdog, +35.8 % at 0.0118 ms, before the free-node contact fix and
# the gel hourglass change of 2026-12-16; now runs through)
def test_7n6_at_1500_m_s_runs_at_the_standard_preset(tmp_path):
    """The 7N6 at 1500 m/s deforms (planner); at the scene's default preset its small variant must
    still run to the end within the energy gate."""
    base = BY_NAME["7n6_1500"]
    case = dataclasses.replace(base, name="7n6_1500_standard", small={**base.small, "preset": "standard"})
    r = run_hard(case, "small", tmp_path, threads=1)
    assert r.summary["headline"]["max_energy_balance_error"] < MAX_BALANCE_ERROR
    assert not nonfinite_arrays(r)
