"""The effects planner keeps each effect where the scene calls for it and drops it where it does
not (issue #7), and says why; forced decisions are marked as such."""
import pytest

from solver.effects import RIGID_PRESSURE_FRACTION, plan_effects
from solver.scene import parse_scene


def _plan(**scene):
    effects = plan_effects(parse_scene(scene))
    return effects, {d.name: d for d in effects.decisions}


def test_calibration_bb_is_a_rigid_quarter_model_without_metal_physics():
    effects, why = _plan(projectile="bb-4.5", impact_velocity_m_s=179.8,
                         block={"length_mm": 150, "width_mm": 80, "height_mm": 80})
    assert effects.model_extent == "quarter"
    assert effects.rigid_projectile is True
    assert not effects.thermal_softening and not effects.strain_rate and not effects.spin
    assert "MPa" in why["rigid_projectile"].reason and "quarter" in why["model_extent"].reason


def test_7n6_at_918_is_rigid_but_at_1500_it_deforms():
    # mean nose pressure N ρ v²: 0.033 · 1030 · 918² = 29 MPa < 20 % of the 350 MPa jacket;
    # at 1500 m/s 76 MPa > 70 MPa
    slow, why_slow = _plan(projectile="7n6", impact_velocity_m_s=918)
    fast, why_fast = _plan(projectile="7n6", impact_velocity_m_s=1500)
    assert slow.rigid_projectile is True and "29 MPa" in why_slow["rigid_projectile"].reason
    assert fast.rigid_projectile is False and "76 MPa" in why_fast["rigid_projectile"].reason
    assert fast.thermal_softening and fast.strain_rate          # deforming metal heats and is rate-hardened
    assert RIGID_PRESSURE_FRACTION * 350e6 == pytest.approx(70e6)


def test_expanding_bullet_and_lead_sphere_deform():
    vmax, why = _plan(projectile="vmax-5.45", impact_velocity_m_s=918)
    assert vmax.rigid_projectile is False and "polymer-tip" in why["rigid_projectile"].reason
    lead, _ = _plan(projectile={"type": "sphere", "diameter_mm": 6, "material": "lead"}, impact_velocity_m_s=1000)
    assert lead.rigid_projectile is False
    steel, _ = _plan(projectile={"type": "sphere", "diameter_mm": 6, "material": "steel-1006"},
                     impact_velocity_m_s=180)
    assert steel.rigid_projectile is True


def test_a_sphere_is_judged_on_its_own_material():
    # at 180 m/s the nose pressure 0.5 · 1030 · 180² = 17 MPa is far below a steel yield but 70 %
    # of the lead's 24 MPa: a lead sphere deforms where a steel one stays rigid
    lead, why = _plan(projectile={"type": "sphere", "diameter_mm": 10, "material": "lead"}, impact_velocity_m_s=180)
    assert lead.rigid_projectile is False and "lead" in why["rigid_projectile"].reason
    steel, why = _plan(projectile={"type": "sphere", "diameter_mm": 10, "material": "steel-bb"},
                       impact_velocity_m_s=180)
    assert steel.rigid_projectile is True and "steel-bb" in why["rigid_projectile"].reason


@pytest.mark.parametrize("scene, extent", [
    ({"yaw_deg": 0, "spin": False}, "quarter"),
    ({"yaw_deg": 3, "spin": False}, "half"),                         # yaw in the x-z plane
    ({"yaw_deg": 3, "spin": False, "yaw_plane_deg": 45}, "full"),    # yaw out of the symmetry planes
    ({"yaw_deg": 3, "spin": True}, "full"),                          # spin: 3-D precession
    ({"yaw_deg": 0, "spin": False, "impact_offset_mm": [0, 5]}, "full"),
    ({"yaw_deg": 0, "spin": False, "obliquity_deg": 30}, "half"),
    ({"yaw_deg": 0, "spin": False, "block": {"length_mm": 300, "width_mm": 120, "height_mm": 100}}, "half"),
])
def test_model_extent_follows_the_symmetry_of_the_shot(scene, extent):
    effects, _ = _plan(projectile="7n6", impact_velocity_m_s=918, **scene)
    assert effects.model_extent == extent


def test_spin_only_where_it_acts():
    no_yaw, why = _plan(projectile="7n6", yaw_deg=0, spin=True)
    assert no_yaw.spin is False and "zero yaw" in why["spin"].reason
    yawed, why = _plan(projectile="7n6", yaw_deg=2, spin=True)
    assert yawed.spin is True and "rad/s" in why["spin"].reason
    sphere, why = _plan(projectile="bb-4.5", impact_velocity_m_s=180, block={"width_mm": 80, "height_mm": 80})
    assert sphere.spin is False and "sphere" in why["spin"].reason


def test_shock_eos_and_friction_only_where_they_matter():
    fast, _ = _plan(projectile="7n6", impact_velocity_m_s=918)
    assert fast.shock_eos is True and fast.friction is False
    creeping, why = _plan(projectile="bb-4.5", impact_velocity_m_s=5, block={"width_mm": 80, "height_mm": 80})
    assert creeping.shock_eos is False and "within" in why["shock_eos"].reason
    rough, _ = _plan(projectile="7n6", friction_coefficient=0.1)
    assert rough.friction is True


def test_forced_decisions_are_kept_and_marked():
    effects, why = _plan(projectile="7n6", impact_velocity_m_s=918,
                         effects={"rigid_projectile": False, "model_extent": "full"})
    assert effects.rigid_projectile is False and effects.model_extent == "full"
    assert why["rigid_projectile"].forced and "planner: True" in why["rigid_projectile"].reason
    assert why["model_extent"].forced and not why["shock_eos"].forced


def test_far_field_coarsening_is_planned_with_its_reason_and_can_be_forced_off():
    effects, why = _plan(projectile="7n6", impact_velocity_m_s=918)
    assert effects.far_field_coarsening is True and "longer along the shot line" in why["far_field_coarsening"].reason
    effects, why = _plan(projectile="7n6", impact_velocity_m_s=918, effects={"far_field_coarsening": False})
    assert effects.far_field_coarsening is False and why["far_field_coarsening"].forced


def test_far_field_coarsening_is_dropped_for_a_yawed_bullet_that_can_tumble_off_the_line():
    effects, why = _plan(projectile="7n6", impact_velocity_m_s=918, yaw_deg=1.5, spin=False)
    assert effects.far_field_coarsening is False and "tumbles" in why["far_field_coarsening"].reason


def test_time_subcycling_is_on_for_quarter_and_half_models_and_off_for_the_full_model():
    effects, why = _plan(projectile="7n6", impact_velocity_m_s=918)
    assert effects.model_extent == "quarter" and effects.time_subcycling is True
    assert "every 2nd or 4th step" in why["time_subcycling"].reason and "within 1.6 %" in why["time_subcycling"].reason
    effects, why = _plan(projectile="7n6", impact_velocity_m_s=918, yaw_deg=1.5, spin=False)
    assert effects.model_extent == "half" and effects.time_subcycling is True
    effects, why = _plan(projectile="bb-4.5", impact_velocity_m_s=179.8, effects={"model_extent": "full"})
    assert effects.time_subcycling is False and "-3.7 %" in why["time_subcycling"].reason
    effects, why = _plan(projectile="bb-4.5", impact_velocity_m_s=179.8, effects={"model_extent": "full",
                                                                                 "time_subcycling": True})
    assert effects.time_subcycling is True and why["time_subcycling"].forced
    effects, why = _plan(projectile="bb-4.5", impact_velocity_m_s=179.8, effects={"time_subcycling": False})
    assert effects.time_subcycling is False and why["time_subcycling"].forced
    # a deformable projectile stays plain (the V-MAX's validation missed with subcycling)
    effects, why = _plan(projectile="vmax-5.45", impact_velocity_m_s=918, spin=False)
    assert effects.model_extent == "quarter" and effects.rigid_projectile is False
    assert effects.time_subcycling is False and "158.5 mm" in why["time_subcycling"].reason
