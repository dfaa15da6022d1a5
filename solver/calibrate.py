"""Calibrate the cost model on this machine: `woundsim bench calibrate`.

The cost model (solver/estimate.py) predicts a case's wall time as

    fixed_s + steps x (contact_ns_per_step + elements x ns_per_element_cycle) x 1e-9

Its defaults were measured on one machine; on another the per-element cost can differ by 2x (the
2-core AMD EPYC VM of sessions 5-7 ran ~490 ns per element-cycle at 1 thread against the default 260,
and every prediction there was 25-45 % short). This module runs real short cases (the rigid BB shot,
the solver's whole cycle with contact, recorder and output) of different sizes at 1 and 2 threads,
each mesh to two simulated times (the difference is the cost of the steps alone), fits the time per
step against the element count by least squares (slope: ns per element-cycle; intercept: the per-step
cost that does not grow with the mesh), fits what a case costs besides its steps (set-up, snapshots,
stressed-zone samples, output) the same way (`fixed_s` + `fixed_ns_per_element`), and stores the result
where `estimate.cost_model()` reads it (WOUNDSIM_COST_MODEL, else ~/.cache/woundsim/cost_model.json).
Kernel compilation (or cache loading) is excluded: it is measured apart and reported.
"""
from __future__ import annotations

import json
import os
import platform
import tempfile
import time
from pathlib import Path

from solver.estimate import cost_model_path
from solver.scene import Scene

# (preset, block length x width x height [mm], two simulated times [ms]): the BB calibration shot's
# projectile on blocks of ~4 000, ~22 000 and ~120 000 elements (quarter model). Each mesh runs to both
# times: a case's snapshots and stressed-zone samples are a fixed number per case (CaseRecorder), written
# inside the time loop, so only the difference of the two runs is the cost of the steps themselves.
CALIBRATION_CASES = (
    ("preview", (60.0, 30.0, 30.0), (0.03, 0.09)),
    ("preview", (150.0, 80.0, 80.0), (0.02, 0.06)),
    ("standard", (150.0, 80.0, 80.0), (0.01, 0.03)),
)


def _scene(preset: str, block: tuple[float, float, float], end_time_ms: float) -> Scene:
    # plain cycles: the cost of an element update; the estimate scales it for subcycled runs
    # (solver/estimate.py SUBCYCLED_UPDATE_COST)
    return Scene(title=f"cost calibration {preset} {block[0]:g}x{block[1]:g}x{block[2]:g} mm",
                 projectile="bb-4.5", impact_velocity_m_s=179.8, preset=preset, end_time_ms=end_time_ms,
                 block={"length_mm": block[0], "width_mm": block[1], "height_mm": block[2]},
                 effects={"time_subcycling": False})


def fit_step_cost(elements: list[float], seconds_per_step: list[float]) -> tuple[float, float]:
    """Least-squares (intercept [ns per step], slope [ns per element-cycle]) of seconds per step against
    element count. A negative intercept (noise on cases of similar size) refits through the origin."""
    n = len(elements)
    if n == 0 or len(seconds_per_step) != n:
        raise ValueError("fit_step_cost needs one time per element count")
    mean_x, mean_y = sum(elements) / n, sum(seconds_per_step) / n
    sxx = sum((x - mean_x) ** 2 for x in elements)
    if n >= 2 and sxx > 0:
        slope = sum((x - mean_x) * (y - mean_y) for x, y in zip(elements, seconds_per_step)) / sxx
        intercept = mean_y - slope * mean_x
        if intercept >= 0 and slope > 0:
            return intercept * 1e9, slope * 1e9
    slope = sum(x * y for x, y in zip(elements, seconds_per_step)) / sum(x * x for x in elements)
    return 0.0, slope * 1e9


def calibrate(threads: list[int] | None = None, cases=CALIBRATION_CASES, output: str | Path | None = None,
              progress=print) -> dict:
    """Run the calibration cases at each thread count, fit, store and return the cost model."""
    from solver.run import run_case
    threads = threads or ([1, 2] if (os.cpu_count() or 1) >= 2 else [1])
    measured, fits = [], {}
    per_case_elements, per_case_fixed = [], []
    with tempfile.TemporaryDirectory(prefix="woundsim-calibrate-") as tmp:
        for n_threads in threads:
            meshes = []
            for i, (preset, block, (t_short, t_long)) in enumerate(cases):
                runs = []
                for end_ms in (t_short, t_long):
                    started = time.perf_counter()
                    summary = run_case(_scene(preset, block, end_ms), Path(tmp) / f"{n_threads}-{i}-{end_ms:g}",
                                       threads=n_threads)
                    t = summary["timings"]
                    total = time.perf_counter() - started
                    runs.append({"threads": n_threads, "preset": preset, "block_mm": list(block),
                                 "end_time_ms": end_ms, "elements": int(t["elements"]), "steps": int(t["steps"]),
                                 "time_loop_s": float(t["time_loop_s"]),
                                 "compile_or_cache_load_s": float(t["compile_or_cache_load_s"]),
                                 "total_s": total})
                short, long_ = runs
                per_step = (long_["time_loop_s"] - short["time_loop_s"]) / max(long_["steps"] - short["steps"], 1)
                noisy = not per_step > 0.0
                if noisy:
                    # the longer run took no longer (a loaded machine: seen on the 2-core VM with a test run
                    # beside it): its own time per step, which also holds its snapshots and zone samples, is
                    # too high but not meaningless, as a negative cost would be
                    per_step = long_["time_loop_s"] / max(long_["steps"], 1)
                # what a case costs besides its steps: set-up, output, snapshots and zone samples
                fixed = long_["total_s"] - long_["compile_or_cache_load_s"] - long_["steps"] * per_step
                meshes.append({"elements": long_["elements"], "seconds_per_step": per_step, "fixed_s": fixed})
                per_case_elements.append(long_["elements"])
                per_case_fixed.append(fixed)
                measured += runs
                progress(f"  {n_threads} thread(s), {preset:8s} {long_['elements']:7,d} elements: "
                         f"{short['steps']} and {long_['steps']} steps, {per_step * 1e3:.2f} ms per step "
                         f"({per_step / long_['elements'] * 1e9:.0f} ns per element-cycle), {fixed:.1f} s besides "
                         f"the steps, compile or cache load {short['compile_or_cache_load_s']:.1f} s"
                         + (" (the longer run was not slower: its own time per step taken, re-run on a quiet "
                            "machine)" if noisy else ""))
            fits[n_threads] = fit_step_cost([m["elements"] for m in meshes], [m["seconds_per_step"] for m in meshes])
    one = fits.get(1) or next(iter(fits.values()))
    two = fits.get(2) or one
    fixed_base_ns, fixed_ns_per_element = fit_step_cost(per_case_elements, per_case_fixed)
    model = {
        "ns_per_element_cycle_1_thread": round(one[1], 1),
        "ns_per_element_cycle_2_threads": round(two[1], 1),
        "contact_ns_per_step": round(one[0], 0),
        "contact_ns_per_step_2_threads": round(two[0], 0),
        "fixed_s": round(fixed_base_ns * 1e-9, 2),
        "fixed_ns_per_element": round(fixed_ns_per_element, 0),
        "source": f"woundsim bench calibrate on {platform.node()} ({_cpu()}, {os.cpu_count()} CPUs), "
                  f"{time.strftime('%Y-%m-%d %H:%M')}",
        "measured": measured,
    }
    path = Path(output) if output else cost_model_path()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(model, indent=1))
    model["path"] = str(path)
    return model


def _cpu() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            return next(line.split(":", 1)[1].strip() for line in fh if line.startswith("model name"))
    except (OSError, StopIteration):
        return platform.processor() or platform.machine()
