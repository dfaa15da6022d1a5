"""Solver commands of the `woundsim` program: verify, bench, bullets (and, as they land, run,
report, compare, study). `woundsim/cli.py` puts these beside the service commands."""
from __future__ import annotations

import argparse
import json
import sys


def add_solver_commands(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("verify", help="run the verification cases and print measured vs target")
    p.add_argument("--case", action="append", help="case name (repeatable); default: all")
    p.add_argument("--json", action="store_true", help="print a JSON list instead of a table")
    p.add_argument("--slow", action="store_true", help="include the long validation cases")
    p.add_argument("--threads", type=int, default=None, help="numba threads (default: all cores)")
    p.set_defaults(func=_verify)

    p = sub.add_parser("bench", help="benchmarks")
    bench_sub = p.add_subparsers(dest="bench_what", required=True)
    k = bench_sub.add_parser("kernel", help="ns per element-cycle of the full explicit cycle")
    k.add_argument("--elements", type=int, default=100_000)
    k.add_argument("--threads", type=int, default=1)
    k.add_argument("--runs", type=int, default=5)
    k.add_argument("--json", action="store_true")
    k.set_defaults(func=_bench_kernel)
    c = bench_sub.add_parser("contact", help="share of the cycle the contact adds (bullet embedded in gel)")
    c.add_argument("--projectile", default="7n6")
    c.add_argument("--velocity", type=float, default=918.0, help="impact velocity [m/s]")
    c.add_argument("--preset", default="preview", choices=("preview", "standard", "fine", "reference"))
    c.add_argument("--threads", type=int, default=1)
    c.add_argument("--json", action="store_true")
    c.set_defaults(func=_bench_contact)
    cal = bench_sub.add_parser("calibrate", help="measure this machine's cost per element-cycle on real short cases "
                                                 "and store it for the estimates (POST /estimates, study, form)")
    cal.add_argument("--threads", default=None,
                     help="comma-separated thread counts (default 1,2 on a machine with 2 or more CPUs)")
    cal.add_argument("--output", default=None,
                     help="where to store it (default WOUNDSIM_COST_MODEL or ~/.cache/woundsim/cost_model.json)")
    cal.add_argument("--json", action="store_true")
    cal.set_defaults(func=_bench_calibrate)

    p = sub.add_parser("run", help="simulate a scene (YAML or JSON) and write every result into a folder")
    p.add_argument("scene", help="scene file (.yaml, .yml or .json)")
    p.add_argument("-o", "--out", required=True, help="output folder")
    p.add_argument("--preset", choices=("preview", "standard", "fine", "reference"), help="override the accuracy preset")
    p.add_argument("--threads", type=int, default=None, help="numba threads (default: all cores)")
    p.set_defaults(func=_run)

    p = sub.add_parser("report", help="re-draw the plots and print the summary of a finished case")
    p.add_argument("dir", help="a case folder written by `woundsim run`")
    p.set_defaults(func=_report)

    p = sub.add_parser("compare", help="overlay several cases (e.g. 7N6 against V-MAX) on common plots")
    p.add_argument("dirs", nargs="+", help="case folders")
    p.add_argument("-o", "--out", default="compare", help="folder for the comparison plots")
    p.set_defaults(func=_compare)

    p = sub.add_parser("study", help="convergence studies")
    study_sub = p.add_subparsers(dest="study_what", required=True)
    a = study_sub.add_parser("accuracy", help="run a scene at several presets: error against wall time")
    a.add_argument("scene")
    a.add_argument("--presets", default="preview,standard,fine", help="comma-separated presets, coarse to fine")
    a.add_argument("-o", "--out", required=True)
    a.add_argument("--threads", type=int, default=None)
    a.add_argument("--repeats", type=int, default=1,
                   help="run each preset this many times, the impact velocity nudged between runs, and report "
                        "the spread beside the error (a tumbling bullet reacts to tiny changes)")
    a.add_argument("--perturbation", type=float, default=None,
                   help="relative nudge of the impact velocity between repeats (default 1e-4)")
    a.add_argument("--json", action="store_true")
    a.set_defaults(func=_study_accuracy)
    a = study_sub.add_parser("moment", help="the gel's overturning moment, lateral force and drag on a rigid "
                                            "projectile held at a fixed yaw and speed")
    a.add_argument("scene")
    a.add_argument("--yaw-deg", type=float, default=None, help="yaw to hold (default: the scene's)")
    a.add_argument("--preset", default=None, help="accuracy preset (default: the scene's)")
    a.add_argument("--window-mm", default="20,50", help="nose depths to sample, START,END in mm (default 20,50)")
    a.add_argument("--projectile-normal", action="store_true",
                   help="push projectile nodes along the projectile's surface normal, not the gel face's")
    a.add_argument("--threads", type=int, default=None)
    a.add_argument("--json", action="store_true")
    a.set_defaults(func=_study_moment)

    p = sub.add_parser("bullets", help="list the projectile library with masses")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_bullets)


def _verify(args) -> int:
    from solver.verify.cases import CASES, SLOW_CASES, run_case
    if args.threads:
        import numba
        numba.set_num_threads(args.threads)
    names = args.case or [n for n in CASES if args.slow or n not in SLOW_CASES]
    unknown = [n for n in names if n not in CASES]
    if unknown:
        print(f"unknown case(s): {', '.join(unknown)}; known: {', '.join(CASES)}", file=sys.stderr)
        return 2
    results = []
    if not args.json:
        print(f"{'case / quantity':30s} {'measured':>14s} {'target':>12s} {'tolerance':>12s} {'unit':26s} {'':4s} {'wall':>7s}")
    for name in names:
        for r in run_case(name):
            results.append(r)
            if not args.json:
                tol = r.criterion or (f"<= {r.tolerance:.3g}" if r.absolute else f"±{r.tolerance * 100:.3g} %")
                target = "" if r.absolute else f"{r.target:.6g}"
                print(f"{r.quantity:30s} {r.measured:14.6g} {target:>12s} {tol:>12s} {r.unit:26s} "
                      f"{'PASS' if r.passed else 'FAIL':4s} {r.wall_s:6.1f}s", flush=True)
    if args.json:
        keys = ("name", "measured", "target", "tolerance", "unit", "pass", "wall_s", "quantity", "absolute", "criterion",
                "detail")
        print(json.dumps([{k: r.as_dict()[k] for k in keys} for r in results], indent=2))
    else:
        failed = [r.quantity for r in results if not r.passed]
        print(f"\n{len(results) - len(failed)} passed, {len(failed)} failed" + (f": {', '.join(failed)}" if failed else ""))
    return 0 if all(r.passed for r in results) else 1


def _bench_kernel(args) -> int:
    from solver.bench import bench_kernel, format_kernel
    result = bench_kernel(args.elements, args.threads, runs=args.runs)
    print(json.dumps(result, indent=2) if args.json else format_kernel(result))
    return 0


def _bench_contact(args) -> int:
    from solver.bench import bench_contact
    r = bench_contact(args.projectile, args.velocity, args.preset, args.threads)
    if args.json:
        print(json.dumps(r, indent=2))
    else:
        print(f"{r['projectile']} at {r['velocity_m_s']:g} m/s, {r['preset']}, {r['elements']} elements, "
              f"{r['threads']} thread(s): {r['ns_per_element_cycle_with_contact']:.0f} ns per element-cycle with "
              f"contact, {r['ns_per_element_cycle_without_contact']:.0f} without: contact adds "
              f"{r['contact_share']:.0%} (face list rebuilt every {1 / max(r['contact_list_builds_per_step'], 1e-9):.1f} steps)")
    return 0


def _bench_calibrate(args) -> int:
    from solver.calibrate import calibrate
    try:
        threads = [int(t) for t in args.threads.split(",")] if args.threads else None
    except ValueError:
        print(f"woundsim bench calibrate: --threads takes comma-separated integers, not {args.threads!r}",
              file=sys.stderr)
        return 2
    if threads is not None and any(t < 1 for t in threads):
        print("woundsim bench calibrate: every thread count must be at least 1", file=sys.stderr)
        return 2
    model = calibrate(threads, output=args.output, progress=(lambda _: None) if args.json else print)
    if args.json:
        print(json.dumps(model, indent=2))
    else:
        print(f"cost model stored in {model['path']}: {model['ns_per_element_cycle_1_thread']:.0f} ns per "
              f"element-cycle at 1 thread, {model['ns_per_element_cycle_2_threads']:.0f} at 2; "
              f"{model['contact_ns_per_step'] / 1e3:.0f} / {model['contact_ns_per_step_2_threads'] / 1e3:.0f} us per "
              f"step that do not grow with the mesh; besides its steps a case costs {model['fixed_s']} s + "
              f"{model['fixed_ns_per_element'] / 1e3:.0f} us per element (set-up, snapshots, zone samples, output)")
    return 0


def _bullets(args) -> int:
    from solver.reference.projectiles import CATALOGUE
    entries = [p.public() for p in CATALOGUE.values()]
    if args.json:
        print(json.dumps(entries, indent=2))
        return 0
    print(f"{'id':12s} {'name':44s} {'mass [g]':>9s} {'Ø [mm]':>7s} {'length [mm]':>11s}")
    for e in entries:
        print(f"{e['id']:12s} {e['name']:44s} {e['mass_g']:9.3f} {e['diameter_mm']:7.2f} {e['length_mm']:11.2f}")
    print("\nany steel sphere: a scene with projectile {type: sphere, diameter_mm: D}")
    return 0


def _run(args) -> int:
    from pathlib import Path

    from solver.errors import CaseError
    from solver.scene import SceneError, load_scene
    try:
        scene = load_scene(args.scene)
    except (SceneError, OSError, ValueError) as exc:
        print(exc, file=sys.stderr)
        return 2
    if args.preset:
        scene = scene.model_copy(update={"preset": args.preset})
    from solver.estimate import estimate_scene
    est = estimate_scene(scene, threads=args.threads or 1)["presets"][scene.preset]
    print(f"{scene.title or Path(args.scene).stem}: preset {scene.preset}, about {est['elements']:,} elements, "
          f"{est['steps']:,} steps, predicted {est['predicted_wall_s']:.0f} s")
    bar = _ProgressBar()
    try:
        from solver.run import run_case
        summary = run_case(scene, Path(args.out), bar.update, None, args.threads)
    except CaseError as exc:
        bar.close()
        print(f"case failed: {exc}", file=sys.stderr)
        return 1
    bar.close()
    _print_headline(summary)
    print(f"results in {args.out}/ (result.vtkhdf for ParaView, plots/, web/, summary.json)")
    return 0


class _ProgressBar:
    """One line: simulated time, steps, ETA, live depth and velocity."""

    def __init__(self):
        self.tty = sys.stderr.isatty()

    def update(self, p: dict) -> None:
        width = 28
        filled = int(width * p.get("fraction", 0.0))
        line = (f"[{'#' * filled}{'.' * (width - filled)}] {p.get('fraction', 0) * 100:5.1f} %  "
                f"t = {p.get('sim_time_ms', 0):.3f} ms  steps {p.get('steps', 0):,}  "
                f"ETA {p.get('eta_s', 0):.0f} s  depth {p.get('depth_mm', 0):.1f} mm  "
                f"v {p.get('speed_m_s', 0):.0f} m/s")
        if self.tty:
            print("\r" + line, end="", file=sys.stderr, flush=True)
        else:
            print(line, file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.tty:
            print(file=sys.stderr)


def _print_headline(summary: dict) -> None:
    cautions = []
    for key, value in summary["headline"].items():
        if key == "accuracy_cautions":
            cautions = value or []
        elif value is not None:
            print(f"  {key:36s} {value}")
    for caution in cautions:
        print(f"  caution: {caution['message']}")
    rigid = summary["headline"].get("rigid_check")
    if rigid and rigid.get("holds") is False:
        # the result page's notice (web/js/case.js rigidCheckNotice) in words for the terminal
        when = f" at t = {rigid['peak_time_ms']} ms" if rigid.get("peak_time_ms") is not None else ""
        print(f"  caution: The bullet was simulated as rigid, but the peak mean pressure on its presented area, "
              f"{rigid['peak_mean_pressure_MPa']} MPa{when}, reached {rigid['ratio']}x the yield of its "
              f"{rigid['material']} ({rigid['yield_MPa']} MPa): it may have deformed (a peak in the first microseconds "
              f"is the entry's shock, brief and mesh-dependent). To simulate its deformation, add "
              f"`effects: {{rigid_projectile: false}}` to the scene and run it again.")


def _report(args) -> int:
    import json
    from pathlib import Path

    from solver.output.vtkhdf import read_result
    folder = Path(args.dir)
    try:
        summary = json.loads((folder / "summary.json").read_text())
        result = read_result(folder / "result.vtkhdf")
    except (OSError, ValueError) as exc:
        print(f"not a finished case folder: {exc}", file=sys.stderr)
        return 2
    from solver.report import redraw_plots
    written = redraw_plots(folder, summary, result)
    _print_headline(summary)
    print(f"plots re-drawn: {', '.join(p.name for p in written)}")
    return 0


def _compare(args) -> int:
    import json
    from pathlib import Path

    from solver.report import compare_cases
    cases = {}
    for d in args.dirs:
        try:
            cases[Path(d).name] = json.loads((Path(d) / "summary.json").read_text())
        except (OSError, ValueError) as exc:
            print(f"{d}: not a finished case folder ({exc})", file=sys.stderr)
            return 2
    written = compare_cases(cases, Path(args.out))
    for name, s in cases.items():
        h = s["headline"]
        outcome = (f"exits at {h['exit_velocity_m_s']} m/s" if h.get("exited")
                   else f"stops at {h.get('depth_of_penetration_mm')} mm")
        print(f"  {name:24s} {outcome}; max stressed zone {h.get('max_stressed_zone_diameter_mm')} mm")
    print(f"comparison plots: {', '.join(str(p) for p in written)}")
    return 0


def _study_moment(args) -> int:
    from solver.errors import CaseError
    from solver.moment_study import format_result, moment_study
    from solver.presets import PRESETS
    from solver.scene import SceneError, load_scene
    try:
        window = tuple(float(v) for v in args.window_mm.split(","))
        if len(window) != 2:
            raise ValueError
    except ValueError:
        print(f"--window-mm must be START,END in mm (got {args.window_mm!r})", file=sys.stderr)
        return 2
    if args.preset is not None and args.preset not in PRESETS:
        print(f"unknown preset {args.preset}; known: {', '.join(PRESETS)}", file=sys.stderr)
        return 2
    try:
        scene = load_scene(args.scene)
        update = {"spin": False}
        if args.yaw_deg is not None:
            update["yaw_deg"] = args.yaw_deg
        if args.preset is not None:
            update["preset"] = args.preset
        scene = scene.model_validate({**scene.model_dump(), **update})
        result = moment_study(scene, window, projectile_normal=args.projectile_normal, threads=args.threads)
    except (SceneError, OSError, ValueError, CaseError) as exc:
        print(exc, file=sys.stderr)
        return 2
    print(json.dumps(result, indent=2) if args.json else format_result(result))
    return 0


def _study_accuracy(args) -> int:
    from pathlib import Path

    from solver.presets import PRESETS
    from solver.scene import SceneError, load_scene
    from solver.study import DEFAULT_PERTURBATION, accuracy_study, format_rows
    presets = [p.strip() for p in args.presets.split(",") if p.strip()]
    unknown = [p for p in presets if p not in PRESETS]
    if unknown:
        print(f"unknown preset(s): {', '.join(unknown)}; known: {', '.join(PRESETS)}", file=sys.stderr)
        return 2
    try:
        scene = load_scene(args.scene)
    except (SceneError, OSError, ValueError) as exc:
        print(exc, file=sys.stderr)
        return 2
    perturbation = DEFAULT_PERTURBATION if args.perturbation is None else args.perturbation
    if args.repeats < 1 or (args.repeats > 1 and not 0.0 < perturbation < 0.01):
        print(f"--repeats must be at least 1 and --perturbation in (0, 0.01) (got {args.repeats}, {perturbation})",
              file=sys.stderr)
        return 2
    try:
        result = accuracy_study(scene, presets, Path(args.out), args.threads, repeats=args.repeats,
                                perturbation=perturbation)
    except SceneError as exc:
        print(f"a nudged impact velocity is not a valid scene: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps({"rows": result["rows"], "library_load_s": result["library_load_s"]}, indent=2))
    else:
        print(format_rows(result))
        print(f"written: {args.out}/accuracy_study.csv, .md, .json, .png, .svg")
    return 0
