"""Cost model: predicted element count, steps and wall time of a scene at each accuracy preset,
before anything runs (pure Python: the API calls it without importing numba).

wall time = elements x steps x (ns per element-cycle), plus the contact pass per step and the
case's set-up and output; with time subcycling the gel's elements count by the share of them updated
per step (subcycled_update_share) times what a subcycled update costs more (SUBCYCLED_UPDATE_COST);
the costs are the ones measured on this machine by `woundsim bench calibrate` (solver/calibrate.py:
real short cases, stored in a calibration file that `cost_model()` reads); the defaults below,
measured on the project's 2-core machine of 2026-12-12, stand in until then.

Simulated time, when the scene does not give one, comes from a Poncelet penetration model
m dv/dt = -(1/2 rho Cd A v^2 + A R) (physics_reference §5a/§5c) with constants that
reproduce the FBI BB calibration: the projectile is followed until it stops, or exits the block
and flies one more length of its own. Note: integrating m v dv/dx gives
x_max = (m / (rho Cd A)) ln(1 + rho Cd v0^2 / (2R)); physics_reference §5a writes 2m in front,
which doubles the depth, so its R values (5-7 MPa) are too high: with Cd = 0.4 the BB standard
(4.5 mm, 0.375 g, 179.8 m/s -> 85 mm) needs R = 1.95 MPa [D].
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from solver.cycle_step import cheapest_step_fraction
from solver.effects import expects_tumble, plan_effects
from solver.mesh.block import PROTECTED_DIAMETERS, PROTECTED_RADII, estimate_block_counts, estimate_cell_heights
from solver.presets import PRESETS, AccuracyPreset, accuracy_cautions
from solver.scene import Scene

# measured on the 2-core project machine (see README "Speed"), gelatin block, full cycle
DEFAULT_COST = {"ns_per_element_cycle_1_thread": 260.0, "ns_per_element_cycle_2_threads": 150.0,
                "contact_ns_per_step": 2.0e5,      # contact pass and loop overhead per cycle (small cases)
                "fixed_s": 6.0,                    # mesh, plots and files of one case (preview BB: 5-8 s)
                "fixed_ns_per_element": 0.0,       # the part of that which grows with the mesh (calibrated)
                "source": "woundsim bench kernel, 100k elements, and preview BB runs, 2026-12-12"}
PONCELET_CD, PONCELET_R = 0.4, 1.95e6     # [D] fitted to the FBI BB standard (see the docstring)
# a bullet (not a sphere) yaws after its neck (7N6: 8-11 cm, Korać 2001) and then presents its
# side: from NECK_DEPTH on, the drag area is d·L (side-on: an upper bound), which keeps the end
# time past the exit of a tumbling bullet (the run itself stops at exit or rest; with d·L/2 the
# 7N6 standard run of 2026-12-16 was cut at 0.86 ms just as it reached the back face)
NECK_DEPTH = 0.10
GEL_DENSITY, GEL_C0, GEL_S = 1030.0, 1520.0, 2.0
STEEL_WAVE_SPEED = 5900.0                 # dilatational wave speed of steel, sqrt((K + 4G/3)/rho)


def gel_mesh_parameters(scene: Scene, preset: AccuracyPreset) -> dict:
    """graded_block arguments of the scene's gelatin block at a preset (SI)."""
    d = scene.projectile_info().diameter
    fine_radius = preset.fine_radius_diameters * d
    # far-field coarsening spares the stressed zone's edge (solver/mesh/block.py PROTECTED_DIAMETERS)
    return dict(length=scene.block.length_mm * 1e-3, width=scene.block.width_mm * 1e-3,
                height=scene.block.height_mm * 1e-3, fine_size=d / preset.elements_per_diameter,
                fine_radius=fine_radius, growth=preset.transverse_growth,
                max_size=preset.max_element_size, depth_growth=preset.depth_growth,
                protected_radius=max(PROTECTED_RADII * fine_radius, PROTECTED_DIAMETERS * d))


def estimate_elements(scene: Scene, preset_name: str, symmetry: str,
                      far_field_coarsening: bool = False) -> tuple[int, int, float]:
    """(gel elements, gel nodes, finest size [m]) without building the mesh."""
    return estimate_block_counts(**gel_mesh_parameters(scene, PRESETS[preset_name]), symmetry=symmetry,
                                 far_field_coarsening=far_field_coarsening)


def cost_model_path() -> Path:
    """Where `woundsim bench calibrate` stores this machine's cost model: WOUNDSIM_COST_MODEL, else
    ~/.cache/woundsim/cost_model.json."""
    return Path(os.environ.get("WOUNDSIM_COST_MODEL") or Path.home() / ".cache" / "woundsim" / "cost_model.json")


def cost_model() -> dict:
    """The calibrated cost model of this machine, or the defaults (`calibrated` says which)."""
    try:
        stored = json.loads(cost_model_path().read_text())
    except (OSError, ValueError):
        return {**DEFAULT_COST, "calibrated": False}
    return {**DEFAULT_COST, **{k: v for k, v in stored.items() if k != "measured"}, "calibrated": True}


PONCELET_DT = 1e-7      # [s] integration step of the Poncelet path


def poncelet_history(scene: Scene) -> tuple[list[float], float, float]:
    """(speed at every PONCELET_DT [m/s], depth reached [m], exit speed [m/s] or 0)."""
    info = scene.projectile_info()
    area = math.pi * info.diameter ** 2 / 4.0
    m = info.mass
    v = scene.impact_velocity_m_s
    length = scene.block.length_mm * 1e-3
    x = t = 0.0
    side_area = info.diameter * info.length
    speeds = [v]
    while v > 1.0 and x < length + info.length and t < 10e-3:
        drag_area = side_area if info.kind != "sphere" and x > NECK_DEPTH else area
        a = (0.5 * GEL_DENSITY * PONCELET_CD * drag_area * v * v + area * PONCELET_R) / m
        v -= a * PONCELET_DT
        x += v * PONCELET_DT
        t += PONCELET_DT
        speeds.append(v)
    exit_speed = max(v, 0.0) if x >= length else 0.0
    return speeds, x, exit_speed


def poncelet_path(scene: Scene) -> tuple[float, float, float]:
    """(time to stop or exit [s], depth reached [m], exit speed [m/s] or 0)."""
    speeds, depth, exit_speed = poncelet_history(scene)
    return (len(speeds) - 1) * PONCELET_DT, depth, exit_speed


# A projectile still moving inside the block when the estimated end time is up has not stopped:
# its depth would be a lower bound reported as a depth. solver/run.py then goes on, by this fraction
# of the estimate at a time, until it stops or leaves (or, rebounding in the elastic gel, is below the
# stop speed when a stretch ends), up to END_TIME_CAP x the estimate and the scene's 10 ms limit, so a
# case costs at most about that many times its prediction; where the cap ends it, the result says so
# (headline speed_at_end_m_s, timings stop_reason). A scene with end_time_ms runs exactly that long.
END_TIME_EXTENSION = 0.25
END_TIME_CAP = 2.0
MAX_END_TIME = 10e-3       # [s] as Scene.end_time_ms


def end_time_cap(scene: Scene, t_end: float) -> float:
    """The latest a run of `scene` with end time `t_end` [s] may go on to (see END_TIME_CAP)."""
    return t_end if scene.end_time_ms is not None else min(MAX_END_TIME, END_TIME_CAP * t_end)


def end_time(scene: Scene, path: tuple[float, float, float] | None = None) -> float:
    """Simulated time [s]: the scene's, or the Poncelet estimate with a 30 % margin (exits: plus
    the time to fly one projectile length beyond the block); path: poncelet_path(scene) if known.
    An exited run itself ends sooner (solver/case_recorder.py EXIT_FLIGHT_TIME); the estimate keeps the
    whole length because it also sets the cap on a run that has not stopped (END_TIME_CAP): with
    min(one length, 50 us) the cap of the full hard cases 7n6_1500, side_on_90 and spin_yaw_5, which run
    into it, fell by 9-12 % (session 23: the 7N6 at 1500 m/s then ended at 1.656 ms, still moving at
    15.5 m/s, where it had ended at 1.82 ms below 5 m/s)."""
    if scene.end_time_ms is not None:
        return scene.end_time_ms * 1e-3
    t, _, exit_speed = path if path is not None else poncelet_path(scene)
    extra = scene.projectile_info().length / exit_speed if exit_speed > 0 else 0.0
    return min(MAX_END_TIME, 1.3 * t + extra)


# Contact limit: the projectile moves at most this fraction of the gel faces near it per step
# (solver.builder.ContactSet.step_fraction; repeated here so the API need not import numba).
CONTACT_STEP_FRACTION = 0.2


def channel_thinning(scene: Scene) -> float:
    """Size of the gel cells that set the time step, over their undeformed size.

    Before a cell lining the wound channel erodes at the gel's failure strain eps_f it has been
    stretched around the projectile like a cavity wall (equibiaxially: eps_eq = 2 ln(stretch)),
    which thins it to exp(-eps_f) of its size; L = volume / largest face follows the thickness.
    Measured on the BB standard run (0.6 mm cells, 2026-12-16): the cells setting dt in the first
    60 us were 1.9 x 1.9 x 1.06 mm and dt 128-144 ns, against 355 ns for the undeformed cells;
    exp(-0.9) x 355 ns = 144 ns."""
    from solver.reference.materials import GELATIN_PRESETS
    eps_f = GELATIN_PRESETS[scene.gelatin].erosion_plastic_strain
    return math.exp(-eps_f) if eps_f is not None else 1.0


def stable_time_step(scene: Scene, preset_name: str, rigid: bool, finest: float, speed: float | None = None) -> float:
    """Time step [s] while the projectile moves at `speed` (default: the impact velocity);
    finest: the smallest gel cell of the mesh [m] (estimate_elements).

    The cells the projectile thins are those along the shot line, the preset's fine size; the
    smallest cell of the mesh is often a leftover elsewhere (the last z cells at the back of the
    block: 0.375 mm at the BB's standard against its 0.5625 mm core, 1.335 against 1.87 mm at the
    7N6's preview), which the projectile never thins and which limits the step only at its own size."""
    preset = PRESETS[preset_name]
    info = scene.projectile_info()
    v = scene.impact_velocity_m_s if speed is None else speed
    channel = gel_mesh_parameters(scene, preset)["fine_size"]
    cell = min(channel * channel_thinning(scene), finest)
    shock_speed = GEL_C0 + GEL_S * 0.5 * v               # compressed gel near the nose
    dt = preset.time_step_safety * cell / shock_speed
    if v > 0.0:
        # the solver's contact limit is on the undeformed fine size (ContactSet.min_target_size,
        # solver/contact/step.py), not on the thinned cells: with the thinned size the model put the
        # 7N6 preview's first 0.3 ms at 166 ns steps, where the run took 270-350 ns (gel-limited,
        # contact limit 520 ns; session 6)
        dt = min(dt, CONTACT_STEP_FRACTION * channel / v)
    if not rigid:
        size = info.diameter / (2.0 * preset.projectile_elements_per_radius) * 0.3   # thin jacket and nose
        dt = min(dt, preset.time_step_safety * size / STEEL_WAVE_SPEED)
    return dt


def predicted_steps(scene: Scene, preset_name: str, rigid: bool, finest: float, t_end: float,
                    speeds: list[float], subcycled: tuple[str, bool] | None = None) -> int:
    """Steps to t_end: the time step follows the projectile's speed along the Poncelet path
    (speeds, one per PONCELET_DT: contact-limited while fast, gel-limited as it slows), and stays
    at its at-rest value once the path ends (stopped, or one length beyond the block). subcycled:
    (model extent, far-field coarsening) of a subcycled run, whose steps are the fraction of the
    stable ones that costs least (subcycled_update_share)."""
    dts, steps, depths = _step_samples(scene, preset_name, rigid, finest, t_end, speeds)
    if subcycled is not None:
        return int(math.ceil(subcycled_update_share(scene, preset_name, *subcycled, dts, steps, depths)[1]))
    return int(math.ceil(steps.sum()))


def _step_samples(scene: Scene, preset_name: str, rigid: bool, finest: float, t_end: float,
                  speeds: list[float], n_samples: int = 2000) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(time step, steps, projectile depth [m]) in each of n_samples equal intervals of [0, t_end]."""
    sample = t_end / n_samples
    depth = np.concatenate([[0.0], np.cumsum(np.asarray(speeds[1:]) * PONCELET_DT)])
    dts, depths = np.empty(n_samples), np.empty(n_samples)
    for k in range(n_samples):
        i = int((k + 0.5) * sample / PONCELET_DT)
        v = speeds[i] if i < len(speeds) else 0.0
        dts[k] = stable_time_step(scene, preset_name, rigid, finest, v)
        depths[k] = depth[min(i, len(depth) - 1)]
    return dts, sample / dts, depths


# A subcycled element update costs more than a plain one: the level checks and the phases that update
# only the few level-0 cells near the bullet (one thread holds most of them), the level assignment every
# cycle and the snapshots (solver/kernels/subcycle.py). Measured on the 7N6 preview (session 13, same VM):
# 154.4 ns per element-step subcycled (update share 0.502) against 207.2 plain, 1.49x per update; after
# the per-level position snapshots 198.2 against 276.4 (share 0.503), 1.43x (both pairs on a noisy VM).
SUBCYCLED_UPDATE_COST = 1.45

# Time subcycling's level rule (solver/kernels/subcycle.py MAX_LEVEL, LEVEL_MARGIN, ZONE_RADII;
# repeated here so the API need not import numba; tests/unit/test_estimate.py holds them equal)
SUBCYCLE_MAX_LEVEL, SUBCYCLE_LEVEL_MARGIN, SUBCYCLE_ZONE_RADII = 2, 1.25, 6.0


def subcycled_update_share(scene: Scene, preset_name: str, symmetry: str, far_field_coarsening: bool,
                           dts: np.ndarray, steps: np.ndarray, depths: np.ndarray) -> tuple[float, float]:
    """(element updates with time subcycling over those without, steps) along the step samples of
    _step_samples. A gel cell of time-step length h (undeformed: stable step h / c0) takes the
    largest level k <= SUBCYCLE_MAX_LEVEL with h / c0 >= margin 2^k s dt / safety (the rule of
    solver/kernels/subcycle.py assign_levels, dt / safety standing for the smallest cell step, s the
    fraction of the stable step that costs least, solver/cycle_step.py: the sample then takes 1 / s
    times its steps) and is updated every 2^k steps, except the cells within SUBCYCLE_ZONE_RADII
    projectile radii of the projectile's box (taken on the shot line, nose at the sample's depth),
    updated every step."""
    preset = PRESETS[preset_name]
    info = scene.projectile_info()
    heights, counts, reach = estimate_cell_heights(**gel_mesh_parameters(scene, preset), symmetry=symmetry,
                                                   far_field_coarsening=far_field_coarsening)
    radius = info.diameter / 2
    zone = SUBCYCLE_ZONE_RADII * radius
    # cells of one height and zone membership behave alike: sum their counts (a few dozen groups)
    keys, groups = np.unique(np.stack([np.round(heights, 12), reach <= radius + zone]), axis=1, return_inverse=True)
    heights, in_zone_columns = keys[0], keys[1] > 0
    counts = np.bincount(groups.ravel(), weights=counts)
    length = scene.block.length_mm * 1e-3
    total = counts.sum()
    updates = 0.0
    subcycled_steps = 0.0
    fractions = {}
    for dt, n_steps, nose in zip(dts, steps, depths):
        ratio = preset.time_step_safety * heights / GEL_C0 / (SUBCYCLE_LEVEL_MARGIN * dt)
        # (one choice per 0.1 % of step keeps the estimate instant: 0.27 against 0.45 s for the 7N6 scene's
        # four presets, its preview's predicted update share 0.492 against 0.491)
        key = round(math.log(dt) * 1000.0)
        if key not in fractions:
            fractions[key] = cheapest_step_fraction(ratio, counts, total, total, SUBCYCLE_MAX_LEVEL)
        fraction = fractions[key]
        level = np.clip(np.floor(np.log2(np.maximum(ratio / fraction, 1e-300)) + 1e-9), 0, SUBCYCLE_MAX_LEVEL)
        share = counts / 2.0 ** level
        # the zone's z range over the block, as a fraction of its length
        z_lo, z_hi = max(0.0, nose - info.length - zone), min(length, nose + zone)
        z_fraction = max(0.0, z_hi - z_lo) / length
        share = share + in_zone_columns * counts * z_fraction * (1.0 - 1.0 / 2.0 ** level)
        updates += n_steps / fraction * share.sum() / total
        subcycled_steps += n_steps / fraction
    return (float(updates / subcycled_steps), float(subcycled_steps)) if subcycled_steps > 0 else (1.0, 0.0)


def estimate_scene(scene: Scene, threads: int = 1) -> dict:
    """Predicted cost of the scene at every preset (the chosen one marked)."""
    effects = plan_effects(scene)
    cost = cost_model()
    ns = cost["ns_per_element_cycle_2_threads" if threads >= 2 else "ns_per_element_cycle_1_thread"]
    per_step_ns = cost.get("contact_ns_per_step_2_threads", cost["contact_ns_per_step"]) if threads >= 2 \
        else cost["contact_ns_per_step"]
    speeds, depth, exit_speed = poncelet_history(scene)      # integrated once for all presets
    t_end = end_time(scene, ((len(speeds) - 1) * PONCELET_DT, depth, exit_speed))
    t_cap = end_time_cap(scene, t_end)
    info = scene.projectile_info()
    fraction = {"full": 1.0, "half": 0.5, "quarter": 0.25}[effects.model_extent]
    may_tumble = expects_tumble(scene)
    presets = {}
    for name, preset in PRESETS.items():
        elements, nodes, finest = estimate_elements(scene, name, effects.model_extent, effects.far_field_coarsening)
        n_radius = preset.projectile_elements_per_radius
        projectile = int(fraction * 12 * n_radius ** 2 * max(1.0, info.length / info.diameter) * 2 * n_radius)
        dt = stable_time_step(scene, name, effects.rigid_projectile, finest)
        dts, step_samples, depths = _step_samples(scene, name, effects.rigid_projectile, finest, t_end, speeds)
        steps = int(math.ceil(step_samples.sum()))
        update_share = 1.0
        if effects.time_subcycling:
            update_share, subcycled_steps = subcycled_update_share(scene, name, effects.model_extent,
                                                                   effects.far_field_coarsening, dts, step_samples,
                                                                   depths)
            steps = int(math.ceil(subcycled_steps))
        # the most the run may take: went on to the end-time cap, slowly (at the rest time step)
        steps_cap = steps + (int(math.ceil((t_cap - t_end) / stable_time_step(
            scene, name, effects.rigid_projectile, finest, 0.0))) if t_cap > t_end else 0)
        deformable = 0 if effects.rigid_projectile else projectile
        fixed = cost["fixed_s"] + cost["fixed_ns_per_element"] * (elements + projectile) * 1e-9
        # the projectile's (metal) elements stay at level 0 (solver/kernels/subcycle.py)
        gel_updates = elements * update_share * (SUBCYCLED_UPDATE_COST if effects.time_subcycling else 1.0)
        per_step = ((gel_updates + deformable) * ns + per_step_ns) * 1e-9
        presets[name] = {"elements": int(elements + projectile), "gel_elements": int(elements),
                         "nodes": int(nodes), "steps": steps, "time_step_s": dt,
                         "element_size_mm": finest * 1e3, "element_update_share": update_share,
                         "predicted_wall_s": fixed + steps * per_step,
                         "predicted_wall_s_at_end_time_cap": fixed + steps_cap * per_step,
                         # what a result at this preset will not be trustworthy for (solver/presets.py)
                         "cautions": accuracy_cautions(name, may_tumble, before_the_run=True)}
    return {"presets": presets, "chosen": scene.preset, "end_time_ms": t_end * 1e3, "end_time_cap_ms": t_cap * 1e3,
            "effects": effects.as_list(), "threads": threads,
            "cost_model": {"ns_per_element_cycle": ns, **{k: v for k, v in cost.items()}},
            "poncelet_depth_mm": depth * 1e3, "poncelet_exit_velocity_m_s": exit_speed}
