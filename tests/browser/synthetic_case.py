"""A stand-in for `solver.run.run_case` (same signature) that writes *realistic* browser results.

The physics is a few lines of analytic drag, not finite elements, but every file is written by the
solver's own writers: `solver.output.vtp.BrowserExporter` (surface/section .vtp + manifest.json of a
graded half-model gelatin block with an eroded channel, a tumbling bullet and a von Mises field) and
`solver.plots` (PNG + SVG). So the browser tests exercise the result page on the formats the real solver
will produce, through the real API and a real worker, before the solver's time loop exists.

Also an estimator with the `solver.estimate.estimate_scene` contract, for the same reason.

How long it takes: $WOUNDSIM_SYNTHETIC_CHUNKS chunks of $WOUNDSIM_SYNTHETIC_CHUNK_S seconds (default 10 × 0.05 s)
plus a few seconds of plotting. A scene `title` like "dt=0.3 chunks=20" overrides that for one case, and
"fail=case" makes it fail as a case error (as tests/service/service_executor.py does).
"""
from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path

import numpy as np

PRESET_SIZE_MM = {"preview": 1.9, "standard": 1.12, "fine": 0.7, "reference": 0.47}
PRESET_SNAPSHOTS = {"preview": 6, "standard": 11, "fine": 21, "reference": 21}


def estimate_scene(scene) -> dict:
    """Element counts ∝ block volume / h³ with the fine zone near the shot line (contract of solver.estimate)."""
    from solver.effects import expects_tumble
    from solver.presets import accuracy_cautions
    b = scene.block
    info = scene.projectile_info()
    effects = plan_effects(scene)
    extent = next(e["value"] for e in effects if e["name"] == "model_extent")
    share = {"full": 1.0, "half": 0.5, "quarter": 0.25}[extent]
    presets = {}
    for name, h in PRESET_SIZE_MM.items():
        fine = b.length_mm * (6 * info.diameter * 1e3) ** 2 / h ** 3
        coarse = b.length_mm * b.width_mm * b.height_mm / (5 * h) ** 3
        elements = int(share * (fine + coarse))
        steps = int(b.length_mm / (0.5 * h) * 12)
        presets[name] = {"elements": elements, "nodes": int(elements * 1.08), "steps": steps,
                         "predicted_wall_s": round(elements * steps * 1.6e-8 + 4.0, 1), "element_size_mm": h,
                         "cautions": accuracy_cautions(name, expects_tumble(scene),
                                                       before_the_run=True)}
    return {"presets": presets, "chosen": scene.preset, "effects": effects,
            "cost_model": {"per_element_cycle_s": 1.6e-8, "source": "browser-test stand-in"}}


def plan_effects(scene) -> list[dict]:
    info = scene.projectile_info()
    forced = dict(scene.effects)
    fast = scene.impact_velocity_m_s > 600
    expanding = "polymer-tip" in info.materials
    plan = [
        ("model_extent", "half" if scene.yaw_deg == 0 or scene.yaw_plane_deg in (0.0, 180.0) else "full",
         "the shot and the yaw lie in the x–z plane, so the y = 0 plane is a mirror plane"),
        # as solver/effects.py decides for the library bullets: a steel-core bullet below ~1000 m/s is rigid
        ("rigid_projectile", not expanding and (info.kind == "sphere" or scene.impact_velocity_m_s < 1000),
         "a steel sphere does not deform at this speed" if info.kind == "sphere"
         else "the nose pressure stays below 20 % of the jacket's yield: the projectile does not deform"
         if not expanding and scene.impact_velocity_m_s < 1000
         else "the bullet's jacket and core deform; they are modelled as deformable"),
        ("shock_eos", fast, "above 600 m/s the gelatin is compressed enough for its shock equation of state to matter"
         if fast else "below 600 m/s a linear equation of state is enough"),
        ("thermal_softening", fast and not expanding, "fast steel-core bullet: heating of the jacket is included"
         if fast and not expanding else "heating is negligible for this case"),
        ("strain_rate", True, "gelatin strength depends on the strain rate"),
        ("friction", scene.friction_coefficient > 0, "friction coefficient is set" if scene.friction_coefficient > 0
         else "no friction coefficient given"),
        ("spin", bool(scene.spin and info.twist), "spin from the barrel twist" if scene.spin and info.twist
         else "no spin (sphere, or switched off)"),
    ]
    out = []
    for name, value, reason in plan:
        if name in forced:
            out.append({"name": name, "value": forced[name], "on": forced[name] not in (False, "off"),
                        "forced": True, "reason": "set by the user"})
        else:
            out.append({"name": name, "value": value, "on": value not in (False, "off"), "forced": False,
                        "reason": reason})
    return out


def _graded(lo: float, hi: float, n: int, centre: float = 0.0, strength: float = 2.2) -> np.ndarray:
    """n+1 coordinates from lo to hi, finer near `centre` (sinh grading)."""
    s = np.linspace(-1, 1, n + 1) if lo < centre < hi else np.linspace(0, 1, n + 1)
    g = np.sinh(strength * s) / np.sinh(strength)
    if lo < centre < hi:
        return np.where(g < 0, centre + g * (centre - lo), centre + g * (hi - centre))
    return lo + g * (hi - lo) if centre <= lo else hi - g[::-1] * (hi - lo)


def _hexes(xs, ys, zs):
    nx, ny, nz = len(xs) - 1, len(ys) - 1, len(zs) - 1
    x, y, z = np.meshgrid(xs, ys, zs, indexing="ij")
    nodes = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    i, j, k = (a.ravel() for a in np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"))

    def node(i, j, k):
        return (i * (ny + 1) + j) * (nz + 1) + k

    elements = np.stack([node(i, j, k), node(i + 1, j, k), node(i + 1, j + 1, k), node(i, j + 1, k),
                         node(i, j, k + 1), node(i + 1, j, k + 1), node(i + 1, j + 1, k + 1),
                         node(i, j + 1, k + 1)], axis=1).astype(np.int32)
    return nodes, elements


def _flight(scene, info, expanding: bool, end_s: float):
    """Drag-law trajectory: time, depth of the tip, speed, yaw [deg] (SI except yaw)."""
    L = scene.block.length_mm * 1e-3
    v0 = scene.impact_velocity_m_s
    c = 25.0 if expanding else 3.0
    dt = 1e-6
    t, z, v = [0.0], [0.0], [v0]
    while t[-1] < end_s and v[-1] > 3.0 and z[-1] < L + 0.01:
        zz = z[-1]
        drag = c * (1.0 + (1.6 if (not expanding and zz > 0.1) else 0.0))
        a = drag * v[-1] ** 2 + 1.2e5
        nv = max(0.0, v[-1] - a * dt)
        t.append(t[-1] + dt)
        z.append(zz + 0.5 * (v[-1] + nv) * dt)
        v.append(nv)
    t, z, v = map(np.asarray, (t, z, v))
    yaw0 = scene.yaw_deg
    if expanding:
        yaw = yaw0 + 8.0 * (1 - np.exp(-z / 0.03))
    else:
        yaw = yaw0 + 170.0 / (1 + np.exp(-(z - 0.12) / 0.012)) * (z > 0.0)
    return t, z, v, yaw


def run_case(scene, out_dir: Path, progress, should_cancel, threads: int) -> dict:
    from solver import plots
    from solver.presets import TUMBLE_YAW_DEG, accuracy_cautions
    from solver.errors import Cancelled, CaseError
    from solver.output.vtp import BrowserExporter

    opts = {"dt": os.environ.get("WOUNDSIM_SYNTHETIC_CHUNK_S", "0.05"),
            "chunks": os.environ.get("WOUNDSIM_SYNTHETIC_CHUNKS", "10"), "fail": ""}
    for part in scene.title.split():
        if "=" in part:
            k, v = part.split("=", 1)
            opts[k] = v
    chunk_s, chunks = float(opts["dt"]), int(opts["chunks"])
    out_dir = Path(out_dir)
    info = scene.projectile_info()
    expanding = "polymer-tip" in info.materials
    L = scene.block.length_mm * 1e-3
    W, H = scene.block.width_mm * 1e-3, scene.block.height_mm * 1e-3
    end_s = (scene.end_time_ms or 2.0) * 1e-3
    t, z, v, yaw = _flight(scene, info, expanding, end_s)
    exited = bool(z[-1] >= L)
    stop_i = int(np.argmax(z >= L)) if exited else len(t) - 1
    t_end = t[stop_i]

    # stressed zone: widest diameter anywhere and at mid-depth, over time
    d_cal = info.diameter
    scale = 16.0 if expanding else 9.0
    rate = 1 / 0.04e-3 if expanding else 1 / 0.18e-3
    zone_max = d_cal * (1 + scale * (1 - np.exp(-t * rate)))
    if not exited:
        zone_max *= 1.0
    mid_reached = np.interp(L / 2, z, t) if z[-1] > L / 2 else np.inf
    zone_mid = np.where(t > mid_reached, zone_max * 0.8 * (1 - np.exp(-(t - mid_reached) * rate * 2)), 0.0)
    mass = info.mass
    ke = 0.5 * mass * v ** 2

    for i in range(chunks):
        if should_cancel():
            raise Cancelled("cancelled on request")
        time.sleep(chunk_s)
        frac = (i + 1) / (chunks + 1)
        k = min(stop_i, int(frac * stop_i))
        progress({"fraction": frac, "sim_time_ms": t[k] * 1e3, "steps": 120 * (i + 1),
                  "eta_s": chunk_s * (chunks - i), "depth_mm": z[k] * 1e3, "speed_m_s": v[k],
                  "message": f"simulating: {t[k] * 1e3:.3f} ms of {t_end * 1e3:.3f} ms"})
    if opts["fail"] == "case":
        raise CaseError("the bullet left the gelatin block through its side at 0.31 ms (depth 84 mm); "
                        "use a wider block (block.width_mm) or less yaw")

    # ---- browser files: a graded half block plus a box bullet ------------------------------------
    nx, ny, nz = 26, 12, 44
    xs = _graded(-W / 2, W / 2, nx)
    ys = _graded(0.0, H / 2, ny, centre=0.0)
    zs = np.linspace(0.0, L, nz + 1)
    g_nodes, g_elems = _hexes(xs, ys, zs)
    bl = info.length
    b_nodes, b_elems = _hexes(np.linspace(-d_cal / 2, d_cal / 2, 3), np.linspace(0, d_cal / 2, 2),
                              np.linspace(-bl, 0.0, 7))
    nodes = np.vstack([g_nodes, b_nodes])
    elements = np.vstack([g_elems, b_elems + len(g_nodes)])
    n_gel = len(g_elems)
    material_id = np.r_[np.zeros(n_gel, np.int32), np.ones(len(b_elems), np.int32)]
    bullet_name = info.materials[0] if info.materials else "bullet"
    exporter = BrowserExporter(out_dir / "web", nodes, elements, material_id,
                               material_names={0: f"gelatin {scene.gelatin}", 1: f"bullet ({bullet_name})"})
    cent = nodes[g_elems].mean(axis=1)
    r_el = np.hypot(cent[:, 0], cent[:, 1])
    n_snap = PRESET_SNAPSHOTS.get(scene.preset, 11)
    snap_times = (np.asarray(scene.snapshot_times_ms) * 1e-3 if scene.snapshot_times_ms
                  else np.unique(np.r_[0.05e-3, np.linspace(0, t_end, n_snap)[1:]]))
    sections = []
    for ts in snap_times:
        k = int(np.searchsorted(t, min(ts, t_end)))
        k = min(k, len(t) - 1)
        tip, spd, ang = z[k], v[k], math.radians(yaw[k])
        zone_r = 0.5 * zone_max[k]
        behind = np.clip(tip - cent[:, 2], 0.0, None)
        reached = cent[:, 2] <= tip + 0.004
        channel_r = d_cal * (0.9 + (2.5 if expanding else 0.6) * np.exp(-((cent[:, 2] - (0.02 if expanding else 0.13)) / 0.04) ** 2))
        alive_g = ~(reached & (r_el < channel_r) & (cent[:, 2] < tip))
        fade = np.exp(-behind / (0.05 if expanding else 0.08))
        vm = np.where(reached, 3.5e6 * (spd / scene.impact_velocity_m_s + 0.15) * np.exp(-r_el / max(zone_r / 2.3, 1e-3))
                      * (0.25 + 0.75 * fade), 2e3 * np.exp(-(cent[:, 2] - tip) / 0.003))
        disp = np.zeros_like(nodes)
        gn = g_nodes
        rn = np.hypot(gn[:, 0], gn[:, 1]) + 1e-6
        swell = 0.9 * d_cal * np.exp(-((gn[:, 2] - tip + 0.03) / 0.05) ** 2) * np.exp(-rn / 0.02) * (gn[:, 2] < tip)
        disp[: len(gn), 0] = swell * gn[:, 0] / rn
        disp[: len(gn), 1] = swell * gn[:, 1] / rn
        # the bullet: rotate about the y axis through its centre, then move its tip to the depth
        bc = b_nodes - np.array([0, 0, -bl / 2])
        ca, sa = math.cos(ang), math.sin(ang)
        rot = np.stack([ca * bc[:, 0] + sa * bc[:, 2], bc[:, 1], -sa * bc[:, 0] + ca * bc[:, 2]], axis=1)
        moved = rot + np.array([0, 0, tip - bl / 2])
        disp[len(gn):] = moved - b_nodes
        alive = np.r_[alive_g, np.ones(len(b_elems), bool)]
        von_mises = np.r_[vm, np.full(len(b_elems), 420e6 if not expanding else 260e6)]
        exporter.add_snapshot(float(ts), disp, alive, von_mises)
        sections.append(plots.section_snapshot(nodes, elements, material_id, [1], float(ts), disp, alive, von_mises))

    # ---- plots ---------------------------------------------------------------------------------
    p = out_dir / "plots"
    edges = np.linspace(0, min(z[stop_i], L), 31)
    ke_at = np.interp(edges, z, ke)
    dedx = -np.diff(ke_at) / np.diff(edges)
    centres = 0.5 * (edges[1:] + edges[:-1])
    sl = slice(0, stop_i + 1)
    step = max(1, (stop_i + 1) // 400)
    ts_ = slice(0, stop_i + 1, step)
    plots.save_figure(plots.plot_depth_vs_time(t[sl], z[sl], L, info.name), p / "depth_vs_time")
    plots.save_figure(plots.plot_stressed_zone(t[sl], zone_max[sl], zone_mid[sl], L / 2,
                                               scene.stressed_zone_threshold_mpa * 1e6, info.name), p / "stressed_zone")
    plots.save_figure(plots.plot_velocity_and_yaw(t[sl], v[sl], yaw[sl], exit_time_s=t_end if exited else None),
                      p / "velocity_and_yaw")
    plots.save_figure(plots.plot_energy_deposit(centres, dedx, info.name, L), p / "energy_deposit")
    chosen = [sections[0], sections[len(sections) // 2], sections[-1]]
    plots.save_figure(plots.plot_section_maps(chosen, L, W / 2, label=info.name), p / "section_maps")

    headline = {
        "exited": exited,
        "depth_of_penetration_mm": round(float(min(z[stop_i], L)) * 1e3, 1),
        "exit_velocity_m_s": round(float(v[stop_i]), 1) if exited else None,
        "impact_velocity_m_s": scene.impact_velocity_m_s,
        "time_in_gelatin_ms": round(float(t_end) * 1e3, 3),
        "max_stressed_zone_diameter_mm": round(float(zone_max[sl].max()) * 1e3, 1),
        "energy_deposited_J": round(float(ke[0] - ke[stop_i]), 1),
        "max_yaw_deg": round(float(yaw[sl].max()), 1),
        "accuracy_cautions": accuracy_cautions(scene.preset, float(yaw[sl].max()) > TUMBLE_YAW_DEG),
    }
    rigid = next(e["value"] for e in plan_effects(scene) if e["name"] == "rigid_projectile")
    if rigid and info.kind != "sphere":
        # the planner's rigid 7N6 at 918 m/s failed its own check in a real preview run (session 12:
        # 390.19 MPa, ratio 1.115), so the synthetic one does too and the page's caution is exercised
        headline["rigid_check"] = {"peak_mean_pressure_MPa": 390.19, "yield_MPa": 350.0, "material": "steel-1006",
                                   "ratio": 1.115, "holds": False, "peak_time_ms": 0.0092}
    elif rigid:
        headline["rigid_check"] = {"peak_mean_pressure_MPa": 120.0, "yield_MPa": 1500.0, "material": "steel-bb",
                                   "ratio": 0.08, "holds": True, "peak_time_ms": 0.01}
    summary = {
        "headline": headline,
        "histories": {
            "time_ms": (t[ts_] * 1e3).round(5).tolist(),
            "depth_mm": (z[ts_] * 1e3).round(3).tolist(),
            "speed_m_s": v[ts_].round(2).tolist(),
            "yaw_deg": yaw[ts_].round(2).tolist(),
            "stressed_zone_diameter_mm": (zone_max[ts_] * 1e3).round(2).tolist(),
            "stressed_zone_section_diameter_mm": (zone_mid[ts_] * 1e3).round(2).tolist(),
            "kinetic_energy_J": ke[ts_].round(2).tolist(),
        },
        "energy_deposit": {"depth_mm": (centres * 1e3).round(2).tolist(),
                           "dE_dx_J_per_cm": (dedx * 1e-2).round(3).tolist()},
        "stressed_zone": {"threshold_MPa": scene.stressed_zone_threshold_mpa, "section_depth_mm": L / 2 * 1e3},
        "effects": plan_effects(scene),
        "files": [{"name": "result.vtkhdf", "description": "temporal VTKHDF result (stand-in)"}],
        "timings": {"wall_s": round(chunk_s * chunks, 2), "solver": "browser-test stand-in (analytic drag)"},
    }
    (out_dir / "result.vtkhdf").write_bytes(b"\x89HDF\r\n\x1a\n" + bytes(64))
    (out_dir / "summary.json").write_text(json.dumps(summary))
    progress({"fraction": 1.0, "sim_time_ms": t_end * 1e3, "depth_mm": z[stop_i] * 1e3, "speed_m_s": v[stop_i],
              "eta_s": 0.0, "message": "done"})
    return summary
