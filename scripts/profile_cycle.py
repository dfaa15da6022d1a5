"""Developer tool: where a real run's time loop spends its time, per kernel and per subcycling phase.

    .venv/bin/python scripts/profile_cycle.py examples/7n6_918.yaml --preset standard --from-ms 0.15 \\
        --cycles 80 --threads 2

builds the scene's case, runs it to --from-ms with the compiled time loop (solver/kernels/cycle.run_cycles),
then runs --cycles major cycles through a timed Python copy of that loop and prints, for each kernel and
phase, its time per major cycle, its median per call and its share of the wall time. The copy is made from
run_cycles' own source when the script runs (each call of a kernel wrapped in a timer), so it follows every
change to the loop; the kernels it calls are the compiled ones, and the run is bitwise the compiled loop's
(tests/unit/test_profile_cycle.py). A call's Python overhead is ~10-50 us against kernels of 0.5-80 ms on the
7N6 meshes ("python glue" in the table).

On the 2-core VM, whole runs and even whole cycles vary by up to 2x within minutes, so a figure is best read
against another pass of the same cycles: "over element phase 1" divides each call by the same cycle's
phase-1 element pass (the level-0 cells alone) and takes the median over the cycles. That is how session 34
found the 7N6 `standard`'s phase-2 element pass at 2.4x a phase-1 pass (1.53x as many cells) with its cells in
one thread's half of the chunks (solver/kernels/schedule.py).
"""
from __future__ import annotations

import argparse
import inspect
import re
import sys
import textwrap
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

# the kernels run_cycles calls (each call is timed)
KERNELS = ("element_pass", "snapshot_positions", "assign_levels", "level_counts", "contact_step", "tie_gather",
           "node_pass", "tie_scatter", "rigid_update", "contact_work")


def timed_run_cycles(times: dict):
    """A Python copy of solver.kernels.cycle.run_cycles whose kernel calls add their wall time to
    times[(kernel, phase)] (a list per key)."""
    from solver.kernels import cycle
    source = textwrap.dedent(inspect.getsource(cycle.run_cycles.py_func))
    source = re.sub(r"^@numba\.njit\([^)]*\)\n", "", source)
    for name in KERNELS:
        source = re.sub(r"(?<![\w.])" + name + r"\(", f'_timed("{name}", phase, {name}, ', source)
    if "_timed(" not in source:
        raise RuntimeError("no kernel call found in run_cycles' source: update scripts/profile_cycle.py")

    def _timed(name, phase, kernel, *args):
        started = time.perf_counter()
        result = kernel(*args)
        times.setdefault((name, phase), []).append(time.perf_counter() - started)
        return result

    namespace = dict(vars(cycle))
    namespace["_timed"] = _timed
    exec(compile(source, cycle.__file__ + " (timed copy)", "exec"), namespace)
    return namespace["run_cycles"]


def profile(sim, cycles: int) -> tuple[dict, float]:
    """Run `cycles` major cycles of the simulation through the timed copy: (times, wall seconds)."""
    import solver.simulation as simulation
    from solver.kernels.subcycle import SUB_MAX_LEVEL
    times: dict = {}
    compiled = simulation.run_cycles
    simulation.run_cycles = timed_run_cycles(times)
    try:
        steps_per_cycle = 1 << int(sim._subcycle[0][SUB_MAX_LEVEL]) if sim.subcycling else 1
        started = time.perf_counter()
        for _ in range(cycles):
            sim._cycles(steps_per_cycle, float("inf"))
        wall = time.perf_counter() - started
    finally:
        simulation.run_cycles = compiled
    return times, wall


def format_profile(times: dict, wall: float, cycles: int) -> str:
    import numpy as np
    lines = [f"{cycles} major cycles, {wall / cycles * 1e3:.1f} ms per cycle in all"]
    rows = sorted(((sum(v), name, phase, float(np.median(v)), len(v)) for (name, phase), v in times.items()),
                  reverse=True)
    reference = np.array(times.get(("element_pass", 1), []))
    for total, name, phase, median, calls in rows:
        line = (f"{name:20s} phase {phase}: {total / cycles * 1e3:8.2f} ms per cycle ({median * 1e3:7.2f} ms median "
                f"per call, {calls} calls), {total / wall:6.1%}")
        if len(reference) == calls == cycles:
            line += f", {np.median(np.array(times[(name, phase)]) / reference):6.3f} x element phase 1"
        lines.append(line)
    kernels = sum(sum(v) for v in times.values())
    lines.append(f"python glue: {(wall - kernels) / cycles * 1e3:.2f} ms per cycle ({(wall - kernels) / wall:.1%})")
    return "\n".join(lines)


def main(argv=None) -> int:
    from solver.presets import PRESET_NAMES
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene", help="scene YAML or JSON file")
    ap.add_argument("--preset", choices=PRESET_NAMES, help="accuracy preset instead of the scene's")
    ap.add_argument("--from-ms", type=float, default=0.1, help="simulated time to reach before profiling [ms]")
    ap.add_argument("--cycles", type=int, default=40, help="major cycles to profile")
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args(argv)

    import numba
    import numpy as np
    numba.set_num_threads(a.threads)
    from solver.builder import build_case
    from solver.scene import load_scene
    from solver.simulation import Simulation
    scene = load_scene(a.scene)
    if a.preset:
        scene = scene.model_copy(update={"preset": a.preset})     # as `woundsim run --preset` does
    case = build_case(scene)
    sim = Simulation.for_case(case)
    sim.start()
    started = time.perf_counter()
    sim.advance(a.from_ms * 1e-3)
    print(f"{case.model.n_elements} elements; {sim.steps} steps to {sim.time * 1e3:.4f} ms by the compiled loop "
          f"in {time.perf_counter() - started:.1f} s, {a.threads} threads")
    times, wall = profile(sim, a.cycles)
    print(format_profile(times, wall, a.cycles))
    if sim.subcycling:
        levels = np.bincount(sim._subcycle[1][sim.model.alive > 0])
        print("live elements per level at the end:", ", ".join(f"{k}: {n}" for k, n in enumerate(levels)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
