"""The deformable projectile's frontal area ratio (solver/case_recorder.CaseRecorder.frontal_area_ratio,
the V-MAX's mushrooming criterion >= 1.5x in issue #3) is taken over the undeformed mesh's own frontal
area: the BB's faceted sphere mesh has its widest nodes 2.3 % outside the nominal radius, which read as
1.046 on a ball that never deformed (every deformable BB run up to session 17)."""
import pytest

from solver.builder import build_case
from solver.case_recorder import CaseRecorder
from solver.scene import parse_scene


@pytest.mark.parametrize("projectile, extent", [("bb-4.5", "quarter"), ("bb-4.5", "full"), ("vmax-5.45", "half")])
def test_an_undeformed_projectile_presents_its_initial_area_and_a_widened_one_more(tmp_path, projectile, extent):
    scene = parse_scene({"projectile": projectile, "impact_velocity_m_s": 180.0, "preset": "preview",
                         "block": {"length_mm": 20, "width_mm": 30, "height_mm": 30},
                         "effects": {"rigid_projectile": False, "model_extent": extent},
                         "outputs": {"vtkhdf": False, "vtp": False, "plots": False}})
    case = build_case(scene)
    recorder = CaseRecorder(case, tmp_path, 1e-5)
    assert recorder.frontal_area_ratio() == pytest.approx(1.0, abs=1e-12)
    # widen the projectile by 20 % about its axis (the shot line x = y = 0): the area grows by 1.44
    p = case.projectile_node_ids
    m = case.model
    m.x[p, :2] = 1.2 * m.x0[p, :2]
    assert recorder.frontal_area_ratio() == pytest.approx(1.44, rel=1e-9)
