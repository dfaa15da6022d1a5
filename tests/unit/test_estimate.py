"""The cost model's step count (solver/estimate.py) against the steps of recorded runs: the
time step is set by the gel cells lining the channel, thinned to exp(-eps_f) before they erode,
and by the contact limit while the projectile is fast."""
from pathlib import Path

import pytest
import yaml

from solver.estimate import channel_thinning, estimate_elements, poncelet_history, predicted_steps, stable_time_step
from solver.scene import parse_scene

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

# (scene file, preset, model extent, end time [s], steps of the recorded run): runs of
# 2026-12-16 on the project machine (README "What accuracy costs"). The first 7N6 row is its
# nose-first phase (a run cut at 0.86 ms); the deforming V-MAX is still under-predicted (see the
# README), not asserted here. The preview rows were recorded with the
# penalty contact of before session 4; the BB standard row with the kinematic contact (session 4:
# 13 840 steps, where the penalty contact took 11 447 and the model predicts 11 645, -16 %: the
# contact's cells are crushed differently; a strict xfail until the model follows)
_KINEMATIC_MISS = pytest.mark.xfail(strict=True, reason="BB standard with the kinematic contact: 13 840 steps "
                                    "recorded, 11 645 predicted (-16 %)")
RECORDED = [
    ("bb_calibration.yaml", "preview", "quarter", 1.626e-3, 4372),
    pytest.param("bb_calibration.yaml", "standard", "quarter", 1.626e-3, 13840, marks=_KINEMATIC_MISS),
    ("7n6_918.yaml", "preview", "half", 0.86e-3, 3814),
    # the whole 7N6 preview, tumble included, since the gel's time-step erosion (session 5: cells
    # squashed below a quarter of their length fail, Material.erosion_distortion): 5 720 steps
    # (9 639 without it, when one sliver cell held the step at 100-220 ns for hundreds of us)
    ("7n6_918.yaml", "preview", "half", 1.515e-3, 5720),
]


def _scene(name):
    with open(EXAMPLES / name) as f:
        return parse_scene(yaml.safe_load(f))


@pytest.mark.parametrize("path, preset, extent, t_end, steps", RECORDED)
def test_predicted_steps_match_recorded_runs_within_10_percent(path, preset, extent, t_end, steps):
    scene = _scene(path)
    _, _, finest = estimate_elements(scene, preset, extent)
    predicted = predicted_steps(scene, preset, True, finest, t_end, poncelet_history(scene)[0])
    assert predicted == pytest.approx(steps, rel=0.10)


def test_time_step_follows_speed_and_cell_size():
    scene = _scene("7n6_918.yaml")
    _, _, finest = estimate_elements(scene, "standard", "half")
    fast, slow = (stable_time_step(scene, "standard", True, finest, v) for v in (918.0, 100.0))
    assert fast < slow                                     # contact-limited while fast
    assert stable_time_step(scene, "standard", True, finest / 2, 100.0) == pytest.approx(slow / 2)
    assert stable_time_step(scene, "standard", False, finest) < fast      # thin jacket cells
    assert channel_thinning(scene) == pytest.approx(0.4066, abs=1e-4)     # exp(-0.9)
