"""`woundsim bench kernel`: the cost of one full explicit cycle per element.

Times the whole cycle (element pass with J2 + Mie-Grueneisen pressure + viscous hourglass +
bulk viscosity + element time step, deterministic force assembly, nodal update) on an
N-element gelatin block with nodes perturbed by 10 % of the spacing, hitting a fixed wall at
50 m/s so that the elements go plastic, after warm-up. Compile (or cache load) time is
measured separately on a tiny model first. Figures are medians of several timed runs in one
process; the host is noisy (shared/research/kernel_speed.md), so quote ranges.
"""
from __future__ import annotations

import math
import statistics
import time


def _gelatin_block(n_elements: int):
    import numpy as np

    from solver.mesh.block import box
    from solver.model import build_model
    from solver.reference.materials import GELATIN_10PCT_4C

    n_side = max(2, int(round((n_elements / 2.0) ** (1.0 / 3.0))))
    nz = max(2, int(round(n_elements / (n_side * n_side))))
    h = 1e-3
    mesh = box(n_side, n_side, nz, n_side * h, n_side * h, nz * h, perturb=0.1, seed=1)
    model = build_model(mesh.nodes, mesh.elements, np.zeros(len(mesh.elements), np.int32), [GELATIN_10PCT_4C])
    model.set_velocity(np.arange(model.n_nodes), (0.0, 0.0, -50.0))
    model.fix(mesh.node_sets["zmin"])
    return model


def bench_kernel(n_elements: int = 100_000, threads: int = 1, runs: int = 5, steps: int | None = None) -> dict:
    t0 = time.perf_counter()
    import numba

    from solver.simulation import Simulation
    numba.set_num_threads(threads)
    tiny = Simulation(_gelatin_block(64), max_energy_error=None)
    tiny.start()
    compile_s = time.perf_counter() - t0

    model = _gelatin_block(n_elements)
    sim = Simulation(model, max_energy_error=None)
    sim.start()
    if steps is None:
        steps = max(3, min(50, int(4e6 / model.n_elements)))
    sim._cycles(max(2, steps // 2), math.inf)          # warm-up
    samples = []
    for _ in range(runs):
        start = time.perf_counter()
        sim._cycles(steps, math.inf)
        samples.append((time.perf_counter() - start) / steps / model.n_elements * 1e9)
    return {
        "ns_per_element_cycle": statistics.median(samples),
        "ns_per_element_cycle_min": min(samples),
        "ns_per_element_cycle_max": max(samples),
        "elements": model.n_elements,
        "nodes": model.n_nodes,
        "threads": threads,
        "steps_per_run": steps,
        "runs": runs,
        "compile_s": compile_s,
        "bytes_per_element": model.bytes_per_element(),
        "threading_layer": numba.threading_layer(),
    }


def format_kernel(result: dict) -> str:
    return (f"{result['elements']} elements, {result['threads']} thread(s): "
            f"{result['ns_per_element_cycle']:.0f} ns per element-cycle "
            f"(min {result['ns_per_element_cycle_min']:.0f}, max {result['ns_per_element_cycle_max']:.0f}, "
            f"{result['runs']} runs x {result['steps_per_run']} steps); compile/cache load "
            f"{result['compile_s']:.2f} s; {result['bytes_per_element']:.0f} bytes per element")


BLOCKS = 8     # timed blocks per run and side in bench_contact


def bench_contact(projectile: str = "7n6", velocity: float = 918.0, preset: str = "preview",
                  threads: int = 1, warm_s: float = 30e-6, steps: int = 200, runs: int = 3) -> dict:
    """Share of the cycle that the contact adds (issue #3: target under 30 %).

    Two identical case models of the validation shot (300 x 120 x 120 mm block, quarter model, the
    planner's rigid/deformable choice):
    one is advanced `warm_s` into the block with contact so the bullet is embedded and the channel
    open; then `steps` cycles are timed with contact, and the same number on the twin model
    without contact (same mesh, same element and node passes), in BLOCKS blocks per run taken in
    turn. Medians over the blocks."""
    import numba

    from solver.builder import build_case
    from solver.scene import parse_scene
    from solver.simulation import Simulation
    numba.set_num_threads(threads)
    scene = parse_scene({"projectile": projectile, "impact_velocity_m_s": velocity, "yaw_deg": 0, "spin": False,
                         "preset": preset, "block": {"length_mm": 300, "width_mm": 120, "height_mm": 120},
                         "outputs": {"vtkhdf": False, "vtp": False, "plots": False}})
    with_contact = build_case(scene)
    bare = build_case(scene)
    sim = Simulation(with_contact.model, contact=with_contact.contact, rigid=with_contact.rigid,
                     max_energy_error=None)
    sim.advance(warm_s)
    twin = Simulation(bare.model, contact=None, rigid=bare.rigid, max_energy_error=None)
    twin.start()
    twin._cycles(steps, math.inf)                     # warm-up
    timed = {"contact": [], "no_contact": []}
    # short blocks taken in turn, BLOCKS per run: a slow stretch of a shared VM then falls on both sides
    # alike (with one block of `steps` per side and run, the share of the same code read 0.04-0.42
    # between runs on the 7N6 standard, session 32; in blocks 0.12-0.19 over six runs: still too coarse for
    # a change of a few per cent of the cycle: README "The contact" times such a change on contact_step alone)
    block = max(1, steps // BLOCKS)
    for _ in range(runs * BLOCKS):
        for name, s in (("contact", sim), ("no_contact", twin)):
            start = time.perf_counter()
            s._cycles(block, math.inf)
            timed[name].append((time.perf_counter() - start) / block / s.model.n_elements * 1e9)
    on, off = statistics.median(timed["contact"]), statistics.median(timed["no_contact"])
    return {"projectile": projectile, "velocity_m_s": velocity, "preset": preset, "threads": threads,
            "elements": with_contact.model.n_elements, "rigid_projectile": with_contact.rigid is not None,
            "ns_per_element_cycle_with_contact": on, "ns_per_element_cycle_without_contact": off,
            "contact_share": (on - off) / off, "steps_per_run": steps, "runs": runs, "blocks_per_run": BLOCKS,
            # how often the contact's candidate face list was rebuilt over the embedded run
            "contact_list_builds_per_step": sim.contact_search_builds / max(sim.steps, 1)}
