"""Run one case end to end: scene -> model -> time loop -> result files, analysis, plots.

`run_case` is what the CLI (`woundsim run`) and the worker call. It writes into `out_dir`:
    result.vtkhdf          temporal VTKHDF (ParaView) + our groups (scene, effects, histories...)
    web/manifest.json      browser surfaces and sections (.vtp) per snapshot
    plots/*.png|svg        depth, velocity and yaw, stressed zone, dE/dx, section maps
    summary.json           headline numbers, histories (edge units), effects, files, timings
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import time as wallclock
from pathlib import Path
from typing import Callable

import numpy as np

from solver import __version__
from solver.errors import CaseError
from solver.scene import Scene

PROGRESS_INTERVAL_S = 0.5


def _git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=5,
                              cwd=Path(__file__).resolve().parent).stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def preload() -> float:
    """Import what a run imports on its way (the mesh builder, the kernels, the output writers with VTK and
    h5py, matplotlib for the figures): 2.5 s in a fresh process on a 2-core VM (session 26), the same for a
    preview or a fine run. A worker's solver process calls it while it waits for its case (worker.runner),
    and `woundsim study accuracy` before its first timed run, so that a preset's time is its own and the
    first preset does not carry the load. Returns the seconds it took (0 once loaded)."""
    started = wallclock.perf_counter()
    import solver.builder  # noqa: F401
    import solver.case_recorder  # noqa: F401
    import solver.kernels  # noqa: F401  (a cold kernel cache is compiled here, solver/kernels/warmup.py)
    import solver.output.vtp  # noqa: F401
    import solver.plots  # noqa: F401
    import solver.simulation  # noqa: F401
    return wallclock.perf_counter() - started


def run_case(scene: Scene, out_dir: Path | str, progress: Callable[[dict], None] | None = None,
             should_cancel: Callable[[], bool] | None = None, threads: int | None = None) -> dict:
    started = wallclock.perf_counter()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    import numba
    if threads:
        numba.set_num_threads(int(threads))
    if progress is not None and "solver.kernels" not in sys.modules:
        # importing the kernels compiles them first after an install or update (solver/kernels/warmup.py)
        progress({"fraction": 0.0, "message": "loading the solver's compiled kernels (after an install or update "
                                              "they are compiled first: about 3 min on 2 cores)"})
    from solver.builder import build_case
    from solver.mesh.hexmesh import MeshError
    from solver.model import ModelError
    from solver.reference.materials import MaterialError
    try:
        case = build_case(scene)
    except (MeshError, ModelError, MaterialError, ValueError) as exc:
        raise CaseError(f"the scene cannot be meshed or set up: {exc}") from exc
    build_s = wallclock.perf_counter() - started
    from solver.case_recorder import CaseRecorder
    from solver.analysis.trajectory import DEFAULT_STOP_SPEED
    from solver.estimate import END_TIME_CAP, END_TIME_EXTENSION, end_time, end_time_cap
    from solver.kernels.warmup import compiled_in_process, warmup_outcome
    from solver.simulation import Simulation
    t_estimate = end_time(scene)
    t_end = t_estimate
    t_cap = end_time_cap(scene, t_estimate)     # the end time goes on past the estimate (see there)
    extensions = 0
    recorder = CaseRecorder(case, out_dir, t_end)
    sim = Simulation.for_case(case)
    compile_started = wallclock.perf_counter()
    sim.start()
    compile_s = wallclock.perf_counter() - compile_started
    recorder.sample(sim)
    recorder.snapshot(sim)
    last_report = 0.0
    loop_started = wallclock.perf_counter()
    stop_reason = "end time reached"
    while sim.time < t_end:
        sim.advance(min(recorder.next_event(), t_end), should_cancel=should_cancel)
        recorder.sample(sim)
        if recorder.snapshot_due(sim.time):
            recorder.snapshot(sim)
        now = wallclock.perf_counter()
        if progress is not None and now - last_report > PROGRESS_INTERVAL_S:
            last_report = now
            fraction = min(sim.time / t_end, 1.0)
            elapsed = now - loop_started
            progress({"fraction": fraction, "sim_time_ms": sim.time * 1e3, "steps": sim.steps,
                      "eta_s": elapsed * (1 - fraction) / max(fraction, 1e-9),
                      "depth_mm": recorder.depth * 1e3, "speed_m_s": recorder.speed,
                      "message": f"simulating {sim.time * 1e3:.3f} of {t_end * 1e3:.3f} ms"
                                 + (" (run extended: the projectile is still moving)" if extensions else "")})
        if scene.end_time_ms is None and recorder.finished():
            stop_reason = recorder.finish_reason
            break
        if sim.time >= t_end * (1 - 1e-12) and t_end < t_cap and recorder.speed >= DEFAULT_STOP_SPEED:
            t_end = min(t_cap, t_end + END_TIME_EXTENSION * t_estimate)
            extensions += 1
    if stop_reason == "end time reached" and scene.end_time_ms is None:
        stop_reason = (f"end time reached ({END_TIME_CAP:g}x the estimated {t_estimate * 1e3:.3f} ms): "
                       f"the projectile was still moving at {recorder.speed:.1f} m/s"
                       if recorder.speed >= DEFAULT_STOP_SPEED else
                       f"the projectile was slower than {DEFAULT_STOP_SPEED:g} m/s at the end time")
    if recorder.last_snapshot_time < sim.time:
        recorder.snapshot(sim)
    loop_s = wallclock.perf_counter() - loop_started
    timings = {"build_s": build_s, "compile_or_cache_load_s": compile_s, "time_loop_s": loop_s,
               "steps": sim.steps, "elements": case.model.n_elements, "nodes": case.model.n_nodes,
               "ns_per_element_cycle": loop_s / max(sim.steps, 1) / case.model.n_elements * 1e9,
               "threads": numba.get_num_threads(), "stop_reason": stop_reason,
               "end_time_estimate_ms": t_estimate * 1e3, "end_time_ms": sim.time * 1e3,
               "end_time_extensions": extensions,
               # time subcycling (solver/kernels/subcycle.py): element updates done over steps x elements
               "element_update_ratio": sim.element_update_ratio,
               # solver/kernels/warmup.py: results are reproducible only from cached kernels
               "kernels": warmup_outcome(), "kernels_compiled_in_process": compiled_in_process()}
    provenance = {"version": __version__, "commit": _git_commit(), "threads": numba.get_num_threads(),
                  "numba": numba.__version__, "numpy": np.__version__, **{k: str(v) for k, v in timings.items()}}
    summary = recorder.finish(sim, timings, provenance)
    summary["model"]["projectile_mass_shed_g"] = sim.shed_mass * recorder.factor * 1e3
    summary["timings"]["total_s"] = wallclock.perf_counter() - started
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=1, allow_nan=False, default=_json_default))
    if progress is not None:
        progress({"fraction": 1.0, "sim_time_ms": sim.time * 1e3, "steps": sim.steps, "eta_s": 0.0,
                  "depth_mm": recorder.depth * 1e3, "speed_m_s": recorder.speed, "message": "done"})
    return summary


def _json_default(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(type(value).__name__)
