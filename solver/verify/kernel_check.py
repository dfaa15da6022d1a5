"""Regression checks for the explicit cycle kernels: physics reference and thread determinism.

    python -m solver.verify.kernel_check save DIR      # store the state after 30 cycles
    python -m solver.verify.kernel_check compare DIR   # compare against it (relative max-norm)
    python -m solver.verify.kernel_check threads       # 1 vs 2 threads must be bitwise equal

The bench block is nearly incompressible (K/G ~ 3000), so round-off in the volume grows in the
pressure over the 30 cycles (to ~1e-10). `save` therefore also records the round-off floor:
how far each field moves when the reference run starts from velocities nudged by one ulp. A
changed kernel passes `compare` if every field stays within 10x that floor.

Two models: the bench gelatin block (J2, Mie-Grueneisen without Gamma, hourglass, bulk
viscosity, a fixed face) and a small impact that exercises the other paths: a Johnson-Cook
steel part (Mie-Grueneisen with Gamma, so the energy-coupled EOS and adiabatic heating matter)
and a polynomial-EOS gelatin part, hitting the rigid wall, with one part compressed hard
enough to erode elements within the 30 cycles.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

FIELDS = ("v", "dev_stress", "pressure", "plastic_strain", "energy", "hourglass_energy",
          "temperature", "vol", "alive", "bulk_visc_energy")
CYCLES = 30


def _bench_model():
    from solver.bench import _gelatin_block
    return _gelatin_block(8000)


def _impact_model():
    from solver.mesh.block import box
    from solver.model import build_model
    from solver.reference.materials import GELATIN_10PCT_4C, STEEL_1006, GELATIN_10PCT_4C_POLYNOMIAL

    n = 8
    h = 1e-3
    mesh = box(n, n, 2 * n, n * h, n * h, 2 * n * h, perturb=0.15, seed=3)
    centroid_z = mesh.nodes[mesh.elements, 2].mean(axis=1)
    material = (centroid_z > n * h).astype(np.int32)                        # 1: top half
    material[(centroid_z < n * h) & (mesh.nodes[mesh.elements, 0].mean(axis=1) < 0.5 * n * h)] = 2
    model = build_model(mesh.nodes, mesh.elements, material,
                        [GELATIN_10PCT_4C, STEEL_1006, GELATIN_10PCT_4C_POLYNOMIAL])
    model.wall_z = -0.2e-3
    rng = np.random.default_rng(7)
    model.set_velocity(np.arange(model.n_nodes), (0.0, 0.0, -700.0))
    model.v += rng.uniform(-60.0, 60.0, model.v.shape)                    # shear, rotation, hourglass
    model.symmetry_plane(mesh.node_sets["xmin"], 0)
    return model


def run(which: str, threads: int, nudge: bool = False):
    import numba

    from solver.simulation import Simulation
    numba.set_num_threads(threads)
    model = _bench_model() if which == "bench" else _impact_model()
    if nudge:
        model.v[:] = np.nextafter(model.v, np.inf)
    sim = Simulation(model, max_energy_error=None)
    sim.start()
    sim._cycles(CYCLES - 1, math.inf)
    state = {f: np.array(getattr(model, f)) for f in FIELDS}
    state["x"] = np.array(model.x)
    state["u"] = model.x - model.x0        # displacement: x itself hides errors below 1e-16 x
    state["time"] = np.array([sim.time])
    state["eroded"] = np.array([sim.eroded_count])
    return state


def _rel(a, b):
    scale = max(np.abs(b).max(), 1e-300)
    return float(np.abs(a - b).max() / scale)


def main(argv):
    mode = argv[0]
    if mode == "threads":
        ok = True
        for which in ("bench", "impact"):
            s1, s2 = run(which, 1), run(which, 2)
            same = {f: np.array_equal(s1[f], s2[f]) for f in ("x", "v", "dev_stress", "pressure", "energy")}
            ok &= all(same.values())
            print(which, "1 vs 2 threads bitwise equal:", same)
        print("PASS" if ok else "FAIL")
        return 0 if ok else 1
    folder = Path(argv[1])
    folder.mkdir(parents=True, exist_ok=True)
    ok = True
    for which in ("bench", "impact"):
        state = run(which, 1)
        if mode == "save":
            np.savez(folder / f"{which}.npz", **state)
            nudged = run(which, 1, nudge=True)
            np.savez(folder / f"{which}_floor.npz", **{f: _rel(nudged[f], state[f]) for f in state})
            print(which, "saved; max plastic strain", float(state["plastic_strain"].max()),
                  "failing elements", int((state["alive"] < 1).sum()))
            continue
        ref = np.load(folder / f"{which}.npz")
        floor = np.load(folder / f"{which}_floor.npz")
        print(f"{which}: field  relative max-norm difference  (round-off floor: one-ulp nudge)")
        for f in ref.files:
            error = _rel(state[f], ref[f])
            good = error <= 10.0 * max(float(floor[f]), 1e-14)
            ok &= good
            print(f"  {f:18s} {error:.1e}  ({float(floor[f]):.1e}){'' if good else '  FAIL'}")
    if mode == "compare":
        print("PASS (within 10x the round-off floor)" if ok else "FAIL")
        return 0 if ok else 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
