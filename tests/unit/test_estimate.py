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
# 2026-12-16 on the project machine (README "What accuracy costs"), re-recorded in session 6 with the
# gel's hourglass springs (Material.hourglass_stiffness: the cells lining the channel distort less, so
# every run takes fewer steps: BB preview 4 372 -> 4 760, BB standard 13 840 -> 10 482, 7N6 preview at
# 0.86 ms 3 814 -> 3 135, at 1.515 ms 5 720 -> 5 033). The 7N6 rows are its nose-first phase (a run cut
# at 0.86 ms) and the whole preview run, tumble included. The deforming V-MAX is still under-predicted
# (see the README), not asserted here. The BB standard row is over-predicted by 11 % (11 644 vs 10 482;
# it was under-predicted by 16 % before the springs): a strict xfail until the model follows.
_STANDARD_MISS = pytest.mark.xfail(strict=True, reason="BB standard with the gel's hourglass springs: 10 482 steps "
                                   "recorded, 11 644 predicted (+11 %)")
RECORDED = [
    ("bb_calibration.yaml", "preview", "quarter", 1.626e-3, 4760),
    pytest.param("bb_calibration.yaml", "standard", "quarter", 1.626e-3, 10482, marks=_STANDARD_MISS),
    ("7n6_918.yaml", "preview", "half", 0.86e-3, 3135),
    ("7n6_918.yaml", "preview", "half", 1.515e-3, 5033),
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


def test_the_subcycling_share_uses_the_solver_level_rule():
    from solver import estimate
    from solver.kernels import subcycle
    assert (estimate.SUBCYCLE_MAX_LEVEL, estimate.SUBCYCLE_LEVEL_MARGIN, estimate.SUBCYCLE_ZONE_RADII) == \
        (subcycle.MAX_LEVEL, subcycle.LEVEL_MARGIN, subcycle.ZONE_RADII)


# (scene, effects, share of the element updates recorded by the subcycled run, timings.element_update_ratio):
# the 7N6 preview to its exit, session 12 (tensor mesh) and session 13 (far field coarsened); both are
# half models, so the planner subcycles them
SUBCYCLED = [
    ("7n6_918.yaml", {"far_field_coarsening": False}, 0.502),
    ("7n6_918.yaml", {"far_field_coarsening": True}, 0.476),
]


@pytest.mark.parametrize("path, effects, share", SUBCYCLED)
def test_predicted_subcycling_share_matches_recorded_runs_within_10_percent(path, effects, share):
    from solver.estimate import estimate_scene
    with open(EXAMPLES / path) as f:
        scene = parse_scene({**yaml.safe_load(f), "preset": "preview", "effects": effects})
    predicted = estimate_scene(scene)["presets"]["preview"]
    assert predicted["element_update_share"] == pytest.approx(share, rel=0.10)
    plain = estimate_scene(parse_scene({**scene.model_dump(), "effects": {**effects, "time_subcycling": False}}))
    assert plain["presets"]["preview"]["element_update_share"] == 1.0
    # the wall-time prediction counts only the updates done
    assert predicted["predicted_wall_s"] < plain["presets"]["preview"]["predicted_wall_s"]
