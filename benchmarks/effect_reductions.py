"""Effects planner reductions (issue #7): each reduction the planner makes against the unreduced
model forced through `scene.effects`, on the small scenes of tests/physics/test_effect_reductions.py.

    .venv/bin/python benchmarks/effect_reductions.py [--out DIR] [--json]

Time subcycling is shown on its own scenes (on for quarter and half models, forced on for the
full-model BB to show why the planner keeps it off there); every other pair runs with it off.
Every scene runs once with `run_case` (preview preset on the pairs' COMPARISON_MESH, 1 numba thread,
no result files; about a minute on the 2-core project machine). Printed: one row per (reduction, headline) with the
reduced and the unreduced value, their difference relative to the unreduced one (the issue asks
for 3 %), the cost ratio in elements x time steps (deterministic) and in time-loop wall time
(load-dependent: other jobs on the machine change it), then the effects the planner keeps, each
with what forcing it off changes. `--json` adds one JSON line with every number.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "physics"))

import test_effect_reductions as cases  # noqa: E402  (the pairs are defined with their tests)


def _git() -> str:
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "solver"], cwd=ROOT, capture_output=True,
                               text=True).stdout.strip()
        return head + (" + uncommitted solver/ changes" if dirty else "")
    except OSError:
        return "unknown"


def _fmt(value) -> str:
    return "-" if value is None else f"{value:g}" if isinstance(value, (int, float)) else str(value)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=None, help="folder for the case outputs (default: a temporary one)")
    parser.add_argument("--json", action="store_true", help="also print every number as one JSON line")
    args = parser.parse_args(argv)
    runner = cases.Runner(args.out)
    started = time.perf_counter()
    rows, kept = [], []
    for pair in cases.PAIRS:
        reduced, full = runner.pair(pair)
        work_ratio, wall_ratio = cases.cost_ratios(reduced, full)
        for headline in pair.headlines:
            a, b = reduced["headline"][headline], full["headline"][headline]
            diff = 100 * cases.relative_difference(a, b) if a is not None and b is not None else None
            rows.append({"reduction": pair.reduction, "headline": headline, "reduced": a, "unreduced": b,
                         "difference_percent": diff, "within_3_percent": diff is not None and abs(diff) <= 100 * cases.REL_TOL,
                         "known_miss": (pair.name, headline) in cases.KNOWN_MISSES,
                         "work_ratio": work_ratio, "wall_ratio": wall_ratio,
                         "reduced_elements": reduced["timings"]["elements"], "reduced_steps": reduced["timings"]["steps"],
                         "unreduced_elements": full["timings"]["elements"], "unreduced_steps": full["timings"]["steps"]})

    for name in cases.SUBCYCLING_SCENES:
        planner, reduced_members, full_members = cases.subcycling_runs(runner, name)
        reduced, full = reduced_members[0], full_members[0]
        work_ratio, wall_ratio = cases.cost_ratios(reduced, full)
        by_planner = "" if cases.decision(planner, "time_subcycling") else ", forced on (planner: off)"
        for headline in ("exit_velocity_m_s", "max_stressed_zone_diameter_mm"):
            # (the means of the members: the BB scenes run ENSEMBLE_MEMBERS per side, as in the test)
            a, b = cases.mean_headline(reduced_members, headline), cases.mean_headline(full_members, headline)
            diff = 100 * cases.relative_difference(a, b) if a is not None and b is not None else None
            rows.append({"reduction": f"time subcycling ({name}{by_planner})", "headline": headline,
                         "reduced": a, "unreduced": b, "difference_percent": diff,
                         "within_3_percent": diff is not None and abs(diff) <= 100 * cases.REL_TOL,
                         "known_miss": (name, headline) in cases.SUBCYCLING_MISSES,
                         "work_ratio": work_ratio, "wall_ratio": wall_ratio,
                         "reduced_elements": reduced["timings"]["elements"], "reduced_steps": reduced["timings"]["steps"],
                         "unreduced_elements": full["timings"]["elements"], "unreduced_steps": full["timings"]["steps"]})

    planned = runner.run(cases.scene_dict(cases.BB_CALIBRATION))
    linear = runner.run(cases.scene_dict(cases.BB_CALIBRATION, {"shock_eos": False}))
    a, b = planned["headline"]["exit_velocity_m_s"], linear["headline"]["exit_velocity_m_s"]
    kept.append(("shock EOS, BB 179.8 m/s", "exit_velocity_m_s", a, b, 100 * (b - a) / a))
    vmax = runner.run(cases.scene_dict(cases.VMAX_30US))
    vmax_rigid = runner.run(cases.scene_dict(cases.VMAX_30US, {"rigid_projectile": True}))
    area = vmax["headline"]["frontal_area_ratio"]
    kept.append(("deformable V-MAX, 918 m/s, 30 us", "frontal_area_ratio", area, 1.0, 100 * (1.0 - area) / area))
    a, b = vmax["headline"]["max_depth_mm"], vmax_rigid["headline"]["max_depth_mm"]
    kept.append(("deformable V-MAX, 918 m/s, 30 us", "max_depth_mm", a, b, 100 * (b - a) / a))
    kept.append(("deformable V-MAX, 918 m/s, 30 us", "rigid_check ratio (forced rigid)", None,
                 vmax_rigid["headline"]["rigid_check"]["ratio"], None))
    half = runner.run(cases.scene_dict(cases.N7N6_YAW3))
    quarter = runner.run(cases.scene_dict(cases.N7N6_YAW3, {"model_extent": "quarter"}))
    kept.append(("half model (not quarter), 7N6 3° yaw", "yaw growth [deg]", cases.yaw_growth_deg(half),
                 cases.yaw_growth_deg(quarter), None))
    a, b = half["headline"]["exit_velocity_m_s"], quarter["headline"]["exit_velocity_m_s"]
    kept.append(("half model (not quarter), 7N6 3° yaw", "exit_velocity_m_s", a, b, 100 * (b - a) / a))

    slow_zone = ", ".join(p.name for p in cases.PAIRS if p.zone_threshold_mpa != cases.ZONE_THRESHOLD_MPA)
    print(f"woundsim {_git()}; preview preset, 1 thread; stressed zone at {cases.ZONE_THRESHOLD_MPA} MPa "
          f"({slow_zone}: {cases.SCENE_DEFAULT_ZONE_MPA} MPa); {time.perf_counter() - started:.0f} s")
    print()
    header = ("reduction", "headline", "reduced", "unreduced", "diff %", "elem x steps", "wall")
    table = [header] + [(r["reduction"], r["headline"], _fmt(r["reduced"]), _fmt(r["unreduced"]),
                         "-" if r["difference_percent"] is None else
                         f"{r['difference_percent']:+.1f}" + ("" if r["within_3_percent"] else " (>3)")
                         + (" xfail" if r["known_miss"] else ""),
                         f"{r['work_ratio']:.3f}", f"{r['wall_ratio']:.2f}") for r in rows]
    widths = [max(len(row[i]) for row in table) for i in range(len(header))]
    for row in table:
        print("  ".join(cell.ljust(w) for cell, w in zip(row, widths)))
    print()
    header = ("effect kept", "headline", "planner", "forced off", "change %")
    table = [header] + [(k[0], k[1], "-" if k[2] is None else f"{k[2]:.3g}", "-" if k[3] is None else f"{k[3]:.3g}",
                         "-" if k[4] is None else f"{k[4]:+.1f}") for k in kept]
    widths = [max(len(row[i]) for row in table) for i in range(len(header))]
    for row in table:
        print("  ".join(cell.ljust(w) for cell, w in zip(row, widths)))
    if args.json:
        print(json.dumps({"version": _git(), "pairs": rows,
                          "kept": [dict(zip(("effect", "headline", "planner", "forced_off", "change_percent"), k))
                                   for k in kept]}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
