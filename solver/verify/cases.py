"""Verification cases with exact or code-converged answers (`woundsim verify`).

Each case builds a small model, runs the real solver and returns `VerifyResult`s: measured
value, target, tolerance, unit, pass/fail and wall time. They separate solver bugs from
gelatin-model uncertainty, the way OpenRadioss ships QA decks. Targets and their sources:
shared/research/solver_anchors.md §5 and physics_reference.md §5–§6 (cited per case).
"""
from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from typing import Callable

import numpy as np

from solver.mesh.block import box
from solver.mesh.revolve import cylinder
from solver.model import ALL_DOFS, Z_DOF, build_model
from solver.reference.materials import (GELATIN_10PCT_4C, STEEL_1006, STEEL_42CRMO4, STEEL_ELASTIC,
                                        Elastic, LinearEOS, Material)
from solver.simulation import Simulation


@dataclass
class VerifyResult:
    name: str
    measured: float
    target: float
    tolerance: float            # relative (fraction) unless `absolute` is set
    unit: str
    passed: bool
    wall_s: float = 0.0
    absolute: bool = False
    detail: str = ""
    extra: dict = field(default_factory=dict)
    quantity: str = ""          # which measurement of the case (a case may check several)
    criterion: str = ""         # the pass rule as printed, where it is no "<= tolerance" / "± %" (">= 1.5")

    def as_dict(self) -> dict:
        d = asdict(self)
        d["pass"] = d.pop("passed")
        return d


def _relative_check(name, measured, target, tolerance, unit, detail="", **extra) -> VerifyResult:
    ok = bool(np.isfinite(measured) and abs(measured - target) <= tolerance * abs(target))
    return VerifyResult(name, float(measured), float(target), tolerance, unit, ok, detail=detail, extra=extra)


def _below(name, measured, limit, unit, detail="", **extra) -> VerifyResult:
    ok = bool(np.isfinite(measured) and measured <= limit)
    return VerifyResult(name, float(measured), 0.0, float(limit), unit, ok, absolute=True, detail=detail, extra=extra)


def _model(mesh, material: Material, **kw):
    return build_model(mesh.nodes, mesh.elements, np.zeros(len(mesh.elements), np.int32), [material], **kw)


# ------------------------------------------------------------------------------------------
# patch test: MacNeal & Harder 1985 distorted 7-element cube (solver_anchors §5.2)
# ------------------------------------------------------------------------------------------
MACNEAL_HARDER_INTERIOR = np.array([
    [0.249, 0.342, 0.192], [0.826, 0.288, 0.288], [0.850, 0.649, 0.263], [0.273, 0.750, 0.230],
    [0.320, 0.186, 0.643], [0.677, 0.305, 0.683], [0.788, 0.693, 0.644], [0.165, 0.745, 0.702]])


def macneal_harder_mesh():
    from solver.kernels.geometry import hex_volumes
    from solver.mesh.hexmesh import HexMesh
    corners = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                        [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], dtype=float)
    nodes = np.vstack([corners, MACNEAL_HARDER_INTERIOR])
    quads = [([0, 1, 2, 3], [8, 9, 10, 11]), ([12, 13, 14, 15], [4, 5, 6, 7]),
             ([0, 1, 5, 4], [8, 9, 13, 12]), ([3, 2, 6, 7], [11, 10, 14, 15]),
             ([0, 3, 7, 4], [8, 11, 15, 12]), ([1, 2, 6, 5], [9, 10, 14, 13])]
    elements = [[8, 9, 10, 11, 12, 13, 14, 15]]
    for bottom, top in quads:
        hexa = bottom + top
        if hex_volumes(nodes, np.array([hexa], dtype=np.int32))[0] < 0:   # orient it positively
            hexa = [bottom[0], bottom[3], bottom[2], bottom[1], top[0], top[3], top[2], top[1]]
        elements.append(hexa)
    # One of the seven (between the y = 0 face and the inner hex) has a slightly folded corner
    # at interior node (0.320, 0.186, 0.643): corner triple product -0.0127 with positive volume.
    # The one-point FB element needs only a positive volume, so the patch is used as published.
    return HexMesh(nodes, np.array(elements))


def patch_test() -> list[VerifyResult]:
    """Boundary nodes follow u = 1e-3 (2x+y+z)/2, ... ; the 8 interior nodes are free.

    Exact: every eps_ii = gamma_ij = 1e-3, sigma_ii = 2000, tau_ij = 400 (E = 1e6, nu = 0.25).
    All nodes start on the linear field; the element passes the patch test only if the
    interior nodes feel no net force (sum of b_a around a node = 0, hourglass orthogonal to
    linear fields), so they stay on the field and the stress is exact. Run at 1e-3 of the
    amplitude (strain 1e-7) and scaled back: geometric non-linearity is then of order 1e-7 and
    the round-off of displacements that small against coordinates of order 1 is ~1e-7 too.
    """
    E, nu = 1.0e6, 0.25
    mat = Material("patch-elastic", density=1000.0, shear_modulus=E / (2 * (1 + nu)), strength=Elastic(),
                   eos=LinearEOS(E / (3 * (1 - 2 * nu))))
    mesh = macneal_harder_mesh()
    model = _model(mesh, mat, require_positive_corners=False)
    scale = 1e-4
    duration = 2e-3
    grad = scale * 1e-3 * np.array([[2, 1, 1], [1, 2, 1], [1, 1, 2]]) / 2.0   # du_i/dx_j
    velocity = model.x0 @ grad.T / duration
    boundary = np.arange(8)
    model.v[:] = velocity
    model.constrain(boundary, ALL_DOFS)
    model.v[boundary] = velocity[boundary]
    sim = Simulation(model, dt_cap=duration / 400)
    sim.advance(duration)
    # the stress is one step behind the coordinates (it was last updated at t - dt)
    imposed = (sim.time - sim.dt) / duration
    exact_normal, exact_shear = 2000.0 * imposed, 400.0 * imposed
    sigma = model.dev_stress.copy()
    sigma[:, :3] -= model.pressure[:, None]
    sigma /= scale
    err_normal = np.abs(sigma[:, :3] - exact_normal).max() / exact_normal
    err_shear = np.abs(sigma[:, 3:] - exact_shear).max() / exact_normal
    sigma /= imposed
    drift = np.abs(model.x[8:] - (model.x0[8:] + model.x0[8:] @ grad.T)).max() / (scale * 1e-3)
    worst = max(err_normal, err_shear)
    r = _below("patch-test", worst, 1e-6, "relative stress error",
               detail=f"max |sigma - exact| / 2000 over 7 distorted elements (normal {err_normal:.1e}, "
                      f"shear {err_shear:.1e}); interior-node drift {drift:.1e} of the imposed strain")
    r.extra = {"sigma_xx": float(sigma[:, 0].mean()), "tau_xy": float(sigma[:, 3].mean())}
    return [r]


# ------------------------------------------------------------------------------------------
def hourglass_linear_field() -> list[VerifyResult]:
    """A linear velocity field v = v0 + L x on a distorted mesh gives zero FB hourglass force
    (gamma vectors are orthogonal to linear fields, FB 1981); a checkerboard field does not."""
    from solver.verify.hourglass_probe import max_hourglass_force
    mesh = box(5, 4, 6, 5e-3, 4e-3, 6e-3, perturb=0.2, seed=3)
    rng = np.random.default_rng(7)
    L = rng.normal(size=(3, 3)) * 100.0
    v = rng.normal(size=3) + mesh.nodes @ L.T
    linear, vscale = max_hourglass_force(mesh.nodes, mesh.elements, v)
    ijk = np.rint(mesh.nodes / 1e-3).astype(int)
    checker = np.where((ijk.sum(axis=1) % 2) == 0, 1.0, -1.0)[:, None] * np.array([1.0, 0.5, 0.25])
    hourglass, cscale = max_hourglass_force(mesh.nodes, mesh.elements, checker)
    ratio = linear / vscale
    return [_below("hourglass-linear-field", ratio, 1e-12, "max|f_hg| / max|v|",
                   detail=f"linear field {ratio:.1e}; checkerboard field {hourglass / cscale:.2f} (must be O(1))",
                   checkerboard=float(hourglass / cscale))]


# ------------------------------------------------------------------------------------------
def rigid_rotation() -> list[VerifyResult]:
    """Rotate a pre-stressed block rigidly by 90 deg about a skew axis (solver_anchors §5.3):
    the stress must rotate with it, sigma = R sigma0 R^T, and its invariants must not change."""
    mesh = box(3, 3, 3, 3e-3, 3e-3, 3e-3, perturb=0.15, seed=5)
    model = _model(mesh, STEEL_ELASTIC)
    s0 = np.array([100.0, -60.0, -40.0, 30.0, 10.0, -20.0]) * 1e6
    model.dev_stress[:] = s0
    axis = np.array([1.0, 2.0, 3.0]) / math.sqrt(14.0)
    centre = model.x0.mean(axis=0)
    X = model.x0 - centre
    n_steps = 400
    total = math.pi / 2
    dt = 1e-9
    model.constrain(np.arange(model.n_nodes), ALL_DOFS)

    def rotation(angle):
        K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K

    # The element pass must see the velocity of the interval that ended at the current
    # configuration and the node pass the next chord, so the kernels are called directly with
    # the exact chord velocities in between (x_n = R(t_n) X to round-off at every step).
    from solver.kernels.node_pass import node_pass
    sim = Simulation(model, dt_cap=dt, max_energy_error=None)
    forces = model.element_forces.reshape(-1, 3)
    m = model
    for step in range(n_steps):
        dt_old = dt if step > 0 else 0.0     # the initial stress is the stress at t = 0
        sim.element_pass_only(dt_old)
        target = centre + X @ rotation(total * (step + 1) / n_steps).T
        m.v[:] = (target - m.x) / dt
        node_pass(m.x, m.v, m.mass, m.constrained, forces, m.node_slot_ptr, m.node_slots, m.external_force,
                  m.tie_arrays()[3], dt, dt, False, 0.0, sim.chunk_sums,
                  np.zeros(0, np.int8), np.zeros(0), 0, np.zeros(3))
    # one more element pass brings the stress to the final configuration
    sim.element_pass_only(dt)
    R = rotation(total)
    S0 = _tensor(s0)
    expected = R @ S0 @ R.T
    got = np.array([_tensor(s) for s in model.dev_stress])
    err = np.abs(got - expected).max() / np.abs(S0).max()
    j2_0 = 0.5 * np.sum(S0 * S0)
    j3_0 = np.linalg.det(S0)
    j2 = 0.5 * np.einsum("eij,eij->e", got, got)
    j3 = np.linalg.det(got)
    inv_err = max(np.abs(j2 / j2_0 - 1).max(), np.abs(j3 / j3_0 - 1).max())
    return [_below("rigid-rotation", max(err, inv_err), 1e-9, "relative error",
                   detail=f"stress vs R s0 R^T {err:.1e}; invariants J2, J3 changed by {inv_err:.1e} "
                          f"after a 90 deg rotation in {n_steps} steps")]


def _tensor(s):
    return np.array([[s[0], s[3], s[5]], [s[3], s[1], s[4]], [s[5], s[4], s[2]]])


# ------------------------------------------------------------------------------------------
def bar_wave_steel() -> list[VerifyResult]:
    """1-D elastic wave in a thin free steel bar: bar speed sqrt(E/rho) = 5172 m/s
    (E 210 GPa, rho 7850; solver_anchors §5.4). A constant 1 m/s is imposed at z = 0; the speed
    is the distance between two stations over the difference of the times the axial stress
    reaches half its plateau (rho c v = 40.6 MPa), which cancels the rise time."""
    h = 1e-3
    n_axial = 240
    mesh = box(2, 2, n_axial, 2 * h, 2 * h, n_axial * h)
    model = _model(mesh, STEEL_ELASTIC)
    model.constrain(mesh.node_sets["zmin"], Z_DOF, (0.0, 0.0, 1.0))
    c_bar = math.sqrt(210e9 / 7850.0)
    plateau = 7850.0 * c_bar * 1.0
    stations = (60e-3, 180e-3)
    centroids_z = mesh.nodes[mesh.elements].mean(axis=1)[:, 2]
    rows = [np.flatnonzero(np.abs(centroids_z - z) < 0.51 * h) for z in stations]
    crossing = [None, None]
    sim = Simulation(model)
    t_end = 1.1 * stations[1] / c_bar
    previous = (0.0, [0.0, 0.0])

    def watch(s: Simulation):
        nonlocal previous
        sz = -(model.dev_stress[:, 2] - model.pressure)
        for i, idx in enumerate(rows):
            value = sz[idx].mean()
            if crossing[i] is None and value >= 0.5 * plateau:
                t0, v0 = previous[0], previous[1][i]
                crossing[i] = t0 + (s.time - t0) * (0.5 * plateau - v0) / (value - v0)
        previous = (s.time, [sz[idx].mean() for idx in rows])

    sim.advance(t_end, chunk_steps=2, on_chunk=watch)
    if None in crossing:
        speed = float("nan")
    else:
        speed = (stations[1] - stations[0]) / (crossing[1] - crossing[0])
    return [_relative_check("bar-wave-steel", speed, c_bar, 0.02, "m/s",
                            detail="half-plateau arrival at z = 60 and 180 mm, 2x2 elements of 1 mm")]


# ------------------------------------------------------------------------------------------
def hugoniot_gelatin() -> list[VerifyResult]:
    """Piston at 500 m/s into gelatin (Mie-Grueneisen rho0 1030, c0 1520, s 2.0) in uniaxial
    strain: Us = c0 + s up = 2520 m/s, P = rho0 Us up = 1.298 GPa (Rankine-Hugoniot;
    physics_reference §6 target 3). Measured once the front is resolved: the front position
    (where p crosses half the plateau) at two times, and the mean plateau pressure."""
    h = 0.25e-3
    n = 400
    mesh = box(1, 1, n, h, h, n * h)
    model = _model(mesh, GELATIN_10PCT_4C)
    model.symmetry_plane(np.concatenate([mesh.node_sets["xmin"], mesh.node_sets["xmax"]]), 0)
    model.symmetry_plane(np.concatenate([mesh.node_sets["ymin"], mesh.node_sets["ymax"]]), 1)
    up = 500.0
    model.constrain(mesh.node_sets["zmin"], Z_DOF, (0.0, 0.0, up))
    us_exact = 1520.0 + 2.0 * up
    p_exact = 1030.0 * us_exact * up
    z0 = model.x0[model.conn].mean(axis=1)[:, 2]
    sim = Simulation(model)
    fronts = []
    for t in (15e-6, 30e-6):
        sim.advance(t)
        p = model.pressure
        behind = np.flatnonzero(p > 0.5 * p_exact)
        k = behind.max()
        # linear interpolation of the half-plateau crossing in initial (Lagrangian) coordinates
        frac = (p[k] - 0.5 * p_exact) / max(p[k] - p[k + 1], 1e-30)
        fronts.append((sim.time, z0[k] + frac * h))
        if t == 30e-6:
            front_z = fronts[-1][1]
            plateau = p[(z0 > 0.2 * front_z) & (z0 < 0.8 * front_z)].mean()
    us = (fronts[1][1] - fronts[0][1]) / (fronts[1][0] - fronts[0][0])
    return [
        _relative_check("hugoniot-gelatin", us, us_exact, 0.03, "m/s", detail="shock speed Us"),
        _relative_check("hugoniot-gelatin-pressure", plateau, p_exact, 0.03, "Pa", detail="plateau pressure"),
    ]


# ------------------------------------------------------------------------------------------
def johnson_cook_1006() -> list[VerifyResult]:
    """One element in uniaxial stress, 1006 steel JC (A 350, B 275 MPa, n 0.36, C 0.022),
    isothermal: flow stress at eps_p = 0.2 is 504.1 MPa at 1/s and 606.2 MPa at 1e4/s
    (physics_reference §6 target 4, [D] from the JC 1983 constants). The element size is chosen
    so that each run takes ~1000 steps and stays quasi-static (loading time >> wave transit)."""
    results = []
    material = STEEL_1006.with_(taylor_quinney=0.0, name="steel-1006-isothermal")
    for rate, target in ((1.0, 504.1e6), (1e4, 606.2e6)):
        size = 1.0 / rate          # 1 m at 1/s, 0.1 mm at 1e4/s
        mesh = box(1, 1, 1, size, size, size)
        model = _model(mesh, material)
        ns = mesh.node_sets
        model.symmetry_plane(ns["xmin"], 0)
        model.symmetry_plane(ns["ymin"], 1)
        model.symmetry_plane(ns["zmin"], 2)
        x0 = model.x0
        model.set_velocity(np.arange(8), np.stack([-0.5 * rate * x0[:, 0], -0.5 * rate * x0[:, 1],
                                                   rate * x0[:, 2]], axis=1))
        model.constrain(ns["zmax"], Z_DOF, (0.0, 0.0, rate * size))
        sim = Simulation(model)
        history = []

        def record(s: Simulation):
            history.append((model.plastic_strain[0], model.von_mises()[0]))

        sim.advance(0.25 / rate, chunk_steps=5, on_chunk=record)
        ep, seq = np.array(history).T
        measured = float(np.interp(0.2, ep, seq))
        r = _relative_check(f"johnson-cook-1006", measured, target, 0.005, "Pa",
                            detail=f"flow stress at eps_p = 0.2, strain rate {rate:g}/s")
        r.name = f"johnson-cook-1006@{rate:g}/s"
        results.append(r)
    return results


# ------------------------------------------------------------------------------------------
def energy_conservation() -> list[VerifyResult]:
    """An elastic steel column vibrating freely in its first longitudinal mode (free ends, roller
    sides), bulk viscosity off: |energy balance error| < 1e-3 over 1e4 cycles (solver_anchors
    §5.5). The mode is resolved by the mesh, so hourglass control has little to damp; its energy,
    counted in the balance, is reported against the internal energy (must stay under 10 %)."""
    n, h = 40, 1e-3
    mesh = box(3, 3, n, 3 * h, 3 * h, n * h, perturb=0.1, seed=11)
    model = _model(mesh, STEEL_ELASTIC)
    model.q_quadratic = 0.0
    model.q_linear = 0.0
    ns = mesh.node_sets
    model.symmetry_plane(np.concatenate([ns["xmin"], ns["xmax"]]), 0)
    model.symmetry_plane(np.concatenate([ns["ymin"], ns["ymax"]]), 1)
    z = model.x0[:, 2]
    model.set_velocity(np.arange(model.n_nodes), np.stack([0 * z, 0 * z, 2.0 * np.cos(np.pi * z / (n * h))], axis=1))
    sim = Simulation(model, max_energy_error=None)
    sim.start()
    worst = 0.0
    peak_internal = 0.0
    for _ in range(50):
        sim._cycles(200, math.inf)
        a = sim.audit()
        worst = max(worst, abs(a.balance_error))
        peak_internal = max(peak_internal, a.internal)
    ratio = a.hourglass / peak_internal
    return [_below("energy-conservation", worst, 1e-3, "|balance error|",
                   detail=f"{sim.steps} cycles; hourglass/peak internal energy {ratio:.1e}",
                   cycles=sim.steps, hourglass_ratio=ratio),
            _below("energy-conservation-hourglass", ratio, 0.10, "hourglass / peak internal energy",
                   detail="perturbed 3x3x40 mesh, first longitudinal mode")]


# ------------------------------------------------------------------------------------------
def taylor_bar(n_radial: int = 8, n_axial: int = 72) -> list[VerifyResult]:
    """Taylor bar of the DynELA v4 code-to-code benchmark (physics_reference §5b, [V]):
    42CrMo4 JC, L0 32.4 mm, R0 3.2 mm, 287 m/s onto a rigid frictionless wall, 80 us.
    DynELA/Abaqus 3-D: final length 26.52-26.55 mm, impact-face diameter 11.18-11.22 mm
    (axisymmetric 26.52-26.56 and 11.15-11.16). Quarter model with symmetry planes."""
    L0, R0, v0 = 32.4e-3, 3.2e-3, 287.0
    mesh = cylinder(R0, L0, n_radial, n_axial, symmetry="quarter", region="bar")
    model = _model(mesh, STEEL_42CRMO4)
    model.symmetry_plane(mesh.node_sets["sym_x"], 0)
    model.symmetry_plane(mesh.node_sets["sym_y"], 1)
    model.set_velocity(np.arange(model.n_nodes), (0.0, 0.0, -v0))
    model.wall_z = 0.0
    sim = Simulation(model)
    sim.advance(80e-6)
    a = sim.audit()
    # the bar rebounds slightly at the end: measure on the nodes of the original impact face
    face = model.x[model.x0[:, 2] <= 1e-12]
    length = model.x[:, 2].max() - face[:, 2].min()
    diameter = 2.0 * np.sqrt(face[:, 0] ** 2 + face[:, 1] ** 2).max()
    hg_ratio = a.hourglass / max(a.internal, 1e-300)
    detail = (f"quarter model, {model.n_elements} elements, {sim.steps} steps; eps_p max "
              f"{model.plastic_strain.max():.2f} (ref 1.84), T max {model.temperature.max() - 273.15:.0f} C (ref 597)")
    return [
        _relative_check("taylor-bar-length", length * 1e3, 26.54, 0.015, "mm", detail=detail),
        _relative_check("taylor-bar-foot-diameter", diameter * 1e3, 11.185, 0.03, "mm", detail=detail),
        _below("taylor-bar-hourglass", hg_ratio, 0.10, "hourglass / internal energy", detail=detail),
        _below("taylor-bar-energy", abs(a.balance_error), 0.02, "|balance error|", detail=detail),
    ]


CASES: dict[str, Callable[[], list[VerifyResult]]] = {
    "patch-test": patch_test,
    "hourglass-linear-field": hourglass_linear_field,
    "rigid-rotation": rigid_rotation,
    "bar-wave-steel": bar_wave_steel,
    "hugoniot-gelatin": hugoniot_gelatin,
    "johnson-cook-1006": johnson_cook_1006,
    "energy-conservation": energy_conservation,
    "taylor-bar": taylor_bar,
}


def _validation_cases():
    from solver.verify.validation import VALIDATION_CASES
    return VALIDATION_CASES


CASES.update(_validation_cases())
# long validation cases against gelatin shots (solver/verify/validation.py), run with --slow
SLOW_CASES: set[str] = set(_validation_cases())


def run_case(name: str) -> list[VerifyResult]:
    if name not in CASES:
        raise KeyError(f"unknown verification case '{name}'; known: {', '.join(CASES)}")
    start = time.perf_counter()
    results = CASES[name]()
    wall = time.perf_counter() - start
    for r in results:
        r.wall_s = wall
        r.quantity, r.name = r.name, name
    return results
