"""scripts/profile_cycle.py: its timed Python copy of the time loop runs the compiled loop's cycles to the bit,
and times every kernel call by phase."""
import copy
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
from profile_cycle import format_profile, profile  # noqa: E402

from solver.builder import build_case
from solver.scene import Scene
from solver.simulation import Simulation


def test_the_timed_copy_runs_the_compiled_loops_cycles_to_the_bit():
    # a subcycled, yawed 7N6 in a small block: contact, a rigid projectile and the levels all take part
    scene = Scene(projectile="7n6", impact_velocity_m_s=918, yaw_deg=1.5, preset="preview",
                  block={"length_mm": 40, "width_mm": 30, "height_mm": 30}, effects={"time_subcycling": True})
    case = build_case(scene)
    sim = Simulation(case.model, contact=case.contact, rigid=case.rigid, subcycling=True)
    sim.start()
    sim.advance(0.02e-3)
    twin = copy.deepcopy(sim)
    steps_before = sim.steps
    times, wall = profile(sim, 12)
    for _ in range(12):                  # the compiled loop, called as profile() calls the copy
        twin._cycles(4, float("inf"))
    assert sim.steps == twin.steps and sim.time == twin.time
    for name in ("x", "v", "dev_stress", "pressure", "energy", "alive", "element_forces"):
        np.testing.assert_array_equal(getattr(sim.model, name), getattr(twin.model, name))
    np.testing.assert_array_equal(sim.work_totals, twin.work_totals)
    for a, b in zip(sim._subcycle, twin._subcycle):
        np.testing.assert_array_equal(a, b)
    # every step's element pass, node pass and contact pass timed, by phase (a cycle with no coarse node
    # is one step at phase 0, so phase 0 has the most)
    steps = sim.steps - steps_before
    for kernel in ("element_pass", "node_pass", "contact_step"):
        counts = [len(times.get((kernel, phase), [])) for phase in range(4)]
        assert sum(counts) == steps and min(counts) > 0
    assert len(times[("assign_levels", 0)]) == len(times[("element_pass", 0)]) and wall > 0
    table = format_profile(times, wall, 12)
    assert "element_pass         phase 0" in table
