"""The solver's watchdog (issue #8): a run that goes numerically wrong stops with a WatchdogError
that says what went wrong and where. Tiny gelatin boxes driven by `Simulation` directly, the
fault put into the model by hand between two chunks of steps. (The service side, a job marked
failed with the watchdog's message, is tested in tests/service.)"""
from __future__ import annotations

import re

import numpy as np
import pytest

from solver.mesh.block import box
from solver.model import build_model
from solver.reference.materials import GELATIN_10PCT_4C
from solver.simulation import Simulation, WatchdogError


def _running_box(material=GELATIN_10PCT_4C, **simulation_options):
    """A 6 mm gel cube, 1 mm elements, squeezed against its fixed base at 20 m/s, 20 steps in."""
    mesh = box(6, 6, 6, 6e-3, 6e-3, 6e-3)
    model = build_model(mesh.nodes, mesh.elements, np.zeros(len(mesh.elements), np.int32), [material])
    model.set_velocity(np.arange(model.n_nodes), (0.0, 0.0, -20.0))
    model.fix(mesh.node_sets["zmin"])
    sim = Simulation(model, **simulation_options)
    sim.start()
    sim.advance(sim.time + 20 * sim.dt)
    return model, sim


def _named_element(message: str) -> int:
    found = re.search(r"element (\d+) \(", message)
    assert found, f"no element named in: {message}"
    return int(found.group(1))


def _centre_node(model) -> int:
    return int(np.argmin(np.linalg.norm(model.x - model.x.mean(axis=0), axis=1)))


def test_a_nan_velocity_stops_the_run_and_says_so():
    model, sim = _running_box()
    model.v[_centre_node(model), 0] = np.nan
    with pytest.raises(WatchdogError) as err:
        sim.advance(sim.time + 50 * sim.dt)
    message = str(err.value)
    assert "non-finite" in message and "ms" in message and "step" in message, message
    _named_element(message)
    assert sim.steps < 30, "the run went on past the NaN"


def test_a_nan_velocity_is_reported_where_it_is():
    model, sim = _running_box()
    node = _centre_node(model)
    model.v[node, 0] = np.nan
    with pytest.raises(WatchdogError) as err:
        sim.advance(sim.time + 50 * sim.dt)
    holding = set(np.flatnonzero((model.conn == node).any(axis=1)).tolist())
    message = str(err.value)
    assert _named_element(message) in holding or f"node {node}" in message, message


def test_a_crushed_element_collapses_the_time_step_and_is_named():
    # the gel card erodes a cell crushed below 0.6 of its volume at once (Material.
    # erosion_volume_ratio, tests/unit/test_erosion_volume.py); the watchdog is what stops a run
    # where no erosion criterion catches the crushed element, so the criterion is off here
    gel = GELATIN_10PCT_4C.with_(name="gel-no-crush-erosion", erosion_volume_ratio=None)
    model, sim = _running_box(gel, max_energy_error=None)
    e = 93                                         # an inner element (2nd layer)
    n = model.conn[e]
    # its top face pressed onto its bottom face: 5 % of its height left
    model.x[n[4:]] = model.x[n[:4]] + 0.05 * (model.x[n[4:]] - model.x[n[:4]])
    with pytest.raises(WatchdogError) as err:
        sim.advance(sim.time + 5e-6)
    message = str(err.value)
    assert "time step collapsed below 1%" in message and "initial value" in message, message
    assert _named_element(message) == int(model.original_element[e]), message
    assert "crushed or distorted" in message


def test_the_gel_card_erodes_the_crushed_element_instead():
    model, sim = _running_box(max_energy_error=None)
    e = 93
    n = model.conn[e]
    model.x[n[4:]] = model.x[n[:4]] + 0.05 * (model.x[n[4:]] - model.x[n[:4]])
    sim.advance(sim.time + 5e-6)                    # runs through
    assert model.alive[e] == 0.0
    # far above the watchdog's 1 % floor: the neighbours stretched by the moved nodes set the step
    # (0.46 of the initial one when this was written)
    assert sim.dt >= 0.2 * sim.dt_initial


def test_energy_growth_stops_the_run_and_says_so():
    model, sim = _running_box()                     # max_energy_error 25 % by default
    model.v[:, 0] += 50.0                           # energy from nowhere: no external work
    with pytest.raises(WatchdogError) as err:
        sim.advance(sim.time + 200 * sim.dt)
    message = str(err.value)
    assert "energy balance error +" in message and "growing" in message and "ms" in message, message
    _named_element(message)
