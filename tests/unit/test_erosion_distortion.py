"""Time-step erosion (Material.erosion_distortion, solver/kernels/element_pass.py): a gel cell
squashed to a sliver without reaching its failure strain starts its erosion ramp, so that it no
longer sets the time step of the whole model; a cell that keeps a third of its length does not,
and a material without the criterion never does."""
import math

import numpy as np
import pytest

from solver.erosion import FIRST_RAMP
from solver.mesh.block import box
from solver.model import build_model
from solver.reference.materials import GELATIN_10PCT_4C, MaterialError, validate_material
from solver.simulation import Simulation


def _squashed_cell(material, thickness):
    """One 1 mm gel cube flattened to `thickness` along z and spread in x and y at equal volume,
    at rest (no strain rate, so no plastic strain): its time-step length falls to `thickness`."""
    mesh = box(1, 1, 1, 1e-3, 1e-3, 1e-3)
    model = build_model(mesh.nodes, mesh.elements, np.zeros(1, np.int32), [material])
    spread = 1.0 / math.sqrt(thickness)
    model.x[:, 0] *= spread
    model.x[:, 1] *= spread
    model.x[:, 2] *= thickness
    sim = Simulation(model, max_energy_error=None)
    sim.advance(1e-12, chunk_steps=1, max_steps=1)
    return model


def test_initial_lengths_are_the_time_step_lengths():
    model = _squashed_cell(GELATIN_10PCT_4C, 1.0)
    assert model.length0[0] == pytest.approx(1e-3, rel=1e-12)


def test_a_cell_squashed_below_a_quarter_of_its_length_starts_to_erode():
    assert GELATIN_10PCT_4C.erosion_distortion == 0.25
    model = _squashed_cell(GELATIN_10PCT_4C, 0.2)
    assert model.plastic_strain[0] == 0.0
    assert model.alive[0] == pytest.approx(FIRST_RAMP)


def test_a_cell_with_a_third_of_its_length_stays():
    model = _squashed_cell(GELATIN_10PCT_4C, 0.3)
    assert model.alive[0] == 1.0


def test_without_the_criterion_the_sliver_stays():
    model = _squashed_cell(GELATIN_10PCT_4C.with_(name="gel-no-distortion-erosion", erosion_distortion=None), 0.2)
    assert model.alive[0] == 1.0


@pytest.mark.parametrize("value", [0.0, 1.0, -0.1, float("nan")])
def test_the_criterion_must_be_a_fraction(value):
    with pytest.raises(MaterialError, match="erosion_distortion"):
        validate_material(GELATIN_10PCT_4C.with_(name="bad", erosion_distortion=value))


def test_the_criterion_is_refused_where_the_element_does_not_apply_it():
    with pytest.raises(MaterialError, match="one-point element only"):
        validate_material(GELATIN_10PCT_4C.with_(name="bad", element_formulation="selective_reduced"))
