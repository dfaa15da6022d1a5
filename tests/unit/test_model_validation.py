"""Bad input is refused before time stepping, with a message naming the element or field."""
import numpy as np
import pytest

from solver.mesh.block import box
from solver.model import ModelError, build_model
from solver.reference.materials import (GELATIN_10PCT_4C, STEEL_ELASTIC, MaterialError, MieGruneisen,
                                        LinearEOS)


def _box():
    return box(2, 2, 2, 2e-3, 2e-3, 2e-3)


def test_inverted_element_is_named():
    mesh = _box()
    elements = mesh.elements.copy()
    elements[5] = elements[5][[4, 5, 6, 7, 0, 1, 2, 3]]   # top and bottom swapped: inside out
    with pytest.raises(ModelError, match=r"element 5 .*inverted"):
        build_model(mesh.nodes, elements, np.zeros(8, np.int32), [GELATIN_10PCT_4C])


def test_nan_coordinate_is_named():
    mesh = _box()
    nodes = mesh.nodes.copy()
    nodes[7, 1] = np.nan
    with pytest.raises(ModelError, match=r"node 7 .*non-finite"):
        build_model(nodes, mesh.elements, np.zeros(8, np.int32), [GELATIN_10PCT_4C])


@pytest.mark.parametrize("field, value", [("density", -1030.0), ("shear_modulus", -1.0)])
def test_negative_constants_are_named(field, value):
    mesh = _box()
    bad = GELATIN_10PCT_4C.with_(**{field: value})
    with pytest.raises(MaterialError, match=field):
        build_model(mesh.nodes, mesh.elements, np.zeros(8, np.int32), [bad])


def test_negative_bulk_modulus_is_named():
    mesh = _box()
    bad = STEEL_ELASTIC.with_(eos=LinearEOS(bulk_modulus=-1.0))
    with pytest.raises(MaterialError, match="eos.bulk_modulus"):
        build_model(mesh.nodes, mesh.elements, np.zeros(8, np.int32), [bad])


def test_eos_without_constants_is_named():
    mesh = _box()
    bad = GELATIN_10PCT_4C.with_(eos=MieGruneisen(c0=float("nan"), s=2.0, gamma0=0.0))
    with pytest.raises(MaterialError, match="eos.c0"):
        build_model(mesh.nodes, mesh.elements, np.zeros(8, np.int32), [bad])
    missing = GELATIN_10PCT_4C.with_(eos=None)
    with pytest.raises(MaterialError, match="eos"):
        build_model(mesh.nodes, mesh.elements, np.zeros(8, np.int32), [missing])


def test_elements_are_grouped_by_material():
    mesh = _box()
    materials = np.array([1, 0, 1, 0, 1, 0, 1, 0], np.int32)
    model = build_model(mesh.nodes, mesh.elements, materials, [GELATIN_10PCT_4C, STEEL_ELASTIC])
    assert (np.diff(model.material) >= 0).all()
    assert (model.conn == mesh.elements[model.original_element]).all()
