"""Which faces the eroding contact treats as surface (solver/contact/penalty.face_is_active):
TYPE25 logic (exactly one element alive), plus the face between an intact element and one in
its erosion ramp, so the gel behind a failing element is already guarded."""
import numpy as np
import pytest

from solver.contact.penalty import RIGID_OWNER, face_is_active

OWNER, OTHER = 0, 1


@pytest.mark.parametrize("alive_owner, alive_other, expected", [
    (1.0, 1.0, 0),        # inner face
    (1.0, 0.0, 1),        # the other eroded: the owner's surface
    (0.0, 1.0, -1),       # the owner eroded: the other's surface, normal reversed
    (0.0, 0.0, 0),        # both eroded
    (1.0, 0.5, 1),        # the other failing: the owner's surface
    (0.5, 1.0, -1),       # the owner failing: the other's surface
    (0.5, 0.3, 0),        # both failing
    (0.5, 0.0, 1),        # failing next to eroded: still the failing element's surface
])
def test_inner_face(alive_owner, alive_other, expected):
    alive = np.array([alive_owner, alive_other])
    assert face_is_active(0, np.array([OWNER]), np.array([OTHER]), alive) == expected


@pytest.mark.parametrize("alive_owner, expected", [(1.0, 1), (0.4, 1), (0.0, 0)])
def test_block_surface_and_rigid_faces(alive_owner, expected):
    alive = np.array([alive_owner])
    assert face_is_active(0, np.array([OWNER]), np.array([-1]), alive) == expected
    assert face_is_active(0, np.array([RIGID_OWNER]), np.array([-1]), alive) == 1
