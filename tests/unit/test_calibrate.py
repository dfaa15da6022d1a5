"""Cost-model calibration (solver/calibrate.py): the fit, the stored file, and the estimates that read it."""
from __future__ import annotations

import json

import pytest

from solver import estimate
from solver.calibrate import calibrate, fit_step_cost
from solver.scene import Scene

BB = dict(projectile="bb-4.5", impact_velocity_m_s=179.8, preset="preview",
          block={"length_mm": 150, "width_mm": 80, "height_mm": 80})


def test_the_fit_recovers_a_linear_step_cost():
    elements = [2_000.0, 22_000.0, 120_000.0]
    per_step = [(1.5e5 + 480.0 * n) * 1e-9 for n in elements]       # 150 us + 480 ns per element
    intercept, slope = fit_step_cost(elements, per_step)
    assert intercept == pytest.approx(1.5e5, rel=1e-9) and slope == pytest.approx(480.0, rel=1e-9)
    # a negative intercept (noise) is not a cost: refit through the origin
    intercept, slope = fit_step_cost([1_000.0, 2_000.0], [0.9e-6, 2.0e-6])
    assert intercept == 0.0 and slope == pytest.approx((0.9e-6 * 1e3 + 2.0e-6 * 2e3) / (1e6 + 4e6) * 1e9)
    with pytest.raises(ValueError):
        fit_step_cost([], [])


def test_the_estimates_use_the_stored_model_and_say_whether_it_is_calibrated(tmp_path, monkeypatch):
    path = tmp_path / "cost_model.json"
    monkeypatch.setenv("WOUNDSIM_COST_MODEL", str(path))
    scene = Scene(**BB, effects={"time_subcycling": False})
    default = estimate.estimate_scene(scene, threads=1)
    assert default["cost_model"]["calibrated"] is False
    path.write_text(json.dumps({"ns_per_element_cycle_1_thread": 520.0, "ns_per_element_cycle_2_threads": 300.0,
                                "contact_ns_per_step": 0.0, "contact_ns_per_step_2_threads": 0.0, "fixed_s": 0.0,
                                "fixed_ns_per_element": 0.0,
                                "source": "test", "measured": [{"elements": 1}]}))
    calibrated = estimate.estimate_scene(scene, threads=1)
    assert calibrated["cost_model"]["calibrated"] is True and "measured" not in calibrated["cost_model"]
    p = calibrated["presets"]["preview"]
    assert p["predicted_wall_s"] == pytest.approx(p["steps"] * p["gel_elements"] * 520e-9, rel=1e-9)  # rigid BB
    two = estimate.estimate_scene(scene, threads=2)["presets"]["preview"]
    assert two["predicted_wall_s"] == pytest.approx(p["predicted_wall_s"] * 300.0 / 520.0, rel=1e-9)
    # the planner's quarter model is subcycled: its gel elements count by the share updated, at the
    # higher cost of a subcycled update
    sub = estimate.estimate_scene(Scene(**BB), threads=1)["presets"]["preview"]
    assert 0.3 < sub["element_update_share"] < 1.0
    assert sub["predicted_wall_s"] == pytest.approx(sub["steps"] * sub["gel_elements"] * sub["element_update_share"]
                                                    * estimate.SUBCYCLED_UPDATE_COST * 520e-9, rel=1e-9)


def test_calibrate_runs_real_cases_and_stores_what_it_measured(tmp_path, monkeypatch):
    path = tmp_path / "cost.json"
    monkeypatch.setenv("WOUNDSIM_COST_MODEL", str(path))
    lines = []
    model = calibrate([1], cases=(("preview", (40.0, 20.0, 20.0), (0.005, 0.015)),
                                  ("preview", (80.0, 40.0, 40.0), (0.005, 0.015))), progress=lines.append)
    stored = json.loads(path.read_text())
    assert model["path"] == str(path) and len(lines) == 2
    rows = stored["measured"]                  # each mesh to two end times
    assert [r["threads"] for r in rows] == [1] * 4 and [r["end_time_ms"] for r in rows] == [0.005, 0.015] * 2
    assert rows[0]["elements"] == rows[1]["elements"] < rows[2]["elements"] == rows[3]["elements"]
    assert all(r["steps"] > 0 and r["time_loop_s"] > 0 for r in rows)
    assert rows[1]["steps"] > rows[0]["steps"] and rows[3]["steps"] > rows[2]["steps"]
    assert stored["ns_per_element_cycle_1_thread"] > 0 and stored["contact_ns_per_step"] >= 0
    assert stored["fixed_s"] >= 0 and stored["fixed_ns_per_element"] >= 0
    assert stored["ns_per_element_cycle_2_threads"] == stored["ns_per_element_cycle_1_thread"]   # 1 thread only
    # what the estimates now use
    assert estimate.cost_model()["ns_per_element_cycle_1_thread"] == stored["ns_per_element_cycle_1_thread"]


def test_a_longer_run_that_took_no_longer_gives_no_negative_cost(tmp_path, monkeypatch):
    """On a loaded machine the longer of a mesh's two runs can take less time than the shorter one; the
    calibration then takes the longer run's own time per step (too high, never negative) and says so."""
    import solver.run

    def fake_run_case(scene, out_dir, threads=None):
        elements = 1000 if scene.block.length_mm < 50 else 8000
        steps = 100 if scene.end_time_ms < 0.01 else 300
        # the large mesh's longer run is measured faster than its shorter one
        loop = {(1000, 100): 0.1, (1000, 300): 0.3, (8000, 100): 2.4, (8000, 300): 2.0}[(elements, steps)]
        return {"timings": {"elements": elements, "steps": steps, "time_loop_s": loop,
                            "compile_or_cache_load_s": 0.0}}

    monkeypatch.setattr(solver.run, "run_case", fake_run_case)
    lines = []
    calibrate([1], cases=(("preview", (40.0, 20.0, 20.0), (0.005, 0.015)),
                          ("preview", (80.0, 40.0, 40.0), (0.005, 0.015))),
              output=tmp_path / "cost.json", progress=lines.append)
    stored = json.loads((tmp_path / "cost.json").read_text())
    assert "not slower" not in lines[0] and "not slower" in lines[1]
    # small mesh (0.3 - 0.1) s / 200 steps, large 2.0 s / 300 steps: a positive slope (from the difference,
    # -2 ms a step, it was -330 ns per element-cycle)
    assert stored["ns_per_element_cycle_1_thread"] > 0 and stored["contact_ns_per_step"] >= 0
