"""The numerical hard cases of issue #8: scenes that stress the solver, each in a small variant
(default suite: short block, preview preset, tens of µs, no result files) and a full one (the
real scene until exit/stop or the stated end time; slow-marked).

`run_hard(case, variant, out_dir, threads)` runs a case through the real `solver.run.run_case`
and hands back, besides the summary, what run_case keeps to itself: the recorder's histories at
full resolution (including the time step), the Simulation and the Model. It does so by putting
a recording subclass of `CaseRecorder` in place for the duration of the call (nothing in
solver/ is changed). The graded-mesh case has no scene-level knob, so its gelatin mesh
parameters are overridden the same way (`solver.builder.gel_mesh_parameters`).
"""
from __future__ import annotations

import contextlib
import math
import time as wallclock
from dataclasses import dataclass, field
from pathlib import Path

import numba
import numpy as np

LEAN_OUTPUTS = {"vtkhdf": False, "vtp": False, "plots": False}

# issue #8 gates
MAX_BALANCE_ERROR = 0.02          # energy balance error
MAX_HOURGLASS_FRACTION = 0.10     # hourglass energy / internal work (see health())
MAX_PENETRATION_RATIO = 0.20      # projectile node depth inside live gel / local element size
MIN_DT_FRACTION = 0.01            # time step / initial time step


@dataclass(frozen=True)
class HardCase:
    name: str
    description: str
    small: dict                       # scene fields of the small variant
    full: dict                        # scene fields of the full variant
    mesh: dict = field(default_factory=dict)   # gel mesh parameter overrides, in fine-size units
    # what makes the case hard, checked so that a changed default cannot quietly defuse it:
    exit_flight_ms: tuple[float, float] | None = None   # (small, full): exits, then flies >= this long
    min_edge_aspect: float | None = None       # the gel mesh reaches this edge aspect ratio
    effects: dict = field(default_factory=dict)   # planner decisions the case relies on

    def scene_dict(self, variant: str) -> dict:
        d = dict(self.small if variant == "small" else self.full)
        d.setdefault("title", f"hard case {self.name} ({variant})")
        d.setdefault("outputs", LEAN_OUTPUTS)
        return d


_SMALL_BLOCK = {"length_mm": 40, "width_mm": 20, "height_mm": 20}
_FULL_BLOCK = {"length_mm": 300, "width_mm": 150, "height_mm": 150}

CASES: list[HardCase] = [
    HardCase("7n6_1500", "7N6 at 1500 m/s",
             small={"projectile": "7n6", "impact_velocity_m_s": 1500, "preset": "preview",
                    "block": _SMALL_BLOCK, "end_time_ms": 0.02},
             full={"projectile": "7n6", "impact_velocity_m_s": 1500, "preset": "preview", "block": _FULL_BLOCK}),
    HardCase("oblique_45", "7N6 at 918 m/s on a block face at 45° obliquity",
             small={"projectile": "7n6", "impact_velocity_m_s": 918, "obliquity_deg": 45, "preset": "preview",
                    "block": {"length_mm": 40, "width_mm": 40, "height_mm": 20}, "end_time_ms": 0.03},
             full={"projectile": "7n6", "impact_velocity_m_s": 918, "obliquity_deg": 45, "preset": "preview",
                   "block": _FULL_BLOCK}),
    HardCase("side_on_90", "7N6 at 918 m/s arriving side-on (90° yaw)",
             small={"projectile": "7n6", "impact_velocity_m_s": 918, "yaw_deg": 90, "preset": "preview",
                    "block": {"length_mm": 40, "width_mm": 40, "height_mm": 20}, "end_time_ms": 0.02},
             full={"projectile": "7n6", "impact_velocity_m_s": 918, "yaw_deg": 90, "preset": "preview",
                   "block": _FULL_BLOCK}),
    HardCase("spin_yaw_5", "spinning 7N6 at 918 m/s with 5° initial yaw (full 3D model)",
             small={"projectile": "7n6", "impact_velocity_m_s": 918, "yaw_deg": 5, "spin": True,
                    "preset": "preview", "block": _SMALL_BLOCK, "end_time_ms": 0.02},
             full={"projectile": "7n6", "impact_velocity_m_s": 918, "yaw_deg": 5, "spin": True,
                   "preset": "preview", "block": _FULL_BLOCK},
             effects={"spin": True, "model_extent": "full"}),
    HardCase("lead_sphere_1000", "deformable 10 mm lead sphere at 1000 m/s",
             small={"projectile": {"type": "sphere", "diameter_mm": 10, "material": "lead"},
                    "impact_velocity_m_s": 1000, "preset": "preview", "effects": {"rigid_projectile": False},
                    "block": {"length_mm": 40, "width_mm": 30, "height_mm": 30}, "end_time_ms": 0.02},
             full={"projectile": {"type": "sphere", "diameter_mm": 10, "material": "lead"},
                   "impact_velocity_m_s": 1000, "preset": "preview", "effects": {"rigid_projectile": False},
                   "block": _FULL_BLOCK},
             effects={"rigid_projectile": False}),
    HardCase("short_block_exit", "7N6 at 918 m/s through a block barely longer than itself, then free flight",
             # small: exits at ~55 µs (25 mm block + 25 mm bullet) and flies on for ~45 µs
             small={"projectile": "7n6", "impact_velocity_m_s": 918, "preset": "preview",
                    "block": {"length_mm": 25, "width_mm": 20, "height_mm": 20}, "end_time_ms": 0.1},
             # full: exits at ~0.1 ms and flies on for 1 ms
             full={"projectile": "7n6", "impact_velocity_m_s": 918, "preset": "preview",
                   "block": {"length_mm": 50, "width_mm": 150, "height_mm": 150}, "end_time_ms": 1.15},
             exit_flight_ms=(0.03, 1.0)),
    HardCase("graded_ar10", "7N6 at 918 m/s in a strongly graded block (aspect ratio 10 at the edges)",
             # fine zone of one diameter (3 preview cells), then each cell 1.8 x the previous, capped
             # at 10 fine sizes; z stays fine, so the side cells are ~10 x 10 x 1 fine sizes. The
             # widths are chosen so that the outermost cell is a capped one (no shared sliver):
             # small 3 + 4 growing cells per half side (44.6 mm), full one more capped cell
             small={"projectile": "7n6", "impact_velocity_m_s": 918, "preset": "preview",
                    "block": {"length_mm": 40, "width_mm": 89.2, "height_mm": 89.2}, "end_time_ms": 0.04},
             full={"projectile": "7n6", "impact_velocity_m_s": 918, "preset": "preview",
                   "block": {"length_mm": 300, "width_mm": 126.5, "height_mm": 126.5}},
             mesh={"fine_radius": 3.0, "growth": 1.8, "max_size": 10.0},
             min_edge_aspect=9.5),
    HardCase("long_2ms", "4.5 mm BB at 179.8 m/s for 2 ms (stops at ~85 mm, then the gel rings)",
             small={"projectile": "bb-4.5", "impact_velocity_m_s": 179.8, "preset": "preview",
                    "block": {"length_mm": 100, "width_mm": 20, "height_mm": 20}, "end_time_ms": 2.0},
             full={"projectile": "bb-4.5", "impact_velocity_m_s": 179.8, "preset": "preview",
                   "block": _FULL_BLOCK, "end_time_ms": 2.0}),
]
BY_NAME = {c.name: c for c in CASES}


@dataclass
class HardRun:
    case: HardCase
    variant: str
    threads: int
    summary: dict
    histories: dict            # recorder histories at full resolution (SI), name -> array
    sim: object                # solver.simulation.Simulation
    model: object              # solver.model.Model
    case_model: object         # solver.builder.CaseModel
    wall_s: float


@contextlib.contextmanager
def _capturing(case: HardCase):
    """Put a recording CaseRecorder (and, for graded cases, mesh overrides) in place."""
    import solver.builder as builder
    import solver.case_recorder as case_recorder
    captured: dict = {}
    base = case_recorder.CaseRecorder

    class RecordingRecorder(base):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            captured["recorder"] = self

        def finish(self, sim, *args, **kwargs):
            captured["sim"] = sim
            return super().finish(sim, *args, **kwargs)

    original_params = builder.gel_mesh_parameters

    def graded_params(scene, preset):
        p = dict(original_params(scene, preset))
        fine = p["fine_size"]
        for key, value in case.mesh.items():
            p[key] = value if key == "growth" else value * fine
        return p

    case_recorder.CaseRecorder = RecordingRecorder
    if case.mesh:
        builder.gel_mesh_parameters = graded_params
    try:
        yield captured
    finally:
        case_recorder.CaseRecorder = base
        builder.gel_mesh_parameters = original_params


def run_hard(case: HardCase, variant: str, out_dir: Path | str, threads: int = 1) -> HardRun:
    from solver.run import run_case
    from solver.scene import parse_scene
    scene = parse_scene(case.scene_dict(variant))
    started = wallclock.perf_counter()
    try:
        with _capturing(case) as captured:
            summary = run_case(scene, out_dir, threads=threads)
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    wall = wallclock.perf_counter() - started
    recorder = captured["recorder"]
    histories = {k: np.asarray(v, dtype=float) for k, v in recorder.h.items()}
    return HardRun(case, variant, threads, summary, histories, captured["sim"], recorder.case.model,
                   recorder.case, wall)


# ------------------------------------------------------------------------------- health figures
def _float_arrays(obj, prefix=""):
    """(name, float array) of every list/array of numbers in a nested summary."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _float_arrays(v, f"{prefix}.{k}" if prefix else str(k))
    elif isinstance(obj, (list, tuple)) and obj and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                       for v in obj):
        yield prefix, np.asarray(obj, dtype=float)
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            yield from _float_arrays(v, f"{prefix}[{i}]")
    elif isinstance(obj, float):
        yield prefix, np.asarray([obj])


def nonfinite_arrays(run: HardRun) -> list[str]:
    """Names of every array (summary, full histories, model state) holding a NaN or Inf."""
    bad = [name for name, a in _float_arrays(run.summary) if not np.isfinite(a).all()]
    bad += [f"history.{k}" for k, a in run.histories.items() if not np.isfinite(a).all()]
    m = run.model
    for name in ("x", "v", "dev_stress", "pressure", "energy", "plastic_strain", "hourglass_energy"):
        if not np.isfinite(getattr(m, name)).all():
            bad.append(f"model.{name}")
    return bad


def max_edge_aspect(model, elements) -> float:
    """Largest longest-over-shortest edge ratio of the given hexes (initial geometry)."""
    x = model.x0[model.conn[elements]]
    edges = [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4), (0, 4), (1, 5), (2, 6), (3, 7)]
    lengths = np.stack([np.linalg.norm(x[:, a] - x[:, b], axis=1) for a, b in edges], axis=1)
    return float((lengths.max(axis=1) / lengths.min(axis=1)).max())


def health(run: HardRun) -> dict:
    """The figures issue #8 gates on, from one run."""
    h = run.summary["headline"]
    dt = run.histories["time_step"]
    dt0 = run.sim.dt_initial
    return {
        "case": run.case.name, "variant": run.variant, "threads": run.threads,
        "steps": run.summary["timings"]["steps"], "elements": run.summary["timings"]["elements"],
        "wall_s": round(run.wall_s, 1), "loop_s": round(run.summary["timings"]["time_loop_s"], 1),
        "sim_time_ms": round(run.sim.time * 1e3, 4),
        "balance_error": h["max_energy_balance_error"],
        "contact_energy_created": h["contact_energy_created_fraction"],
        # the "hourglass energy under 10 % of internal energy" is gated against all internal
        # work done (live + eroded internal energy): the gel's internal energy lives mostly in the
        # channel elements that erode (headline hourglass_to_internal_work, case_recorder.py)
        "hourglass_to_internal_work": h["hourglass_to_internal_work"],
        "hourglass_to_internal_energy": h["hourglass_to_internal_energy"],
        "penetration_ratio": h["max_penetration_to_element_size"],
        "min_dt_fraction": float(dt.min() / dt0) if dt0 else math.nan,
        "exited": h["exited"], "exit_velocity_m_s": h["exit_velocity_m_s"],
        "stop_reason": run.summary["timings"]["stop_reason"],
        "nonfinite": nonfinite_arrays(run),
    }
