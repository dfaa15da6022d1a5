"""The Scene model: defaults, shorthand, and every invalid field named with its rule."""
import pytest

from solver.scene import Scene, SceneError, load_scene, parse_scene


def test_defaults_are_the_seed_paper_7n6_shot():
    s = Scene()
    assert s.projectile.id == "7n6" and s.impact_velocity_m_s == 918.0
    assert s.block.length_mm == 300.0


def test_projectile_shorthand_and_sphere():
    assert parse_scene({"projectile": "bb-4.5"}).projectile_info().mass == pytest.approx(0.375e-3, rel=0.01)
    s = parse_scene({"projectile": {"type": "sphere", "diameter_mm": 4.5}, "impact_velocity_m_s": 179.8})
    assert s.projectile_info().diameter == pytest.approx(4.5e-3)


def test_every_bad_field_is_named():
    with pytest.raises(SceneError) as exc:
        parse_scene({"impact_velocity_m_s": -5, "projectile": "nope", "yaw_deg": 120, "preset": "ultra"})
    fields = {e["field"] for e in exc.value.errors}
    assert {"impact_velocity_m_s", "projectile.id", "yaw_deg", "preset"} <= fields
    assert "greater than 0" in str(exc.value)


def test_block_smaller_than_bullet_is_refused():
    with pytest.raises(SceneError, match="twice the projectile diameter"):
        parse_scene({"block": {"width_mm": 10, "height_mm": 10, "length_mm": 100}})


def test_unknown_field_is_refused():
    with pytest.raises(SceneError, match="velocity"):
        parse_scene({"velocity": 900})


def test_yaml_round_trip(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text("projectile: 7n6\nimpact_velocity_m_s: 900\nblock: {length_mm: 200}\n")
    assert load_scene(p).block.length_mm == 200
