"""Each result says what its accuracy preset cannot be trusted for (solver/presets.py accuracy_cautions),
from the measured studies: the gel is calibrated at standard, a tumbling bullet is chaotic at preview and
not mesh-converged at standard."""
from solver.presets import CALIBRATED_PRESET, PRESETS, accuracy_cautions


def codes(preset, tumbled):
    return [c["code"] for c in accuracy_cautions(preset, tumbled)]


def test_the_calibrated_preset_of_a_straight_shot_has_no_caution():
    assert CALIBRATED_PRESET in PRESETS
    assert codes("standard", False) == []


def test_other_presets_say_the_gel_is_calibrated_at_standard_and_which_way_they_err():
    assert codes("preview", False) == ["gel_calibrated_at_standard"]
    assert "shorter" in accuracy_cautions("preview", False)[0]["message"]
    for finer in ("fine", "reference"):
        assert codes(finer, False) == ["gel_calibrated_at_standard"]
        assert "87.2 mm at fine" in accuracy_cautions(finer, False)[0]["message"]


def test_a_tumbling_bullet_is_flagged_chaotic_at_preview_and_unconverged_elsewhere():
    assert codes("preview", True) == ["gel_calibrated_at_standard", "tumble_chaotic_at_preview"]
    assert codes("standard", True) == ["tumble_not_mesh_converged"]
    assert codes("fine", True) == ["gel_calibrated_at_standard", "tumble_not_mesh_converged"]
    assert all(c["message"] for p in PRESETS for c in accuracy_cautions(p, True))


def test_the_estimate_says_the_same_before_the_run():
    from solver.estimate import estimate_scene
    from solver.scene import parse_scene
    yawed = parse_scene({"projectile": {"type": "library", "id": "7n6"}, "impact_velocity_m_s": 918.0,
                         "yaw_deg": 1.5, "spin": False})
    presets = estimate_scene(yawed)["presets"]
    assert [c["code"] for c in presets["standard"]["cautions"]] == ["tumble_not_mesh_converged"]
    assert presets["standard"]["cautions"][0]["message"].startswith("If the bullet tumbles")
    assert [c["code"] for c in presets["preview"]["cautions"]] == ["gel_calibrated_at_standard",
                                                                   "tumble_chaotic_at_preview"]
    ball = parse_scene({"projectile": {"type": "library", "id": "bb-4.5"}, "impact_velocity_m_s": 179.8})
    assert estimate_scene(ball)["presets"]["standard"]["cautions"] == []
