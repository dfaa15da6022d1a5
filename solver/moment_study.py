"""`woundsim study moment`: the gel's load on a rigid projectile held at a fixed yaw.

A free run mixes what turns a bullet (the overturning moment at a given yaw) with what the turn
then does to the load. Here the projectile is driven through the block at its impact velocity and
initial pose, which are put back after every cycle of the time loop, so that the gel's load on it
is sampled at one yaw angle and one speed: the mean overturning moment about the centre of mass,
the lateral force, the drag, and where along the body the load acts. Two meshes, or the two
contact normals (`projectile_normal`, solver/builder.ContactSet), then compare on the very
quantity that sets how fast the bullet turns (yaw acceleration = moment / transverse inertia).

What it found (README "What accuracy costs", session 30): with the 7N6 at 3 deg, `standard` (8 gel
cells per diameter) puts an overturning moment of -2.49 N m on the body (restoring; sampled sd 4.1)
and `fine` +1.18 N m; at `standard` nearly all of the lateral load is on the 1 mm meplat (-295 N
against -24 N at `fine`), where the coarse gel faces' tilt gives the projectile nodes' pairs a
tangential push. Pushed along the body's own normal instead, the meplat takes -124 N (a normal push
on a meplat tilted 3 deg: -0.052 x its axial load) and the moment is that of the ogive's few
contacts (-0.01 N m at `standard`, +1.03 at `fine`).

Sign conventions (whole body, whatever part the model holds): the yaw axis k = d x e, with d the
direction of flight and e the unit lateral direction the nose is tilted to; a positive moment
about k turns the nose further away from d (it grows the yaw, overturning); the lateral force is
positive towards e, the drag positive against d. The load's distribution along the body is
sampled on the last step of each cycle (the moment and forces are cycle means, from the change of
the body's momenta over the cycle).
"""
from __future__ import annotations

import math
import time as wallclock

import numpy as np

from solver.errors import CaseError
from solver.rigid.body import ANG, MASS, OMEGA, POS, ROT, VEL
from solver.scene import Scene

BIN_MM = 0.5                    # bins of the load's distribution along the body, from the nose
MIRRORS = {"full": 1, "half": 2, "quarter": 4}


def moment_study(scene: Scene, window_mm: tuple[float, float] = (20.0, 50.0), *,
                 projectile_normal: bool = False, threads: int | None = None) -> dict:
    """Drive the scene's rigid projectile at its impact velocity and initial pose until its nose is
    window_mm[1] deep, and return the load over the nose depths window_mm (whole-body values, SI
    with units in the names)."""
    lo_mm, hi_mm = window_mm
    if not 0.0 <= lo_mm < hi_mm:
        raise ValueError(f"the depth window must be 0 <= start < end mm (got {lo_mm}, {hi_mm})")
    if hi_mm >= scene.block.length_mm:
        raise ValueError(f"the depth window must end inside the block ({hi_mm} mm, block {scene.block.length_mm} mm)")
    if scene.obliquity_deg != 0.0:
        raise ValueError("the moment study drives the projectile along the block's axis: obliquity must be 0")
    import numba
    if threads:
        numba.set_num_threads(int(threads))
    from solver.builder import build_case
    from solver.simulation import Simulation

    started = wallclock.perf_counter()
    case = build_case(scene)
    if case.rigid is None:
        raise CaseError("the moment study needs a rigid projectile (the effects planner made this one deformable; "
                        "force it with effects.rigid_projectile = true)")
    case.contact.projectile_normal = projectile_normal
    model, rigid = case.model, case.rigid
    state, nodes = rigid.state, rigid.nodes
    mirrors = MIRRORS[case.symmetry]
    flight = np.array([0.0, 0.0, 1.0])
    axis = case.initial_axis / np.linalg.norm(case.initial_axis)
    lateral = axis - (axis @ flight) * flight
    if np.linalg.norm(lateral) < 1e-12:
        phi = math.radians(scene.yaw_plane_deg)          # no yaw: the yaw plane's direction
        lateral = np.array([math.cos(phi), math.sin(phi), 0.0])
    lateral /= np.linalg.norm(lateral)
    yaw_axis = np.cross(flight, lateral)
    velocity0 = state[VEL:VEL + 3].copy()
    rotation0 = state[ROT:ROT + 9].copy()
    mass = state[MASS]

    def hold():
        state[VEL:VEL + 3] = velocity0
        state[ANG:ANG + 3] = 0.0
        state[OMEGA:OMEGA + 3] = 0.0
        state[ROT:ROT + 9] = rotation0
        model.v[nodes] = velocity0

    sim = Simulation(model, contact=case.contact, rigid=rigid, max_energy_error=None,
                     subcycling=case.effects.time_subcycling)
    sim.start()
    hold()
    offsets = (model.x[nodes] - state[POS:POS + 3]) @ axis       # along the body from its centre of mass
    nose = float(offsets.max())
    bins = (np.floor((nose - offsets) / (BIN_MM * 1e-3))).astype(np.int64)
    n_bins = int(bins.max()) + 1
    lateral_by_bin = np.zeros(n_bins)
    axial_by_bin = np.zeros(n_bins)
    samples = []
    t_cap = 1.5 * hi_mm * 1e-3 / float(np.linalg.norm(velocity0))
    nose_depth = float((model.x[nodes] @ flight).max())
    while nose_depth < hi_mm * 1e-3:
        if sim.time > t_cap:
            raise CaseError(f"the projectile did not reach {hi_mm} mm within {t_cap * 1e3:.3f} ms")
        momentum = state[VEL:VEL + 3].copy()
        angular = state[ANG:ANG + 3].copy()
        t_before = sim.time
        sim.advance(math.inf, max_steps=1)       # one cycle (several steps when subcycled)
        dt = sim.time - t_before
        nose_depth = float((model.x[nodes] @ flight).max())
        if lo_mm * 1e-3 <= nose_depth <= hi_mm * 1e-3:
            force = (state[VEL:VEL + 3] - momentum) * mass / dt
            moment = (state[ANG:ANG + 3] - angular) / dt
            samples.append((moment @ yaw_axis, force @ lateral, -(force @ flight)))
            f = model.external_force[nodes]
            np.add.at(lateral_by_bin, bins, f @ lateral)
            np.add.at(axial_by_bin, bins, -(f @ flight))
        hold()
    if not samples:
        raise CaseError("no cycle ended with the nose inside the depth window (the window is too short)")
    s = np.array(samples) * mirrors
    n = len(s)
    mean = s.mean(axis=0)
    stderr = s.std(axis=0, ddof=1) / math.sqrt(n) if n > 1 else np.full(3, math.inf)
    loaded = np.flatnonzero((np.abs(lateral_by_bin) + np.abs(axial_by_bin)) > 0.0)
    return {
        "projectile": scene.projectile_info().name, "yaw_deg": scene.yaw_deg, "speed_m_s": float(np.linalg.norm(velocity0)),
        "preset": scene.preset, "model_extent": case.symmetry, "projectile_normal": projectile_normal,
        "elements": int(model.n_elements), "steps": int(sim.steps), "samples": n, "window_mm": [lo_mm, hi_mm],
        "overturning_moment_N_m": float(mean[0]), "overturning_moment_stderr_N_m": float(stderr[0]),
        "overturning_moment_sd_N_m": float(s[:, 0].std()),
        "lateral_force_N": float(mean[1]), "lateral_force_stderr_N": float(stderr[1]),
        "drag_N": float(mean[2]), "drag_stderr_N": float(stderr[2]),
        # mean nodal load per bin over the sampled steps, whole body
        "load_by_distance_from_nose": [
            {"from_mm": float(b * BIN_MM), "lateral_N": float(lateral_by_bin[b] * mirrors / n),
             "axial_N": float(axial_by_bin[b] * mirrors / n)} for b in loaded],
        "wall_s": wallclock.perf_counter() - started,
    }


def format_result(result: dict) -> str:
    """The study's figures as a short text table."""
    lines = [f"{result['projectile']} held at {result['yaw_deg']:g} deg yaw and {result['speed_m_s']:.0f} m/s, "
             f"preset {result['preset']} ({result['elements']} elements, {result['model_extent']} model), contact "
             f"normal: {'projectile' if result['projectile_normal'] else 'gel face'}; nose at "
             f"{result['window_mm'][0]:g}-{result['window_mm'][1]:g} mm, {result['samples']} cycles",
             f"  overturning moment {result['overturning_moment_N_m']:+.3f} +- "
             f"{result['overturning_moment_stderr_N_m']:.3f} N m (sd {result['overturning_moment_sd_N_m']:.3f})",
             f"  lateral force      {result['lateral_force_N']:+.1f} +- {result['lateral_force_stderr_N']:.1f} N",
             f"  drag               {result['drag_N']:+.1f} +- {result['drag_stderr_N']:.1f} N",
             "  load along the body (from the nose, mm: lateral / axial N):"]
    for row in result["load_by_distance_from_nose"]:
        if abs(row["lateral_N"]) + abs(row["axial_N"]) >= 0.5:
            lines.append(f"    {row['from_mm']:5.1f}  {row['lateral_N']:+8.1f} / {row['axial_N']:+8.1f}")
    return "\n".join(lines)
