"""A failing element's stable step (solver/erosion.failing_element_time_step): its forces are its
stress factor times those of a live element, so its step is the live one over sqrt(factor), in both
element formulations; a live element's step is unchanged. The step then taken stays stable: a
block whose cells all fail at once keeps its energy balance with the longer steps."""
import math

import numpy as np
import pytest

from solver.erosion import RAMP
from solver.mesh.block import box
from solver.model import build_model
from solver.reference.materials import GELATIN_10PCT_4C, STEEL_1006
from solver.simulation import Simulation


def _cube_step(material, alive):
    """Stable step [s] of one 1 mm cube, squeezed 2 % along z and moving inwards at 10 m/s (so the
    bulk viscosity is on), with its stress factor at `alive` before the pass."""
    mesh = box(1, 1, 1, 1e-3, 1e-3, 1e-3)
    model = build_model(mesh.nodes, mesh.elements, np.zeros(1, np.int32), [material])
    model.x[:, 2] *= 0.98
    model.v[:, 2] = -10.0 * model.x[:, 2] / 1e-3
    model.alive[0] = alive
    sim = Simulation(model, max_energy_error=None)
    sim.element_pass_only(1e-9)
    return float(sim.chunk_dt[0]), float(model.alive[0])


@pytest.mark.parametrize("material", [GELATIN_10PCT_4C, STEEL_1006], ids=["one_point gel", "selective_reduced steel"])
@pytest.mark.parametrize("alive_before", [0.8, 0.3, 0.13])
def test_a_failing_cell_steps_over_the_square_root_of_its_factor(material, alive_before):
    live, factor_live = _cube_step(material, 1.0)
    failing, factor = _cube_step(material, alive_before)
    assert factor_live == 1.0
    assert factor == pytest.approx(alive_before * RAMP)           # the ramp took its cycle
    assert failing == pytest.approx(live / math.sqrt(factor), rel=1e-9)


def test_a_block_failing_at_once_stays_stable_with_the_longer_steps():
    """4 x 4 x 4 gel cells, compressed and moving, all set failing together: they ramp down over
    ~10 cycles at steps up to 3x the live one, with no growth of the energy (an unstable step would
    amplify the motion within a few cycles)."""
    n, h = 4, 1e-3
    mesh = box(n, n, n, h, h, h)
    model = build_model(mesh.nodes, mesh.elements, np.zeros(n ** 3, np.int32), [GELATIN_10PCT_4C])
    rng = np.random.default_rng(1)
    model.v[:] = -2000.0 * (model.x - model.x.mean(0)) + rng.normal(0.0, 5.0, model.v.shape)
    sim = Simulation(model, max_energy_error=None)
    sim.start()
    sim.advance(0.2e-6)                                           # a few live cycles: compressed, stressed
    live_dt = sim.dt
    model.alive[:] = 0.9                                          # all fail from the next cycle
    start = sim.audit()
    budget = start.total() + start.eroded_internal
    energies, steps = [], []
    while (model.alive > 0).any() and sim.steps < 200:
        steps.append(sim.dt)                                      # the step the next cycle takes
        sim.advance(sim.time + 1e-12, max_steps=1, chunk_steps=1)
        a = sim.audit()
        energies.append(a.total() + a.eroded_internal)            # a dying cell's energy is booked eroded
    assert not (model.alive > 0).any()
    assert max(steps) > 2.0 * live_dt                             # the longer steps were taken
    assert np.all(np.isfinite(energies)) and np.all(np.isfinite(model.v))
    assert max(energies) <= budget * 1.001                        # nothing grows
