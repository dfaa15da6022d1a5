"""The geometric penetration check: a projectile node inside a live gel element at a known
depth gives that depth over the element size; outside, or in a dead element, gives 0."""
import numpy as np
import pytest

from solver.analysis.penetration import deepest_inside
from solver.mesh.block import box


def _cube(h=2e-3):
    mesh = box(1, 1, 1, h, h, h)
    vol = np.array([h ** 3])
    return mesh, vol


@pytest.mark.parametrize("point, depth", [((0.5, 0.5, 0.1), 0.1), ((0.5, 0.5, 0.5), 0.5), ((0.3, 0.8, 0.6), 0.2),
                                          ((0.5, 0.5, 1.2), 0.0), ((-0.1, 0.5, 0.5), 0.0)])
def test_depth_of_a_node_in_a_cube(point, depth):
    h = 2e-3
    mesh, vol = _cube(h)
    x = np.vstack([mesh.nodes, np.array(point) * h])
    probe = np.array([x.shape[0] - 1])
    where = np.full(2, -1, dtype=np.int64)
    worst = deepest_inside(x, mesh.elements, vol, np.ones(1), np.array([0]), probe, where)
    assert worst == pytest.approx(depth, abs=1e-12)
    assert (where[0] == probe[0]) == (depth > 0)


def test_dead_elements_hold_nothing_and_a_distorted_hex_still_works():
    h = 1e-3
    mesh, vol = _cube(h)
    x = np.vstack([mesh.nodes, [[0.5 * h, 0.5 * h, 0.25 * h]]])
    probe = np.array([8])
    where = np.full(2, -1, dtype=np.int64)
    assert deepest_inside(x, mesh.elements, vol, np.zeros(1), np.array([0]), probe, where) == 0.0
    x[mesh.elements[0, 4:], 2] += 0.3 * h           # stretch the top face up: still inside, 0.25 h from the bottom
    volume = np.array([1.3 * h ** 3])
    got = deepest_inside(x, mesh.elements, volume, np.ones(1), np.array([0]), probe, where)
    assert got == pytest.approx(0.25 / np.cbrt(1.3), rel=1e-9)
