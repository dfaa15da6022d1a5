"""Crush erosion (Material.erosion_volume_ratio, solver/kernels/element_pass.py): a gel cell
compressed below 0.6 of its volume -- past the range of the Us-Up shock law, which is singular at
V/V0 = 0.5 -- fails at once, after its energy took the step's work, instead of setting the model's
time step as its sound speed runs away (hard case oblique_45, full block: 139 -> 7.6 ns in 8 steps).
A cell at 0.65 (the Hugoniot of a 1500 m/s rigid impact is 0.67) stays."""
import math

import numpy as np
import pytest

from solver.mesh.block import box
from solver.model import build_model
from solver.reference.materials import GELATIN_10PCT_4C, MaterialError, validate_material
from solver.simulation import Simulation


def _compressed_cell(material, volume_ratio):
    """One 1 mm gel cube compressed equally in all three directions to `volume_ratio`, at rest."""
    mesh = box(1, 1, 1, 1e-3, 1e-3, 1e-3)
    model = build_model(mesh.nodes, mesh.elements, np.zeros(1, np.int32), [material])
    model.x[:] *= volume_ratio ** (1.0 / 3.0)
    sim = Simulation(model, max_energy_error=None)
    sim.advance(1e-12, chunk_steps=1, max_steps=1)
    return model, sim


def test_the_gel_card_carries_the_criterion():
    assert GELATIN_10PCT_4C.erosion_volume_ratio == 0.6
    # below the Us-Up singularity's volume ratio 1 - 1/s, above the 1500 m/s Hugoniot
    s = GELATIN_10PCT_4C.eos.s
    c0 = GELATIN_10PCT_4C.eos.c0
    assert 1.0 - 1.0 / s < 0.6 < 1.0 - 1500.0 / (c0 + s * 1500.0)


def test_a_cell_crushed_below_the_ratio_fails_at_once():
    model, sim = _compressed_cell(GELATIN_10PCT_4C, 0.55)
    assert model.alive[0] == 0.0
    assert np.all(model.element_forces[0] == 0.0)
    assert sim.eroded_count == 1


def test_a_cell_above_the_ratio_stays_and_sets_the_step():
    model, sim = _compressed_cell(GELATIN_10PCT_4C, 0.65)
    assert model.alive[0] == 1.0
    assert model.pressure[0] > 1e9                 # GPa-range shock pressure, still in the law's range
    assert sim.dt_element == 0


def test_without_the_criterion_the_crushed_cell_stays():
    gel = GELATIN_10PCT_4C.with_(name="gel-no-crush-erosion", erosion_volume_ratio=None)
    model, _ = _compressed_cell(gel, 0.55)
    assert model.alive[0] == 1.0


@pytest.mark.parametrize("value", [0.0, 1.0, -0.1, math.nan])
def test_the_ratio_must_be_a_fraction(value):
    with pytest.raises(MaterialError, match="erosion_volume_ratio"):
        validate_material(GELATIN_10PCT_4C.with_(name="bad", erosion_volume_ratio=value))
