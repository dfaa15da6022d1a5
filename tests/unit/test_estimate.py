"""The cost model's step count (solver/estimate.py) against the steps of recorded runs: the
time step is set by the gel cells lining the channel, thinned to exp(-eps_f) before they erode,
and by the contact limit while the projectile is fast."""
from pathlib import Path

import pytest
import yaml

from solver.effects import plan_effects
from solver.estimate import channel_thinning, estimate_elements, poncelet_history, predicted_steps, stable_time_step
from solver.scene import parse_scene

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

# (scene file, preset, model extent, end time [s], steps of the recorded run), re-recorded in session 28
# (2026-12-24) after the subcycled cycle's step became the fraction of the stable one that costs least
# (solver/cycle_step.py; `woundsim run`, 2 threads): all four runs are subcycled (the planner's quarter and half
# models of rigid projectiles), and the prediction takes the same choice of step (predicted_steps(...,
# subcycled=)). The 7N6 rows are a run cut at 0.86 ms and the whole preview run, tumble included, to its exit.
# The deforming V-MAX is under-predicted (see the README), not asserted here. The model thins the shot line's
# cells (the preset's fine size; until session 20 it thinned the mesh's smallest cell, a leftover at the back
# of the block: +27 % on the BB standard, +19.5 % on the 7N6 preview to its exit) by exp(-eps_f) whatever the
# mesh. Before the step choice (session 25, the narrower preview mesh): BB preview 2 867 steps to rest at
# 1.115 ms (3 243 predicted, +13.1 %, a strict xfail then), BB standard 12 288 to 1.452 ms (11 136, -9.4 %),
# 7N6 2 544 to 0.861 ms (2 365, -7.0 %) and 4 324 to its exit at 1.641 ms (4 121, -4.7 %).
def _miss(text):
    return pytest.mark.xfail(strict=True, reason=text)


RECORDED = [
    ("bb_calibration.yaml", "preview", "quarter", 1.1093e-3, 3387),        # 3 233 predicted, -4.5 %
    pytest.param("bb_calibration.yaml", "standard", "quarter", 1.4310e-3, 12348,
                 marks=_miss("BB standard: 12 348 steps to rest at 1.431 ms, 11 054 predicted (-10.5 %; -9.4 % "
                             "before the step choice, within the 10 % by 0.6 %): the run's steps average 0.116 "
                             "us against the model's 0.129 us; the choice of step shortened them by 2 % per "
                             "simulated ms in the run and by 0.7 % in the model")),
    ("7n6_918.yaml", "preview", "half", 0.8624e-3, 2620),                   # 2 553, -2.6 %
    ("7n6_918.yaml", "preview", "half", 1.5580e-3, 4324),                   # 4 148, -4.1 %
]


def _scene(name):
    with open(EXAMPLES / name) as f:
        return parse_scene(yaml.safe_load(f))


@pytest.mark.parametrize("path, preset, extent, t_end, steps", RECORDED)
def test_predicted_steps_match_recorded_runs_within_10_percent(path, preset, extent, t_end, steps):
    scene = _scene(path)
    effects = plan_effects(scene)
    assert effects.model_extent == extent and effects.rigid_projectile and effects.time_subcycling
    _, _, finest = estimate_elements(scene, preset, extent)
    predicted = predicted_steps(scene, preset, True, finest, t_end, poncelet_history(scene)[0],
                                subcycled=(extent, effects.far_field_coarsening))
    assert predicted == pytest.approx(steps, rel=0.10)


def test_time_step_follows_speed_and_cell_size():
    from solver import estimate
    from solver.presets import PRESETS
    scene = _scene("7n6_918.yaml")
    _, _, finest = estimate_elements(scene, "standard", "half")
    fast, slow = (stable_time_step(scene, "standard", True, finest, v) for v in (918.0, 100.0))
    assert fast < slow                                     # contact-limited while fast
    # the thinned cells are the shot line's (the preset's fine size), not the mesh's smallest leftover
    channel = estimate.gel_mesh_parameters(scene, PRESETS["standard"])["fine_size"]
    assert finest < channel                                              # the leftover cells at the back
    gel_limited = PRESETS["standard"].time_step_safety / (estimate.GEL_C0 + estimate.GEL_S * 0.5 * 100.0)
    assert slow == pytest.approx(gel_limited * channel * channel_thinning(scene))
    # a leftover thinner than the thinned channel cell limits the step at its own size
    assert stable_time_step(scene, "standard", True, 0.1e-3, 100.0) == pytest.approx(gel_limited * 0.1e-3)
    assert stable_time_step(scene, "standard", False, finest) < fast      # thin jacket cells
    assert channel_thinning(scene) == pytest.approx(0.4066, abs=1e-4)     # exp(-0.9)


def test_the_subcycling_share_uses_the_solver_level_rule():
    from solver import estimate
    from solver.kernels import subcycle
    assert (estimate.SUBCYCLE_MAX_LEVEL, estimate.SUBCYCLE_LEVEL_MARGIN, estimate.SUBCYCLE_ZONE_RADII) == \
        (subcycle.MAX_LEVEL, subcycle.LEVEL_MARGIN, subcycle.ZONE_RADII)


# (scene, effects, share of the element updates recorded by the subcycled run, timings.element_update_ratio):
# the 7N6 preview to its exit, both half models, so the planner subcycles them. Session 28, with the cycle's
# step chosen to cost least (solver/cycle_step.py): 0.539 (tensor mesh, the planner's choice for a tumbling
# bullet, 4 324 steps to 1.558 ms) and 0.552 (far field coarsened, 27 170 elements, 5 160 steps to 1.941 ms)
# against 0.492 and 0.487 predicted (-8.7 %, -11.7 %). The model puts every undeformed cell at the level its
# step allows; in the runs 3 400-6 500 cells stretched in the cavity wall stay at level 0 as well. Session 25
# (stable steps, the narrower preview mesh): 0.634 and 0.659 against 0.679 and 0.644 predicted (+7.1 %,
# -2.2 %). Session 21 on the wider mesh: 0.653 and 0.603 against 0.675 and 0.637. Sessions 17-20: 0.607 and
# 0.617 recorded against 0.496 and 0.475 (-18 %, -23 %, strict xfails then): the model's step history, from
# the smallest leftover cell, was too short, which put too many cells on the coarse levels.
SUBCYCLED = [
    ("7n6_918.yaml", {"far_field_coarsening": False}, 0.539),
    pytest.param("7n6_918.yaml", {"far_field_coarsening": True}, 0.552,
                 marks=_miss("7N6 preview, far field coarsened: 0.552 of the element updates recorded, 0.487 "
                             "predicted (-11.7 %): the cavity wall's stretched cells, at level 0 in the run, are "
                             "not in the model")),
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


@pytest.mark.parametrize("preset", ["preview", "reference"])
def test_the_model_steps_at_the_safety_factor_of_its_preset(preset):
    """The estimate counts a preset's steps at its time-step safety factor, so the model must step at it
    too (until session 29 every model kept its default 0.9: `reference` asks for 0.8)."""
    from solver.builder import build_case
    from solver.presets import PRESETS
    scene = parse_scene({"projectile": "bb-4.5", "impact_velocity_m_s": 179.8, "preset": preset,
                         "block": {"length_mm": 20, "width_mm": 12, "height_mm": 12}})
    assert build_case(scene).model.time_step_safety == PRESETS[preset].time_step_safety
