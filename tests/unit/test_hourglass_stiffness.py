"""The stiffness form of the hourglass control (solver/kernels/hex8.py, Material.hourglass_stiffness):
its spring against the fully integrated element, its objectivity and its energy bookkeeping."""
import numpy as np
import pytest

from solver.kernels.hex8 import HOURGLASS_BASE
from solver.materials import params as P
from solver.mesh.block import box
from solver.model import build_model
from solver.reference.materials import STEEL_ELASTIC, MaterialError, validate_material
from solver.simulation import Simulation

SIZE = 2e-3          # [m] cube side
ELASTIC = STEEL_ELASTIC.with_(name="steel-elastic-hg", hourglass_scale=0.0)   # spring only, no viscosity


def _cube(material):
    mesh = box(1, 1, 1, SIZE, SIZE, SIZE)
    return build_model(mesh.nodes, mesh.elements, np.zeros(1, np.int32), [material])


def _element_pass(model, dt):
    sim = Simulation(model, max_energy_error=None)
    sim.element_pass_only(dt)
    return sim


def _mode_field(m, mode, direction, amplitude):
    """Node displacements (by global node) of amplitude x hourglass mode along direction."""
    u = np.zeros((8, 3))
    u[m.conn[0], direction] = amplitude * HOURGLASS_BASE[mode]
    return u


def _mode_stiffness(material, mode, direction, amplitude=1e-9, dt=1e-9):
    """-(f . u) / q^2 after one step that moves the nodes by u = amplitude h_mode along direction,
    from rest: the element's stiffness against that mode (q = sum_a h_a u_a = 8 amplitude)."""
    m = _cube(material)
    u = _mode_field(m, mode, direction, amplitude)
    m.v[:] = u / dt
    m.x[:] = m.x0 + u
    _element_pass(m, dt)
    f = np.zeros((8, 3))
    f[m.conn[0]] = m.element_forces[0]
    q = 8.0 * amplitude
    return -float((f * u).sum()) / q ** 2


def test_spring_matches_the_fully_integrated_element_on_an_isochoric_mode():
    # h_1 (the eta-zeta mode) moved along x is pure shear: the 2x2x2 element (selective-reduced, its
    # volumetric part at the centroid sees nothing) resists it with its shear stiffness alone; the
    # one-point element's spring at hourglass_stiffness = 1 must be within 15 % of that
    selective = _mode_stiffness(ELASTIC.with_(element_formulation="selective_reduced"), 0, 0)
    spring = _mode_stiffness(ELASTIC.with_(hourglass_stiffness=1.0), 0, 0)
    none = _mode_stiffness(ELASTIC, 0, 0)
    G = ELASTIC.shear_modulus
    assert selective == pytest.approx(4.0 / 3.0 / 32.0 * G * SIZE, rel=0.02)   # analytic (docstring of the kernel)
    assert spring == pytest.approx(selective, rel=0.15)
    assert abs(none) < 1e-6 * spring           # the one-point element alone has no stiffness there
    # linear in the scale
    assert _mode_stiffness(ELASTIC.with_(hourglass_stiffness=0.25), 0, 0) == pytest.approx(0.25 * spring, rel=1e-9)


def test_a_linear_field_loads_no_spring():
    m = _cube(ELASTIC.with_(hourglass_stiffness=1.0))
    rng = np.random.default_rng(1)
    m.v[:] = m.x0 @ rng.uniform(-1, 1, (3, 3)).T * 1e3
    for _ in range(3):
        m.x[:] += m.v * 1e-9
        _element_pass(m, 1e-9)
    scale = np.abs(m.hourglass_previous[0, 12:]).max()
    assert scale < 1e-9 * (ELASTIC.shear_modulus * SIZE * 1e-6)


def test_a_loaded_spring_turns_with_the_element():
    # load the h_1 mode along x, then turn the element rigidly by 90 degrees about z in many small
    # steps: the spring force must end up along y with its magnitude kept (objectivity)
    m = _cube(ELASTIC.with_(hourglass_stiffness=1.0, hourglass_scale=0.0))
    dt = 1e-9
    u = _mode_field(m, 0, 0, 1e-8)
    m.v[:] = u / dt; m.x[:] = m.x0 + u
    _element_pass(m, dt)
    loaded = m.hourglass_previous[0, 12:].copy()
    assert abs(loaded[0]) > 0 and np.abs(loaded[[4, 8]]).max() == 0.0   # mode 0, rows x / y / z
    steps = 2000
    omega = (np.pi / 2) / (steps * dt)
    centre = m.x0.mean(axis=0)
    for n in range(steps):
        # exact rotation of the positions; the midpoint velocity of that rotation
        angle_new = (n + 1) * omega * dt
        c, s = np.cos(angle_new), np.sin(angle_new)
        Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
        base = m.x0 + u - centre
        x_new = base @ Rz.T + centre
        m.v[:] = (x_new - m.x) / dt
        m.x[:] = x_new
        _element_pass(m, dt)
    turned = m.hourglass_previous[0, 12:]
    assert abs(turned[4]) == pytest.approx(abs(loaded[0]), rel=1e-3)     # now along y
    assert abs(turned[0]) < 2e-3 * abs(loaded[0])


def test_spring_energy_is_booked_and_given_back():
    # move the mode out and back: the hourglass energy rises to 1/2 k q^2 and returns to ~0
    material = ELASTIC.with_(hourglass_stiffness=1.0)
    m = _cube(material)
    dt = 1e-9
    u = _mode_field(m, 1, 2, 1e-8)
    k = _mode_stiffness(material, 1, 2)
    for sign in (1.0, -1.0):
        for _ in range(10):
            step = sign * u / 10
            m.v[:] = step / dt
            m.x[:] += step
            _element_pass(m, dt)
        if sign > 0:
            stored = 0.5 * k * (8 * 1e-8) ** 2
            assert m.hourglass_energy[0] == pytest.approx(stored, rel=0.02)
    assert abs(m.hourglass_energy[0]) < 1e-3 * stored


def test_stiffness_is_packed_and_validated():
    m = _cube(ELASTIC.with_(hourglass_stiffness=0.3))
    assert m.mat_params[0, P.HOURGLASS_STIFFNESS] == 0.3
    with pytest.raises(MaterialError, match="hourglass_stiffness"):
        validate_material(ELASTIC.with_(hourglass_stiffness=-0.1))
    with pytest.raises(MaterialError, match="hourglass_stiffness"):
        validate_material(ELASTIC.with_(hourglass_stiffness=0.5, element_formulation="selective_reduced"))
