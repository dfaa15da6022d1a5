"""Deterministic assembly: a run gives bitwise identical results at 1 and 2 threads, with and without
time subcycling (whose level-0 substeps visit the element chunks in a spread order,
solver/kernels/schedule.py)."""
import math

import numba
import numpy as np
import pytest

from solver.mesh.block import box
from solver.model import build_model
from solver.reference.materials import GELATIN_10PCT_4C
from solver.simulation import Simulation


def _run(threads: int, subcycling: bool):
    numba.set_num_threads(threads)
    mesh = box(12, 10, 14, 12e-3, 10e-3, 14e-3, perturb=0.15, seed=4)
    model = build_model(mesh.nodes, mesh.elements, np.zeros(len(mesh.elements), np.int32), [GELATIN_10PCT_4C])
    model.set_velocity(np.arange(model.n_nodes), (0.0, 0.0, -300.0))   # hard impact: plastic flow and erosion
    model.fix(mesh.node_sets["zmin"])
    sim = Simulation(model, max_energy_error=None, subcycling=subcycling)
    sim.start()
    sim._cycles(60, math.inf)
    return model, sim


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 numba threads")
@pytest.mark.parametrize("subcycling", [False, True])
def test_one_and_two_threads_bitwise_identical(subcycling):
    try:
        a, sa = _run(1, subcycling)
        b, sb = _run(2, subcycling)
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert sa.eroded_count == sb.eroded_count and sa.eroded_count > 0
    for name in ("x", "v", "dev_stress", "pressure", "plastic_strain", "energy", "alive", "hourglass_energy"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert sa.time == sb.time
