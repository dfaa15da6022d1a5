"""`woundsim study accuracy --repeats K`: each preset run K times with the impact velocity nudged,
the spread of the members reported beside the error of their mean (solver/study.py)."""
import csv
import json

import pytest

import solver.run
from solver.scene import parse_scene
from solver.study import accuracy_study, perturbation_factors, spread_pct

SIZES_MM = {"preview": 1.5, "standard": 0.9, "fine": 0.56}


def test_perturbation_factors_alternate_around_the_scene():
    assert perturbation_factors(1, 1e-4) == [1.0]
    assert perturbation_factors(4, 1e-4) == pytest.approx([1.0, 1 - 1e-4, 1 + 1e-4, 1 - 2e-4])


def test_spread_is_the_range_over_the_mean_and_needs_two_values():
    assert spread_pct([90.0, 110.0, 100.0]) == pytest.approx(20.0)
    assert spread_pct([100.0]) is None and spread_pct([100.0, None]) is None


def _fake_run_case(calls, exit_velocity):
    """Stands in for solver.run.run_case: a headline from the member's preset and velocity."""
    def run_case(scene, out_dir, progress=None, should_cancel=None, threads=None):
        calls.append((scene.preset, scene.impact_velocity_m_s, str(out_dir)))
        v = exit_velocity(scene.preset, scene.impact_velocity_m_s)
        return {"headline": {"exited": v is not None, "exit_velocity_m_s": v, "max_depth_mm": 300.0,
                             "depth_of_penetration_mm": None},
                "model": {"elements": int(1e5 / SIZES_MM[scene.preset] ** 3),
                          "element_size_mm": SIZES_MM[scene.preset]},
                "timings": {"steps": 1000}}
    return run_case


def _scene():
    return parse_scene({"projectile": {"type": "library", "id": "7n6"}, "impact_velocity_m_s": 918.0,
                        "yaw_deg": 1.5, "spin": False, "block": {"length_mm": 300, "width_mm": 120,
                                                                  "height_mm": 120}})


def test_repeats_report_the_mean_the_spread_and_the_error_of_the_mean(tmp_path, monkeypatch):
    calls = []
    # a sensitive shot: the exit velocity jumps by 10 m/s with a 1e-4 nudge, the mesh moves it by 50
    base = {"preview": 100.0, "standard": 150.0}
    monkeypatch.setattr(solver.run, "run_case", _fake_run_case(
        calls, lambda preset, v: base[preset] + (10.0 if v > 918.0 else -10.0 if v < 918.0 else 0.0)))
    result = accuracy_study(_scene(), ["preview", "standard"], tmp_path, repeats=3)
    assert [c[0] for c in calls] == ["preview"] * 3 + ["standard"] * 3
    assert [c[1] for c in calls[:3]] == pytest.approx([918.0, 918.0 * (1 - 1e-4), 918.0 * (1 + 1e-4)])
    assert calls[0][2].endswith("preview") and calls[1][2].endswith("preview.1")
    preview, standard = result["rows"]
    assert preview["exit_velocity_m_s"] == 100.0 and standard["exit_velocity_m_s"] == 150.0
    assert preview["spread_pct"] == pytest.approx(20.0) and standard["spread_pct"] == pytest.approx(100 * 20 / 150, abs=1e-3)
    assert preview["error_pct"] == pytest.approx(100 * 50 / 150, abs=1e-3) and standard["error_pct"] == 0.0
    assert [m["exit_velocity_m_s"] for m in preview["members"]] == [100.0, 90.0, 110.0]
    table = (tmp_path / "accuracy_study.md").read_text()
    assert "spread [%]" in table and "100.0 (90.0–110.0)" in table
    with open(tmp_path / "accuracy_study.csv") as f:
        row = next(csv.DictReader(f))
    assert row["repeats"] == "3" and float(row["spread_pct"]) == pytest.approx(20.0) and "members" not in row
    assert json.loads((tmp_path / "accuracy_study.json").read_text())["perturbation"] == 1e-4


def test_a_preset_whose_members_disagree_on_exiting_has_no_error(tmp_path, monkeypatch):
    # one preview member stops inside: a mean exit velocity of the others would hide that
    monkeypatch.setattr(solver.run, "run_case", _fake_run_case(
        [], lambda preset, v: None if preset == "preview" and v < 918.0 else 120.0))
    result = accuracy_study(_scene(), ["preview", "standard"], tmp_path, repeats=2)
    assert result["rows"][0]["error_pct"] is None and result["rows"][1]["error_pct"] == 0.0


def test_single_runs_keep_the_old_table(tmp_path, monkeypatch):
    monkeypatch.setattr(solver.run, "run_case", _fake_run_case([], lambda preset, v: 100.0))
    result = accuracy_study(_scene(), ["preview", "standard"], tmp_path)
    assert all(r["spread_pct"] is None and "members" not in r for r in result["rows"])
    assert "spread" not in (tmp_path / "accuracy_study.md").read_text()


def test_bad_repeats_are_refused(tmp_path):
    with pytest.raises(ValueError, match="repeats"):
        accuracy_study(_scene(), ["preview"], tmp_path, repeats=0)
    with pytest.raises(ValueError, match="perturbation"):
        accuracy_study(_scene(), ["preview"], tmp_path, repeats=2, perturbation=0.5)


def test_the_cli_refuses_bad_repeats_with_a_message(tmp_path):
    import subprocess
    import sys
    scene = tmp_path / "bb.yaml"
    scene.write_text("projectile: bb-4.5\nimpact_velocity_m_s: 179.8\n")
    for extra in (["--repeats", "0"], ["--repeats", "3", "--perturbation", "0.2"]):
        proc = subprocess.run([sys.executable, "-m", "woundsim", "study", "accuracy", str(scene), "--presets", "preview",
                               "-o", str(tmp_path / "study"), *extra], capture_output=True, text=True, timeout=300)
        assert proc.returncode == 2 and "--repeats must be at least 1" in proc.stderr
        assert "Traceback" not in proc.stderr and not (tmp_path / "study").exists()
