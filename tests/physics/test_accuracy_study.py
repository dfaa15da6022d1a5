"""`woundsim study accuracy` runs a scene at several presets and reports cost against error."""
import json
import subprocess
import sys

from solver.study import _headline_value, _judged_on, richardson


def test_richardson_recovers_a_second_order_limit():
    # f(h) = 10 + 3 h^2 at h = 4, 2, 1  ->  10
    values = [10 + 3 * 16, 10 + 3 * 4, 10 + 3 * 1]
    assert abs(richardson(values, [4.0, 2.0, 1.0]) - 10.0) < 1e-9
    assert richardson([1.0, 2.0, 1.5], [4.0, 2.0, 1.0]) is None      # not monotone: no extrapolation


def test_a_coarse_run_that_does_not_exit_has_no_exit_velocity_error():
    # the 7N6 study of session 7: preview still inside at the end time, standard exits at 135.8 m/s;
    # the preview's depth (306.5 mm) was once compared with that velocity as a 125.7 % error
    preview = {"exited": False, "exit_velocity_m_s": None, "max_depth_mm": 306.5}
    standard = {"exited": True, "exit_velocity_m_s": 135.8, "max_depth_mm": 300.0}
    kind = _judged_on(standard)
    assert kind == "exit velocity"
    assert _headline_value(preview, kind) is None and _headline_value(standard, kind) == 135.8
    assert _judged_on(preview) == "depth" and _headline_value(preview, "depth") == 306.5


def test_study_accuracy_cli_json(tmp_path):
    scene = tmp_path / "bb.yaml"
    scene.write_text("projectile: bb-4.5\nimpact_velocity_m_s: 179.8\n"
                     "block: {length_mm: 40, width_mm: 20, height_mm: 20}\nend_time_ms: 0.03\n")
    proc = subprocess.run([sys.executable, "-m", "woundsim", "study", "accuracy", str(scene), "--presets",
                           "preview,standard", "-o", str(tmp_path / "study"), "--json"],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-2000:]
    printed = json.loads(proc.stdout)
    rows = printed["rows"]
    # the libraries were loaded before the first timed run, and the time that took is said apart
    assert printed["library_load_s"] >= 0.0
    assert [r["preset"] for r in rows] == ["preview", "standard"]
    for r in rows:
        assert set(r) >= {"preset", "elements", "steps", "wall_s", "predicted_s", "depth_mm",
                          "exit_velocity_m_s", "error_pct"}
    assert rows[1]["elements"] > rows[0]["elements"] and rows[1]["error_pct"] == 0.0
    for ext in ("csv", "md", "png", "svg"):
        assert (tmp_path / "study" / f"accuracy_study.{ext}").stat().st_size > 100
    # the BB does not exit in 0.03 ms: the table says so with a dash, not Python's None
    assert all(r["exit_velocity_m_s"] is None for r in rows)
    table = (tmp_path / "study" / "accuracy_study.md").read_text()
    assert "None" not in table and "| – |" in table
    assert f"loaded once before the first ({printed['library_load_s']} s)" in table
