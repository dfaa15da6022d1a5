"""The contact's projectile-normal option (solver/contact/pairs.align_with_projectile_normals) and the
held-yaw moment study (solver/moment_study.py, `woundsim study moment`)."""
import math

import numpy as np
import pytest

from solver.builder import build_case
from solver.contact.pairs import N_PAIR_COLUMNS, align_with_projectile_normals
from solver.moment_study import moment_study
from solver.scene import parse_scene
from solver.simulation import Simulation

MM = 1e-3
LEAN = {"vtkhdf": False, "vtp": False, "plots": False}


def _tilted_meplat_scene(**extra):
    return parse_scene({"projectile": "7n6", "impact_velocity_m_s": 918.0, "yaw_deg": 3.0, "spin": False,
                        "preset": "standard", "block": {"length_mm": 30, "width_mm": 20, "height_mm": 20},
                        "outputs": LEAN, **extra})


def test_a_pair_is_turned_onto_the_body_normal_with_the_same_closure():
    """One flat body face (outward +z) over nodes 0-3, a gel face (nodes 4-7) whose normal is tilted
    20 deg off -z, and two pairs: node 0 against the gel face (turned: normal -z, depth / cos 20 deg)
    and node 1 against it with the face normal 70 deg off (kept). The scratch is left zero."""
    x = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                  [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float) * MM
    face_nodes = np.zeros((1, 12), np.int32)
    face_nodes[0, :4] = (0, 1, 2, 3)            # counter-clockwise seen from +z: outward +z
    pairs = np.zeros((2, N_PAIR_COLUMNS))
    tilt, steep = math.radians(20.0), math.radians(70.0)
    pairs[0, :12] = (0, 1, 0.25, 0.25, 0.25, 0.25, 0.1 * MM, math.sin(tilt), 0, -math.cos(tilt), 1e-6, 1 * MM)
    pairs[1, :12] = (1, 1, 0.25, 0.25, 0.25, 0.25, 0.1 * MM, math.sin(steep), 0, -math.cos(steep), 1e-6, 1 * MM)
    scratch = np.zeros((8, 3))
    align_with_projectile_normals(pairs, 2, x, face_nodes, np.array([0], np.int64), scratch)
    assert np.allclose(pairs[0, 7:10], (0, 0, -1), atol=1e-15)
    assert pairs[0, 6] == pytest.approx(0.1 * MM / math.cos(tilt), rel=1e-12)
    assert np.allclose(pairs[1, 7:10], (math.sin(steep), 0, -math.cos(steep)))
    assert pairs[1, 6] == 0.1 * MM
    assert not scratch.any()


def _meplat_interior_forces(projectile_normal: bool) -> list[tuple[float, float]]:
    """(lateral, axial) contact force on the 7N6's flat meplat inside r < 0.3 mm, at the end of each
    cycle while it is loaded, the bullet at 3 deg yaw driven into a small block."""
    case = build_case(_tilted_meplat_scene())
    case.contact.projectile_normal = projectile_normal
    model = case.model
    axis = case.initial_axis / np.linalg.norm(case.initial_axis)
    nodes = case.contact.projectile_nodes
    rel = model.x[nodes] - model.x[nodes][np.argmax(model.x[nodes] @ axis)]
    along = rel @ axis
    radial = np.linalg.norm(rel - along[:, None] * axis, axis=1)
    meplat = nodes[(np.abs(along) < 1e-9) & (radial < 0.3 * MM)]
    assert len(meplat) >= 3
    sim = Simulation(model, contact=case.contact, rigid=case.rigid)
    sim.start()
    out = []
    while sim.time < 10e-6:
        sim.advance(math.inf, max_steps=1)       # one cycle (several steps when subcycled)
        f = model.external_force[meplat].sum(axis=0)
        axial = f @ axis
        if abs(axial) > 1.0:
            out.append((float(np.linalg.norm(f - axial * axis)), float(abs(axial))))
    assert len(out) > 10
    return out


def test_with_the_projectile_normal_the_flat_meplat_is_pushed_along_the_axis():
    """The frictionless interface pushes a rigid body along its own surface normal: on the flat
    meplat's interior that is the bullet's axis, where the tilted gel faces of the crater give a
    tangential part without the option (session 30: the mesh artefact that turns the 7N6 at
    `standard`). In most cycles, that is: a pair whose gel face is more than 60 deg off the body's
    normal keeps the face's (PROJECTILE_NORMAL_MIN_COSINE). Measured: median lateral / axial
    1.2e-4 with the option and 0.43 without, over 33 loaded cycles."""
    with_option = np.median([lat / ax for lat, ax in _meplat_interior_forces(True)])
    without = np.median([lat / ax for lat, ax in _meplat_interior_forces(False)])
    assert with_option < 1e-3
    assert without > 0.1


def test_the_moment_study_mirrors_with_the_yaw_plane():
    """The nose tilted towards +x or -x (yaw plane 0 or 180 deg): in the study's own axes the same
    overturning moment and lateral force, within their sampling errors (the two runs are not bitwise
    mirror images: 442 and 446 steps), a positive drag, and the load's distribution along the body.
    Measured: -2.99 +- 0.46 and -3.41 +- 0.64 N m, -267 +- 36 and -325 +- 84 N, drag 2472 and 2585 N;
    a sign slip in the yaw plane's axes would put the two moments 6 N m apart."""
    a, b = (moment_study(_tilted_meplat_scene(yaw_plane_deg=plane), (5.0, 25.0)) for plane in (0.0, 180.0))
    assert a["samples"] > 100 and b["samples"] > 100
    for key in ("overturning_moment", "lateral_force"):
        unit = "_N_m" if key == "overturning_moment" else "_N"
        error = math.hypot(a[f"{key}_stderr{unit}"], b[f"{key}_stderr{unit}"])
        assert abs(a[f"{key}{unit}"] - b[f"{key}{unit}"]) < 3.0 * error
        assert abs(a[f"{key}{unit}"] + b[f"{key}{unit}"]) > 3.0 * error       # not both ~0: a sign would show
    assert a["drag_N"] > 1000.0
    assert b["drag_N"] == pytest.approx(a["drag_N"], rel=0.1)
    assert sum(row["axial_N"] for row in a["load_by_distance_from_nose"]) > 0.0


def test_the_moment_study_refuses_what_it_cannot_hold():
    with pytest.raises(ValueError, match="inside the block"):
        moment_study(_tilted_meplat_scene(), (5.0, 40.0))
    with pytest.raises(ValueError, match="obliquity"):
        moment_study(_tilted_meplat_scene(obliquity_deg=10.0), (5.0, 15.0))


def test_the_cli_reports_a_bad_window_without_a_traceback(capsys, tmp_path):
    from woundsim.cli import main
    scene = tmp_path / "s.yaml"
    scene.write_text("projectile: 7n6\nimpact_velocity_m_s: 918\nblock: {length_mm: 30, width_mm: 20, height_mm: 20}\n")
    assert main(["study", "moment", str(scene), "--window-mm", "5"]) == 2
    assert "--window-mm must be START,END" in capsys.readouterr().err
    assert main(["study", "moment", str(scene), "--window-mm", "5,40"]) == 2
    assert "inside the block" in capsys.readouterr().err


def test_the_experiment_script_runs_the_study_on_a_changed_scene(tmp_path):
    """scripts/preset_experiment.py --moment-window-mm: the study on a scene with the 7N6's meplat, the gel
    and the contact normal changed in that process only (a subprocess here, so nothing leaks)."""
    import json
    import subprocess
    import sys
    from pathlib import Path
    root = Path(__file__).resolve().parents[2]
    scene = tmp_path / "s.yaml"
    scene.write_text("projectile: 7n6\nimpact_velocity_m_s: 918\nyaw_deg: 3\nspin: false\n"
                     "block: {length_mm: 30, width_mm: 20, height_mm: 20}\n")
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, str(root / "scripts" / "preset_experiment.py"), str(scene), str(out),
                           "--preset", "preview", "--meplat-radius-mm", "0.3", "--projectile-normal",
                           "--gel-erosion-strain", "none", "--moment-window-mm", "5,15", "--threads", "1"],
                          capture_output=True, text=True, timeout=600, cwd=root)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "erosion strain None" in done.stdout and "contact normal: projectile" in done.stdout
    result = json.loads((out / "moment_study.json").read_text())
    assert result["projectile_normal"] is True and result["preset"] == "preview" and result["samples"] > 5
    assert math.isfinite(result["overturning_moment_N_m"]) and result["drag_N"] > 0.0
