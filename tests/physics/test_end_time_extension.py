"""A projectile still moving inside the block when the estimated end time is up has not stopped:
the run goes on until it stops or leaves, up to END_TIME_CAP x the estimate, and where the cap ends
it the result says the depth is a lower bound (solver/estimate.py, solver/run.py). A slow BB in a small block, so the
run takes seconds. And a projectile that has left the block ends its run EXIT_FLIGHT_TIME after its rear left, or
once it cleared the block by one length, whichever comes first (solver/case_recorder.py finished); one that
leaves through a side face has exited there (solver/analysis/trajectory.py)."""
import pytest

import solver.estimate
from solver.case_recorder import EXIT_FLIGHT_TIME
from solver.estimate import END_TIME_CAP
from solver.presets import PRESETS
from solver.run import run_case
from solver.scene import parse_scene

LEAN = {"vtkhdf": False, "vtp": False, "plots": False}


def _scene():
    return parse_scene({"title": "slow BB", "projectile": "bb-4.5", "impact_velocity_m_s": 60.0,
                        "block": {"length_mm": 60, "width_mm": 20, "height_mm": 20}, "preset": "preview",
                        "outputs": LEAN})


def _run_with_estimate(tmp_path, monkeypatch, fraction):
    scene = _scene()
    estimate = solver.estimate.end_time(scene) * fraction
    monkeypatch.setattr(solver.estimate, "end_time", lambda scene, path=None: estimate)
    return run_case(scene, tmp_path / "out"), estimate


def test_a_short_estimate_is_extended_until_the_projectile_stops(tmp_path, monkeypatch):
    # an estimate of 0.6 x the Poncelet one (0.83 ms), 0.50 ms, falls short of this slow BB's stop
    # (measured with the calibrated gel, session 17: 13.9 m/s left at 0.5 ms, 3.6 m/s at 0.8 ms, at
    # rest at 16.7 mm). With the gel of sessions 3-16 the Poncelet estimate itself fell short (12.6 m/s
    # left at 0.83 ms; stopped at 1.44 ms, 28.0 mm); the stiffer calibrated gel stops it inside it.
    s, estimate = _run_with_estimate(tmp_path, monkeypatch, 0.6)
    t = s["timings"]
    # stopped (5 m/s for 50 us), or below 5 m/s when a stretch ended (a ball rebounding in the elastic
    # gel may not stay below it for 50 us)
    assert t["stop_reason"] in ("the projectile stopped", "the projectile was slower than 5 m/s at the end time")
    assert s["histories"]["speed_m_s"][-1] < 5.0
    assert t["end_time_extensions"] >= 1
    assert estimate * 1e3 < t["end_time_ms"] <= END_TIME_CAP * estimate * 1e3 * (1 + 1e-9)
    h = s["headline"]
    assert h["exited"] is False and "speed_at_end_m_s" not in h
    assert h["depth_of_penetration_mm"] > 10.0


def test_the_cap_ends_the_run_and_the_depth_is_marked_a_lower_bound(tmp_path, monkeypatch):
    s, estimate = _run_with_estimate(tmp_path, monkeypatch, 0.3)
    t = s["timings"]
    assert "still moving" in t["stop_reason"], t["stop_reason"]
    assert t["end_time_ms"] == pytest.approx(END_TIME_CAP * estimate * 1e3, rel=0.02)
    assert s["headline"]["speed_at_end_m_s"] > 5.0


def test_the_estimate_names_the_cap_and_its_price():
    e = solver.estimate.estimate_scene(_scene())
    assert e["end_time_cap_ms"] == pytest.approx(END_TIME_CAP * e["end_time_ms"])
    for p in e["presets"].values():
        assert p["predicted_wall_s_at_end_time_cap"] > p["predicted_wall_s"] > 0


def test_a_scene_end_time_is_kept_exactly(tmp_path):
    scene = _scene().model_copy(update={"end_time_ms": 0.05})
    s = run_case(scene, tmp_path / "out")
    assert s["timings"]["end_time_extensions"] == 0
    assert s["timings"]["stop_reason"] == "end time reached"
    assert 0.05 * (1 - 1e-9) <= s["timings"]["end_time_ms"] < 0.051    # to within the last step
    assert s["headline"]["speed_at_end_m_s"] > 5.0       # a 50 us run: the BB is still moving


def test_a_slow_exit_ends_its_flight_time_after_the_rear_left(tmp_path):
    # a BB at 80 m/s through 10 mm leaves at 49.5 m/s (session 23): one length of its own (4.5 mm) would
    # take it 91 us more, the exit flight time ends the run 50 us after its rear crossed the back face
    scene = parse_scene({"title": "slow exit", "projectile": "bb-4.5", "impact_velocity_m_s": 80.0,
                         "block": {"length_mm": 10, "width_mm": 20, "height_mm": 20}, "preset": "preview",
                         "outputs": LEAN})
    s = run_case(scene, tmp_path / "out")
    h, t = s["headline"], s["timings"]
    assert h["exited"] is True and t["stop_reason"] == "the projectile left the block"
    length_mm = scene.projectile_info().length * 1e3          # a ball: its diameter
    flown_us = (s["histories"]["time_ms"][-1] - h["exit_time_ms"]) * 1e3      # both from first contact
    interval_us = PRESETS["preview"].history_interval * 1e6
    assert EXIT_FLIGHT_TIME * 1e6 <= flown_us <= EXIT_FLIGHT_TIME * 1e6 + 2 * interval_us, flown_us
    # its rear had not cleared the block by one length yet: the exit flight time ended it
    rear_mm = s["histories"]["depth_mm"][-1] - length_mm
    assert 10.0 < rear_mm < 10.0 + length_mm, rear_mm
    # slow enough that one length takes longer than the exit flight time: the case the rule is for
    assert h["exit_velocity_m_s"] < length_mm * 1e-3 / EXIT_FLIGHT_TIME, h["exit_velocity_m_s"]
    assert h["exit_face"] == "back"


def test_a_projectile_that_leaves_through_a_side_exits_there_and_its_run_ends(tmp_path):
    # a BB at 45 deg obliquity into a block 20 mm wide leaves through its side at 219.7 m/s, 0.067 ms after
    # contact, 18.4 mm deep; its run ends at 0.118 ms after 401 steps (session 25; 231.6 m/s, 0.066 ms,
    # 19.0 mm, 394 steps on the earlier preview mesh, session 24). Before, only the rear's crossing of the
    # plane z = L was an exit: this ball was taken to exit at 0.283 ms, 40.0 mm deep (in the air), after 950
    # steps (earlier mesh); the 45 deg hard case's 7N6 (full, on the narrower preview mesh tried in session
    # 24) left the 150 mm block's side at 0.18 ms and 306 m/s and was taken to exit at 3.01 ms, at the cap
    scene = parse_scene({"title": "side exit", "projectile": "bb-4.5", "impact_velocity_m_s": 300.0,
                         "obliquity_deg": 45.0, "block": {"length_mm": 40, "width_mm": 20, "height_mm": 20},
                         "preset": "preview", "outputs": LEAN})
    s = run_case(scene, tmp_path / "out")
    h, t = s["headline"], s["timings"]
    assert h["exited"] is True and h["exit_face"] == "side"
    assert t["stop_reason"] == "the projectile left the block"
    assert h["max_depth_mm"] < 40.0 - scene.projectile_info().length * 1e3        # never near the back face
    flown_us = (s["histories"]["time_ms"][-1] - h["exit_time_ms"]) * 1e3
    interval_us = PRESETS["preview"].history_interval * 1e6
    assert EXIT_FLIGHT_TIME * 1e6 <= flown_us <= EXIT_FLIGHT_TIME * 1e6 + 2 * interval_us, flown_us
    # it kept the speed it left with: no gel in its way after the exit
    assert s["histories"]["speed_m_s"][-1] == pytest.approx(h["exit_velocity_m_s"], rel=0.01)
    assert 0.0 < h["exit_velocity_m_s"] < 300.0
