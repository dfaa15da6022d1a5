"""`woundsim study accuracy`: what accuracy costs in time.

Runs one scene at several accuracy presets and tabulates, per preset: element count, steps,
measured and predicted wall time, the headline results (depth or exit velocity) and their error
against the finest run (or a Richardson extrapolation when three presets refine by a constant
ratio). Writes CSV, markdown and a log-log plot of error against wall time.

With `repeats` > 1 each preset is run that many times with the impact velocity nudged by a tiny
relative amount (`perturbation`, 1e-4 by default: 0.09 m/s at 918 m/s, whose own effect on the
results is of that order). A tumbling bullet's exit velocity and neck react to such a nudge far
more than that (7N6 at `standard`: 3.7 % for a yaw of 1.51 instead of 1.5 degrees, session 13), so
the spread of the members says how much of a preset's "error" is the sensitivity of the shot
rather than the mesh: an error smaller than the spread is not resolved. The errors are those of
the members' mean.
"""
from __future__ import annotations

import csv
import json
import math
import time
from pathlib import Path

import numpy as np

from solver.estimate import estimate_scene
from solver.presets import PRESETS
from solver.scene import Scene

COLUMNS = ("preset", "elements", "steps", "wall_s", "predicted_s", "depth_mm", "exit_velocity_m_s", "error_pct",
           "repeats", "spread_pct")
DEFAULT_PERTURBATION = 1e-4     # relative nudge of the impact velocity between repeats


def perturbation_factors(repeats: int, perturbation: float) -> list[float]:
    """Impact-velocity factors of the members: 1, then 1 - d, 1 + d, 1 - 2d, 1 + 2d, ..."""
    factors = [1.0]
    k = 1
    while len(factors) < repeats:
        factors.append(1.0 - k * perturbation)
        if len(factors) < repeats:
            factors.append(1.0 + k * perturbation)
        k += 1
    return factors


def spread_pct(values: list[float | None]) -> float | None:
    """(max - min) / |mean| of the members' values in %, None with fewer than two values."""
    known = [v for v in values if v is not None]
    if len(known) < 2 or np.mean(known) == 0.0:
        return None
    return round(100.0 * (max(known) - min(known)) / abs(float(np.mean(known))), 3)


def _mean_or_none(values: list[float | None], digits: int = 1) -> float | None:
    known = [v for v in values if v is not None]
    return round(float(np.mean(known)), digits) if known else None


def _judged_on(headline: dict) -> str:
    """What the presets are judged on, from the finest run: exit velocity if it exits, else depth."""
    return "exit velocity" if headline.get("exited") else "depth"


def _headline_value(headline: dict, kind: str) -> float | None:
    """A run's value of `kind`; None where it has none (a coarse run that does not exit while the
    finest does: its error is not a number, and comparing its depth in mm with an exit velocity in
    m/s would be one -- the 7N6 preview was once reported 125.7 % off that way)."""
    if kind == "exit velocity":
        return float(headline["exit_velocity_m_s"]) if headline.get("exited") else None
    return float(headline.get("depth_of_penetration_mm") or headline.get("max_depth_mm") or 0.0)


def richardson(values: list[float], sizes: list[float]) -> float | None:
    """Richardson extrapolation from the three finest runs (element sizes h1 > h2 > h3):
    the observed order p from the ratios, then f_exact ~ f3 + (f3 - f2)/(r^p - 1). None when the
    sequence does not converge monotonically or the size ratios differ."""
    if len(values) < 3:
        return None
    f1, f2, f3 = values[-3:]
    h1, h2, h3 = sizes[-3:]
    r12, r23 = h1 / h2, h2 / h3
    if abs(r12 - r23) > 0.1 * r23 or (f2 - f1) * (f3 - f2) <= 0 or f3 == f2:
        return None
    p = math.log(abs((f2 - f1) / (f3 - f2))) / math.log(r23)
    if not 0.3 < p < 4.0:
        return None
    return f3 + (f3 - f2) / (r23 ** p - 1.0)


def accuracy_study(scene: Scene, presets: list[str], out: Path, threads: int | None = None,
                   progress=None, repeats: int = 1, perturbation: float = DEFAULT_PERTURBATION) -> dict:
    """Run `scene` at each preset (`repeats` times, see the module text) into out/PRESET (the
    repeats into out/PRESET.K) and write the tables and the plot; returns the rows."""
    from solver.run import preload, run_case
    from solver.scene import parse_scene
    if repeats < 1:
        raise ValueError(f"repeats must be at least 1 (got {repeats})")
    if repeats > 1 and not 0.0 < perturbation < 0.01:
        raise ValueError(f"the perturbation must lie in (0, 0.01) (got {perturbation}): it is meant to be tiny")
    out.mkdir(parents=True, exist_ok=True)
    # the libraries a run loads on its way, loaded once before the first timed run: the first preset would
    # carry them alone (2.5-2.9 s, session 26), and a worker's solver process has them loaded before its case
    library_load_s = preload()
    factors = perturbation_factors(repeats, perturbation)
    rows = []
    sizes = []
    member_headlines = []
    for name in presets:
        case_scene = scene.model_copy(update={"preset": name})
        predicted = estimate_scene(case_scene, threads=threads or 1)["presets"][name]
        members = []
        headlines = []
        for k, factor in enumerate(factors):
            member_scene = case_scene if k == 0 else parse_scene(
                {**case_scene.model_dump(), "impact_velocity_m_s": case_scene.impact_velocity_m_s * factor})
            started = time.perf_counter()
            summary = run_case(member_scene, out / (name if k == 0 else f"{name}.{k}"), progress, None, threads)
            wall = time.perf_counter() - started
            h = summary["headline"]
            headlines.append(h)
            members.append({"impact_velocity_m_s": member_scene.impact_velocity_m_s, "wall_s": round(wall, 2),
                            "steps": summary["timings"]["steps"],
                            "depth_mm": h.get("depth_of_penetration_mm") or h.get("max_depth_mm"),
                            "exit_velocity_m_s": h.get("exit_velocity_m_s")})
            if k == 0:
                elements = summary["model"]["elements"]
                sizes.append(summary["model"]["element_size_mm"])
        row = {"preset": name, "elements": elements, "steps": members[0]["steps"],
               "wall_s": round(float(np.mean([m["wall_s"] for m in members])), 2),
               "predicted_s": round(predicted["predicted_wall_s"], 2),
               "depth_mm": _mean_or_none([m["depth_mm"] for m in members]),
               "exit_velocity_m_s": _mean_or_none([m["exit_velocity_m_s"] for m in members]),
               "repeats": repeats}
        if repeats > 1:
            row["members"] = members
        rows.append(row)
        member_headlines.append(headlines)
    # judged as the finest run's first member is: exit velocity if it exits, else depth
    kind = _judged_on(member_headlines[-1][0])
    member_values = [[_headline_value(h, kind) for h in headlines] for headlines in member_headlines]
    # a preset whose members disagree on having the value (some exit, some do not) has no mean value
    values = [_mean_or_none(v, 6) if None not in v else None for v in member_values]
    extrapolated = richardson(values, sizes) if None not in values else None
    reference = extrapolated if extrapolated is not None else values[-1]
    basis = "Richardson extrapolation" if extrapolated is not None else f"finest run ({rows[-1]['preset']})"
    if repeats > 1:
        basis += f" (means of {repeats} runs each)"
    for r, value, member in zip(rows, values, member_values):
        r["error_pct"] = (round(100.0 * abs(value - reference) / abs(reference), 3)
                          if reference and value is not None else None)
        r["spread_pct"] = spread_pct(member) if repeats > 1 else None
    result = {"rows": rows, "judged_on": kind, "reference": reference, "reference_basis": basis,
              "repeats": repeats, "perturbation": perturbation if repeats > 1 else 0.0,
              "library_load_s": round(library_load_s, 2)}
    _write(result, out)
    return result


def _write(result: dict, out: Path) -> None:
    rows = result["rows"]
    repeats = result.get("repeats", 1)
    with open(out / "accuracy_study.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")     # (the members are in the JSON)
        w.writeheader()
        w.writerows(rows)

    def cell(value) -> str:
        return "–" if value is None else str(value)       # no exit (stopped, or still inside at the end)

    def member_range(r, key) -> str:
        known = [m[key] for m in r.get("members", []) if m[key] is not None]
        return f" ({min(known)}–{max(known)})" if len(known) > 1 and min(known) != max(known) else ""

    lines = [f"Error of the {result['judged_on']} against the {result['reference_basis']} "
             f"({result['reference']:.4g}).", ""]
    if result.get("library_load_s") is not None:
        lines[0] += (f" Wall times are each run's own: the solver's libraries were loaded once before the first "
                     f"({result['library_load_s']} s), as a worker's solver process loads them before its case.")
    if repeats > 1:
        lines[0] += (f" Each preset ran {repeats} times, the impact velocity nudged by ±{result['perturbation']:g} "
                     "(relative) between runs: values are the mean (min–max), and an error smaller than the "
                     "spread is not resolved.")
        lines += ["| preset | elements | steps | wall per run [s] | predicted [s] | depth [mm] | exit velocity [m/s] "
                  "| error [%] | spread [%] |", "|---|---|---|---|---|---|---|---|---|"]
    else:
        lines += ["| preset | elements | steps | wall [s] | predicted [s] | depth [mm] | exit velocity [m/s] | error [%] |",
                  "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        line = (f"| {r['preset']} | {r['elements']:,} | {r['steps']:,} | {r['wall_s']} | {r['predicted_s']} | "
                f"{cell(r['depth_mm'])}{member_range(r, 'depth_mm')} | "
                f"{cell(r['exit_velocity_m_s'])}{member_range(r, 'exit_velocity_m_s')} | {cell(r['error_pct'])} |")
        if repeats > 1:
            line += f" {cell(r['spread_pct'])} |"
        lines.append(line)
    (out / "accuracy_study.md").write_text("\n".join(lines) + "\n")
    (out / "accuracy_study.json").write_text(json.dumps(result, indent=1))
    from solver import plots
    fig, ax = plots._axes("What accuracy costs in time", "Wall time (s)", f"Error of the {result['judged_on']} (%)")
    judged = [r for r in rows if r["error_pct"] is not None]      # (a run without the value has no error)
    wall = [max(r["wall_s"], 1e-3) for r in judged]      # (log axis: a run timed at 0.0 s)
    err = [max(r["error_pct"], 1e-3) for r in judged]
    ax.loglog(wall, err, "o-", lw=2)
    if repeats > 1:
        # the members' spread around each error: what the shot's sensitivity leaves unresolved
        half = [0.5 * (r["spread_pct"] or 0.0) for r in judged]
        low = [min(e - 1e-3, h) if e > 1e-3 else 0.0 for e, h in zip(err, half)]
        ax.errorbar(wall, err, yerr=[low, half], fmt="none", capsize=4, lw=1.2)
    for r, x, y in zip(judged, wall, err):
        ax.annotate(r["preset"], (x, y), textcoords="offset points", xytext=(6, 6))
    plots.save_figure(fig, out / "accuracy_study")


def format_rows(result: dict) -> str:
    repeats = result.get("repeats", 1)
    lines = [f"{'preset':10s} {'elements':>10s} {'steps':>8s} {'wall s':>8s} {'pred. s':>8s} {'depth mm':>9s} "
             f"{'exit m/s':>9s} {'error %':>8s}" + (f" {'spread %':>9s}" if repeats > 1 else "")]
    for r in result["rows"]:
        line = (f"{r['preset']:10s} {r['elements']:10,d} {r['steps']:8,d} {r['wall_s']:8.1f} {r['predicted_s']:8.1f} "
                f"{r['depth_mm'] if r['depth_mm'] is not None else '':>9} "
                f"{r['exit_velocity_m_s'] if r['exit_velocity_m_s'] is not None else '':>9} "
                f"{r['error_pct'] if r['error_pct'] is not None else '–':>8}")
        if repeats > 1:
            line += f" {r['spread_pct'] if r['spread_pct'] is not None else '–':>9}"
        lines.append(line)
    lines.append(f"error of the {result['judged_on']} against the {result['reference_basis']}")
    if result.get("library_load_s") is not None:
        lines.append(f"libraries loaded once before the first run: {result['library_load_s']} s (not in the wall times)")
    return "\n".join(lines)
