"""Trace, step by step, how projectile nodes get inside live gel (the issue #8 penetration gate).

    .venv/bin/python tests/hard/trace_penetration.py CASE_OR_SCENE_JSON END_US [--gate 0.2]

CASE is a hard case name (small variant, tests/hard/hard_cases.py) or a scene as JSON. Every step,
each projectile surface node is tested with solver.analysis.penetration.deepest_inside; when one
is deeper than the gate (or 0.1 deeper than its last report) a line says where: the element, its
alive factor (below 1: in its erosion ramp) and plastic strain, how deep the node was the step
before, how many contact steps since the node was last in a pair, its contact offset
(solver/contact/pairs.py state columns), and each face of the element as (face, active
sign, neighbour, neighbour's alive factor). This is how the mechanisms in the README's hard-case
section were told apart. A diagnostic, not a test: it asserts nothing.
"""
from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import hard_cases  # noqa: E402
from solver.analysis.penetration import deepest_inside  # noqa: E402
from solver.builder import build_case  # noqa: E402
from solver.case_recorder import live_projectile_nodes  # noqa: E402
from solver.contact.pairs import H_COUNTER, S_OFFSET, S_STAMP, face_is_active  # noqa: E402
from solver.scene import parse_scene  # noqa: E402
from solver.simulation import CONTACT_STATE_INDEX, Simulation  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene", help="hard case name or scene JSON")
    ap.add_argument("end_us", type=float, help="simulated time to trace [µs]")
    ap.add_argument("--gate", type=float, default=0.2, help="report depths above this [element sizes]")
    args = ap.parse_args()
    if args.scene in hard_cases.BY_NAME:
        scene = parse_scene(hard_cases.BY_NAME[args.scene].scene_dict("small"))
    else:
        scene = parse_scene(json.loads(args.scene))
    case = build_case(scene)
    m = case.model
    sim = Simulation.for_case(case)     # the simulation run_case builds (solver/run.py)
    sim.start()
    faces = case.contact.faces
    faces_of = defaultdict(list)
    for f in range(faces.n_faces):
        for e in (int(faces.owner[f]), int(faces.other[f])):
            if e >= 0:
                faces_of[e].append(f)
    state = sim._contact_args[0][CONTACT_STATE_INDEX]      # the per-node contact history
    header = state.shape[0] - 1
    where = np.zeros(2, np.int64)
    one = np.zeros(1, np.int64)
    reported: dict[int, float] = {}
    worst = (0.0, None)
    step = 0
    while sim.time < args.end_us * 1e-6:
        x_before = m.x.copy()
        sim.advance(sim.time + 1e-15, chunk_steps=1, max_steps=1)
        step += 1
        for n in live_projectile_nodes(case):      # debris of a deforming projectile excluded
            one[0] = n
            depth = deepest_inside(m.x, m.conn, m.vol, m.alive, case.gel_element_ids, one, where)
            e = int(where[1])
            if depth > worst[0]:
                worst = (depth, (step, sim.time * 1e6, int(n), e))
            if depth <= args.gate or depth <= reported.get(int(n), -1.0) + 0.1:
                continue
            reported[int(n)] = depth
            face_states = []
            for f in faces_of[e]:
                other = int(faces.other[f]) if faces.owner[f] == e else int(faces.owner[f])
                face_states.append((f, face_is_active(f, faces.owner, faces.other, m.alive), other,
                                    round(float(m.alive[other]), 3) if other >= 0 else None))
            before = deepest_inside(x_before, m.conn, m.vol, m.alive, case.gel_element_ids, one, where)
            since = state[header, H_COUNTER] - state[n, S_STAMP]
            print(f"step {step} t={sim.time * 1e6:.3f} us node {n} element {e} depth {depth:.3f} "
                  f"(step before {before:.3f}) alive {m.alive[e]:.2f} eps_p {m.plastic_strain[e]:.2f} "
                  f"contact steps ago {'never' if since > 1e20 else f'{since:.0f}'} "
                  f"offset {state[n, S_OFFSET] * 1e3:.3f} mm "
                  f"faces {face_states}")
    print(f"{step} steps, dt {sim.dt:.3e} s; deepest {worst[0]:.3f} (step, t [us], node, element) {worst[1]}")


if __name__ == "__main__":
    main()
