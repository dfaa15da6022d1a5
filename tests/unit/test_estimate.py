"""The cost model's step count (solver/estimate.py) against the steps of recorded runs: the
time step is set by the gel cells lining the channel, thinned to exp(-eps_f) before they erode,
and by the contact limit while the projectile is fast."""
from pathlib import Path

import pytest
import yaml

from solver.estimate import channel_thinning, estimate_elements, poncelet_history, predicted_steps, stable_time_step
from solver.scene import parse_scene

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

# (scene file, preset, model extent, end time [s], steps of the recorded run): re-recorded in session 17
# (2026-12-20) with the calibrated gel of session 16 (G 2.55 MPa, flow stress 0.8 MPa), the narrow-core
# standard and the level-0 subcycling zone of 6 projectile radii (`woundsim run`, 1 thread; README "What
# accuracy costs"). The 7N6 rows are its nose-first phase (a run cut at 0.86 ms) and the whole preview run,
# tumble included, to its exit. The deforming V-MAX is under-predicted (see the README), not asserted here.
# The cost model has no gel-strength term and takes the smallest cell (at standard the 0.375 mm leftover
# at the back of the 150 mm block, not the 0.5625 mm core) as the one the channel thins: three rows are
# over-predicted beyond 10 % and marked strict xfails with what was measured. Before (sessions 6-16, gel
# G 0.85 MPa, 0.5 MPa, old presets): BB preview 4 760 steps to 1.626 ms, BB standard 10 482 (11 644
# predicted), 7N6 preview 3 135 at 0.86 ms and 5 033 at 1.515 ms, all within 10 % but the BB standard.
def _miss(text):
    return pytest.mark.xfail(strict=True, reason=text)


RECORDED = [
    pytest.param("bb_calibration.yaml", "preview", "quarter", 1.1285e-3, 2896,
                 marks=_miss("BB preview, calibrated gel: 2 896 steps to rest at 1.128 ms, 3 279 predicted (+13 %)")),
    pytest.param("bb_calibration.yaml", "standard", "quarter", 1.3732e-3, 12432,
                 marks=_miss("BB standard, calibrated gel: 12 432 steps to rest at 1.373 ms, 15 830 predicted (+27 %): "
                             "the model thins the 0.375 mm leftover cell, not the 0.5625 mm core")),
    ("7n6_918.yaml", "preview", "half", 0.8613e-3, 3024),
    pytest.param("7n6_918.yaml", "preview", "half", 1.9410e-3, 5612,
                 marks=_miss("7N6 preview to its exit at 1.94 ms: 5 612 steps, 6 706 predicted (+19.5 %; session 20, "
                             "with the contact's cap on held projectile pairs; before it 5 960 steps to 2.11 ms, 7 245 "
                             "predicted, +22 %): the tumbling bullet's slow exit phase")),
]
# Session 20 (the contact's cap on held projectile pairs, solver/contact/kinematic.py): the BB preview row
# re-run gives the same 2 896 steps (the quarter-model rigid BB did not change); the 7N6 row to its exit was
# re-recorded (`woundsim run examples/7n6_918.yaml --preset preview`, 1 thread); the BB standard (12 332
# steps in `woundsim verify --slow`, end time not kept) and the 7N6 cut at 0.86 ms were not re-run.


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
# the 7N6 preview to its exit, both half models, so the planner subcycles them. Session 17 (calibrated gel,
# level-0 zone 6 projectile radii): 0.607 (tensor mesh, to 2.114 ms) and 0.617 (far field coarsened, to
# 2.141 ms) against 0.496 and 0.475 predicted (-18 %, -23 %): the estimate takes the projectile's box nose
# first on the shot line, while the tumbling bullet's box, and the level-0 zone around it, grows as it turns
# sideways, which the wider zone makes count more. Before: 0.502 and 0.476 (sessions 12 and 13, zone 4 radii),
# both within 10 %.
_SHARE_MISS = ("7N6 preview, subcycled share of the element updates {} recorded, {} predicted ({}): the "
               "tumbling bullet's level-0 zone")
SUBCYCLED = [
    pytest.param("7n6_918.yaml", {"far_field_coarsening": False}, 0.607,
                 marks=_miss(_SHARE_MISS.format(0.607, 0.496, "-18 %"))),
    pytest.param("7n6_918.yaml", {"far_field_coarsening": True}, 0.617,
                 marks=_miss(_SHARE_MISS.format(0.617, 0.475, "-23 %"))),
]


def _subcycled_preview(path, effects):
    from solver.estimate import estimate_scene
    with open(EXAMPLES / path) as f:
        scene = parse_scene({**yaml.safe_load(f), "preset": "preview", "effects": effects})
    return scene, estimate_scene(scene)["presets"]["preview"]


@pytest.mark.parametrize("path, effects, share", SUBCYCLED)
def test_predicted_subcycling_share_matches_recorded_runs_within_10_percent(path, effects, share):
    _, predicted = _subcycled_preview(path, effects)
    assert predicted["element_update_share"] == pytest.approx(share, rel=0.10)


@pytest.mark.parametrize("effects", [{"far_field_coarsening": False}, {"far_field_coarsening": True}])
def test_the_wall_time_prediction_counts_only_the_subcycled_updates(effects):
    from solver.estimate import estimate_scene
    scene, predicted = _subcycled_preview("7n6_918.yaml", effects)
    assert 0.0 < predicted["element_update_share"] < 1.0
    plain = estimate_scene(parse_scene({**scene.model_dump(), "effects": {**effects, "time_subcycling": False}}))
    assert plain["presets"]["preview"]["element_update_share"] == 1.0
    # the wall-time prediction counts only the updates done
    assert predicted["predicted_wall_s"] < plain["presets"]["preview"]["predicted_wall_s"]
