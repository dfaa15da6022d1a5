"""`woundsim study accuracy`: what accuracy costs in time.

Runs one scene at several accuracy presets and tabulates, per preset: element count, steps,
measured and predicted wall time, the headline results (depth or exit velocity) and their error
against the finest run (or a Richardson extrapolation when three presets refine by a constant
ratio). Writes CSV, markdown and a log-log plot of error against wall time.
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

COLUMNS = ("preset", "elements", "steps", "wall_s", "predicted_s", "depth_mm", "exit_velocity_m_s", "error_pct")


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
                   progress=None) -> dict:
    from solver.run import run_case
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    sizes = []
    for name in presets:
        case_scene = scene.model_copy(update={"preset": name})
        predicted = estimate_scene(case_scene, threads=threads or 1)["presets"][name]
        started = time.perf_counter()
        summary = run_case(case_scene, out / name, progress, None, threads)
        wall = time.perf_counter() - started
        h = summary["headline"]
        rows.append({"preset": name, "elements": summary["model"]["elements"], "steps": summary["timings"]["steps"],
                     "wall_s": round(wall, 2), "predicted_s": round(predicted["predicted_wall_s"], 2),
                     "depth_mm": h.get("depth_of_penetration_mm") or h.get("max_depth_mm"),
                     "exit_velocity_m_s": h.get("exit_velocity_m_s"), "_headline": h})
        sizes.append(summary["model"]["element_size_mm"])
    kind = _judged_on(rows[-1]["_headline"])
    values = [_headline_value(r.pop("_headline"), kind) for r in rows]
    extrapolated = richardson(values, sizes) if None not in values else None
    reference = extrapolated if extrapolated is not None else values[-1]
    basis = "Richardson extrapolation" if extrapolated is not None else f"finest run ({rows[-1]['preset']})"
    for r, value in zip(rows, values):
        r["error_pct"] = (round(100.0 * abs(value - reference) / abs(reference), 3)
                          if reference and value is not None else None)
    result = {"rows": rows, "judged_on": kind, "reference": reference, "reference_basis": basis}
    _write(result, out)
    return result


def _write(result: dict, out: Path) -> None:
    rows = result["rows"]
    with open(out / "accuracy_study.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)
    lines = [f"Error of the {result['judged_on']} against the {result['reference_basis']} "
             f"({result['reference']:.4g}).", "",
             "| preset | elements | steps | wall [s] | predicted [s] | depth [mm] | exit velocity [m/s] | error [%] |",
             "|---|---|---|---|---|---|---|---|"]
    def cell(value) -> str:
        return "–" if value is None else str(value)       # no exit (stopped, or still inside at the end)

    for r in rows:
        lines.append(f"| {r['preset']} | {r['elements']:,} | {r['steps']:,} | {r['wall_s']} | {r['predicted_s']} | "
                     f"{cell(r['depth_mm'])} | {cell(r['exit_velocity_m_s'])} | {cell(r['error_pct'])} |")
    (out / "accuracy_study.md").write_text("\n".join(lines) + "\n")
    (out / "accuracy_study.json").write_text(json.dumps(result, indent=1))
    from solver import plots
    fig, ax = plots._axes("What accuracy costs in time", "Wall time (s)", f"Error of the {result['judged_on']} (%)")
    judged = [r for r in rows if r["error_pct"] is not None]      # (a run without the value has no error)
    wall = [r["wall_s"] for r in judged]
    err = [max(r["error_pct"], 1e-3) for r in judged]
    ax.loglog(wall, err, "o-", lw=2)
    for r, x, y in zip(judged, wall, err):
        ax.annotate(r["preset"], (x, y), textcoords="offset points", xytext=(6, 6))
    plots.save_figure(fig, out / "accuracy_study")


def format_rows(result: dict) -> str:
    lines = [f"{'preset':10s} {'elements':>10s} {'steps':>8s} {'wall s':>8s} {'pred. s':>8s} {'depth mm':>9s} "
             f"{'exit m/s':>9s} {'error %':>8s}"]
    for r in result["rows"]:
        lines.append(f"{r['preset']:10s} {r['elements']:10,d} {r['steps']:8,d} {r['wall_s']:8.1f} {r['predicted_s']:8.1f} "
                     f"{r['depth_mm'] if r['depth_mm'] is not None else '':>9} "
                     f"{r['exit_velocity_m_s'] if r['exit_velocity_m_s'] is not None else '':>9} "
                     f"{r['error_pct'] if r['error_pct'] is not None else '–':>8}")
    lines.append(f"error of the {result['judged_on']} against the {result['reference_basis']}")
    return "\n".join(lines)
