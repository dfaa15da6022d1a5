"""Developer experiment: run a scene with one accuracy preset's mesh and the default gel's constants changed
in this process only, and print the headline, the cost and the speed at depth.

The mesh and calibration studies of issue #7 (README "What accuracy costs", sessions 15-16) were run with
this script so that their figures can be re-measured exactly; nothing it changes is written anywhere, and a
case run through `woundsim run`, the worker or the API always uses solver/presets.py and
solver/reference/materials.py as they are. Example (the session-16 candidate `standard` with the re-fitted
gel):

    .venv/bin/python scripts/preset_experiment.py examples/bb_calibration.yaml /tmp/bb --preset standard \\
        --elements-per-diameter 8 --fine-radius-diameters 1 --growth 1.3 --max-element-mm 8 \\
        --gel-shear-mpa 2.55 --gel-yield-mpa 0.8 --threads 2

With --moment-window-mm it runs `woundsim study moment` (solver/moment_study.py) on the changed scene instead
of the case; session 30's held-yaw figures with a sharper 7N6 nose, for instance:

    .venv/bin/python scripts/preset_experiment.py examples/7n6_held_yaw.yaml /tmp/m --preset fine \\
        --meplat-radius-mm 0.2 --projectile-normal --moment-window-mm 20,50 --threads 1
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

DEPTHS_MM = (10, 20, 40, 60, 80, 100, 150, 200, 250)
HEADLINE = ("exited", "depth_of_penetration_mm", "max_depth_mm", "exit_velocity_m_s", "exit_time_ms",
            "neck_length_mm", "max_yaw_deg", "max_stressed_zone_diameter_mm", "max_energy_balance_error",
            "hourglass_to_internal_work", "max_penetration_to_element_size")
TIMINGS = ("elements", "steps", "time_loop_s", "total_s", "ns_per_element_cycle", "element_update_ratio",
           "stop_reason", "end_time_ms", "threads")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene", help="scene YAML file")
    ap.add_argument("out", help="output folder of the case")
    ap.add_argument("--preset", default="standard", help="the preset to change and run (default standard)")
    ap.add_argument("--elements-per-diameter", type=float, help="gel cells per projectile diameter in the core")
    ap.add_argument("--fine-radius-diameters", type=float, help="radius of the uniformly fine core [diameters]")
    ap.add_argument("--growth", type=float, help="transverse growth of the cells outside the core")
    ap.add_argument("--max-element-mm", type=float, help="largest gel cell [mm]")
    ap.add_argument("--projectile-elements-per-radius", type=int,
                    help="cells per radius of the projectile's own mesh (a rigid one's facets too)")
    ap.add_argument("--gel-yield-mpa", type=float, help="flow stress of the default gel [MPa]")
    ap.add_argument("--gel-shear-mpa", type=float, help="shear modulus of the default gel [MPa]")
    ap.add_argument("--gel-erosion-strain", help="plastic strain at which the default gel erodes, or 'none'")
    ap.add_argument("--gel-erosion-distortion",
                    help="time-step length over its undeformed value below which the default gel erodes, or 'none'")
    ap.add_argument("--impact-velocity", type=float, help="impact velocity [m/s] instead of the scene's")
    ap.add_argument("--meplat-radius-mm", type=float,
                    help="radius of the 7N6's flat nose tip [mm] (solver/projectiles/library.py, 0.5 as built)")
    ap.add_argument("--projectile-normal", action="store_true",
                    help="push a rigid projectile's nodes along its own surface normal (ContactSet.projectile_normal)")
    ap.add_argument("--moment-window-mm", help="START,END: run `study moment` over these nose depths instead")
    ap.add_argument("--moment-yaw-deg", type=float, help="yaw held by the moment study (default: the scene's)")
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args(argv)

    import yaml
    from solver import presets
    from solver.reference import materials
    from solver.scene import Scene

    changes = {"elements_per_diameter": a.elements_per_diameter, "fine_radius_diameters": a.fine_radius_diameters,
               "transverse_growth": a.growth,
               "max_element_size": None if a.max_element_mm is None else a.max_element_mm * 1e-3,
               "projectile_elements_per_radius": a.projectile_elements_per_radius}
    presets.PRESETS[a.preset] = dataclasses.replace(presets.PRESETS[a.preset],
                                                    **{k: v for k, v in changes.items() if v is not None})
    gel = materials.GELATIN_PRESETS["10pct-4C"]
    if a.gel_yield_mpa is not None:
        gel = gel.with_(strength=dataclasses.replace(gel.strength, yield_stress=a.gel_yield_mpa * 1e6))
    if a.gel_shear_mpa is not None:
        gel = gel.with_(shear_modulus=a.gel_shear_mpa * 1e6)
    if a.gel_erosion_strain is not None:
        gel = gel.with_(erosion_plastic_strain=None if a.gel_erosion_strain == "none" else float(a.gel_erosion_strain))
    if a.gel_erosion_distortion is not None:
        gel = gel.with_(erosion_distortion=None if a.gel_erosion_distortion == "none" else float(a.gel_erosion_distortion))
    materials.GELATIN_PRESETS["10pct-4C"] = gel      # builder.py reads the gel from this table
    if a.meplat_radius_mm is not None:
        from solver.projectiles import library
        library.N6_MEPLAT_RADIUS = a.meplat_radius_mm * 1e-3     # body_7n6 reads it when the bullet is built
    if a.projectile_normal:
        from solver import builder
        build_case = builder.build_case

        def build_with_projectile_normal(scene):
            case = build_case(scene)
            case.contact.projectile_normal = True
            return case
        builder.build_case = build_with_projectile_normal   # run_case and moment_study import it when called

    with open(a.scene) as f:
        scene_dict = yaml.safe_load(f)
    scene_dict["preset"] = a.preset
    if a.impact_velocity is not None:
        scene_dict["impact_velocity_m_s"] = a.impact_velocity
    scene = Scene(**scene_dict)
    print("preset:", presets.PRESETS[a.preset])
    print(f"gel: G {gel.shear_modulus / 1e6:g} MPa, flow stress {gel.strength.yield_stress / 1e6:g} MPa, "
          f"erosion strain {gel.erosion_plastic_strain}, erosion distortion {gel.erosion_distortion}")

    if a.moment_window_mm is not None:
        from solver.moment_study import format_result, moment_study
        if a.moment_yaw_deg is not None:
            scene = Scene(**{**scene.model_dump(), "yaw_deg": a.moment_yaw_deg})
        start, end = (float(v) for v in a.moment_window_mm.split(","))
        result = moment_study(scene, (start, end), projectile_normal=a.projectile_normal, threads=a.threads)
        print(format_result(result))
        Path(a.out).mkdir(parents=True, exist_ok=True)
        (Path(a.out) / "moment_study.json").write_text(json.dumps(result, indent=1))
        return 0

    from solver.run import run_case
    summary = run_case(scene, a.out, threads=a.threads)
    print(json.dumps({k: summary["headline"].get(k) for k in HEADLINE}))
    print(json.dumps({k: summary["timings"].get(k) for k in TIMINGS}))
    _print_speed_at_depth(Path(a.out) / "result.vtkhdf")
    return 0


def _print_speed_at_depth(result: Path) -> None:
    import h5py
    import numpy as np
    with h5py.File(result) as f:
        names: list[str] = []
        f.visit(names.append)
        found = [n for n in names if n.endswith("bullet_front_z")]
        if not found:
            print("no projectile history in", result)
            return
        group = f[found[0].rsplit("/", 1)[0]]
        front = group["bullet_front_z"][:]
        speed = np.linalg.norm(np.stack([group[k][:] for k in ("bullet_vx", "bullet_vy", "bullet_vz")]), axis=0)
    # (the first sample past each depth; a ball that rebounds has no monotonic front, read its speeds as rough)
    pairs = [(mm, speed[i]) for mm in DEPTHS_MM if (i := int(np.searchsorted(front, mm * 1e-3))) < len(front)]
    print("speed at depth [mm: m/s]", " ".join(f"{mm}: {v:.1f}" for mm, v in pairs))


if __name__ == "__main__":
    raise SystemExit(main())
