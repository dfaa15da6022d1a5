"""A scene runs end to end through `woundsim run`, and every result file exists, reads back and
makes sense (issue #4). Small coarse scenes, so the whole pipeline runs in seconds."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import vtk

from solver.output.vtkhdf import read_result
from solver.report import compare_cases
from solver.run import run_case
from solver.scene import parse_scene

ROOT = Path(__file__).resolve().parents[2]


def _check_case_folder(folder: Path, projectile_name: str):
    summary = json.loads((folder / "summary.json").read_text())
    for name in ("result.vtkhdf", "web/manifest.json", "plots/depth_vs_time.png", "plots/depth_vs_time.svg",
                 "plots/velocity_and_yaw.png", "plots/stressed_zone.png", "plots/section_maps.png"):
        path = folder / name
        assert path.exists() and path.stat().st_size > 500, name
    # the result file opens in VTK's own reader (what ParaView uses) with all snapshots
    reader = vtk.vtkHDFReader()
    reader.SetFileName(str(folder / "result.vtkhdf"))
    reader.UpdateInformation()
    assert reader.GetNumberOfSteps() >= 2
    reader.SetStep(reader.GetNumberOfSteps() - 1)
    reader.Update()
    grid = reader.GetOutput()
    for array in ("von_mises", "alive", "material_id"):
        assert grid.GetCellData().GetArray(array) is not None, array
    assert grid.GetPointData().GetArray("displacement") is not None
    result = read_result(folder / "result.vtkhdf")
    t = np.asarray(result.histories["time"])
    assert len(t) > 5 and np.all(np.diff(t) > 0), "history time must increase"
    assert result.history_units["bullet_front_z"] == "m" and result.history_units["time"] == "s"
    assert result.histories["bullet_front_z"][-1] > result.histories["bullet_front_z"][0], "the projectile moved"
    h = summary["histories"]
    assert len(h["time_ms"]) == len(h["depth_mm"]) == len(h["speed_m_s"]) == len(h["stressed_zone_diameter_mm"])
    assert np.all(np.diff(h["time_ms"]) > 0)
    manifest = json.loads((folder / "web/manifest.json").read_text())
    assert len(manifest["snapshots"]) >= 2
    assert summary["headline"]["max_energy_balance_error"] < 0.02
    assert {e["name"] for e in summary["effects"]} >= {"model_extent", "rigid_projectile", "shock_eos"}
    return summary


def test_woundsim_run_cli_writes_every_file(tmp_path):
    out = tmp_path / "bb"
    proc = subprocess.run([sys.executable, "-m", "woundsim", "run", str(ROOT / "examples/bb_small_preview.yaml"),
                           "-o", str(out)], capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "100.0 %" in proc.stderr          # the progress bar reached the end
    summary = _check_case_folder(out, "BB")
    assert summary["headline"]["exited"] is False
    # a preview result says that the gel is calibrated at standard (solver/presets.py accuracy_cautions)
    assert [c["code"] for c in summary["headline"]["accuracy_cautions"]] == ["gel_calibrated_at_standard"]
    proc = subprocess.run([sys.executable, "-m", "woundsim", "report", str(out)], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "caution: The gelatin's strength is calibrated" in proc.stdout


@pytest.mark.parametrize("bullet, rigid", [("7n6", True), ("vmax-5.45", False)])
def test_small_bullet_scene_runs_end_to_end(tmp_path, bullet, rigid):
    scene = parse_scene({"projectile": bullet, "impact_velocity_m_s": 918, "preset": "preview",
                         "block": {"length_mm": 40, "width_mm": 20, "height_mm": 20}, "end_time_ms": 0.015,
                         "title": bullet})
    run_case(scene, tmp_path / bullet)
    summary = _check_case_folder(tmp_path / bullet, bullet)
    # planner: the 7N6's ogive sees a mean nose pressure of ~29 MPa against a 350 MPa steel jacket
    # (rigid); the V-MAX's polymer tip ~105 MPa against 70 MPa (deforms)
    assert summary["model"]["rigid_projectile"] is rigid


def test_compare_draws_both_cases_on_one_plot(tmp_path):
    cases = {}
    for bullet in ("7n6", "vmax-5.45"):
        scene = parse_scene({"projectile": bullet, "impact_velocity_m_s": 918, "preset": "preview",
                             "block": {"length_mm": 40, "width_mm": 20, "height_mm": 20}, "end_time_ms": 0.01})
        cases[bullet.upper()] = run_case(scene, tmp_path / bullet)
    written = compare_cases(cases, tmp_path / "compare")
    svg = next(p for p in written if p.name == "compare_stressed_zone.svg").read_text()
    assert "7N6" in svg and "VMAX-5.45" in svg.upper()


def test_woundsim_run_small_7n6_scene(tmp_path):
    """The issue's check: a small coarse 7N6 scene from `woundsim run` with every file."""
    scene = tmp_path / "7n6.yaml"
    scene.write_text("title: 7N6 coarse\nprojectile: 7n6\nimpact_velocity_m_s: 918\npreset: preview\n"
                     "block: {length_mm: 40, width_mm: 20, height_mm: 20}\nend_time_ms: 0.015\n")
    out = tmp_path / "7n6"
    proc = subprocess.run([sys.executable, "-m", "woundsim", "run", str(scene), "-o", str(out)],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-2000:]
    _check_case_folder(out, "7N6")
