"""`woundsim report` and `woundsim compare`: plots from finished case folders (no solver run).

Both read summary.json (edge units: ms, mm, m/s) and, for the report, the histories in
result.vtkhdf (SI), so a case can be re-plotted after a change to the plots.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from solver import plots

MS, MM = 1.0, 1.0     # summary.json is already in ms and mm


def redraw_plots(folder: Path, summary: dict, result) -> list[Path]:
    """Depth, velocity/yaw, stressed-zone and dE/dx plots from a finished case."""
    h = result.histories
    block_length = summary["stressed_zone"]["section_depth_mm"] * 2e-3
    label = summary.get("title") or folder.name
    out = folder / "plots"
    t = np.asarray(h["time"]) - h["time"][0]
    velocity = np.stack([h["bullet_vx"], h["bullet_vy"], h["bullet_vz"]], axis=1)
    from solver.analysis.trajectory import yaw_angle_deg
    yaw = yaw_angle_deg(np.stack([h["bullet_axis_x"], h["bullet_axis_y"], h["bullet_axis_z"]], axis=1), velocity)
    written = []
    written += plots.save_figure(plots.plot_depth_vs_time(t, np.clip(h["bullet_front_z"], 0, None), block_length, label),
                                 out / "depth_vs_time")
    written += plots.save_figure(plots.plot_velocity_and_yaw(t, np.linalg.norm(velocity, axis=1), np.nan_to_num(yaw)),
                                 out / "velocity_and_yaw")
    a = result.analysis
    if "stressed_zone_time" in a:
        written += plots.save_figure(plots.plot_stressed_zone(
            np.asarray(a["stressed_zone_time"]) - h["time"][0], a["stressed_zone_max_diameter"],
            a["stressed_zone_section_diameter"], block_length / 2,
            summary["stressed_zone"]["threshold_MPa"] * 1e6, label), out / "stressed_zone")
    if len(a.get("energy_deposit_depth", [])):
        written += plots.save_figure(plots.plot_energy_deposit(a["energy_deposit_depth"], a["energy_deposit_dEdx"],
                                                               label, block_length), out / "energy_deposit")
    return written


def compare_cases(cases: dict[str, dict], out: Path) -> list[Path]:
    """Overlay the cases' curves: stressed-zone diameter, depth, speed vs time; dE/dx vs depth."""
    out.mkdir(parents=True, exist_ok=True)
    series = {name: s["histories"] for name, s in cases.items()}
    written = []
    figures = {
        "compare_stressed_zone": ("Width of the gelatin zone under damaging stress", "Time since impact (ms)",
                                  "Stressed-zone diameter (mm)", "time_ms", "stressed_zone_diameter_mm"),
        "compare_stressed_zone_mid_section": ("Stressed-zone diameter in the mid-depth section",
                                              "Time since impact (ms)", "Diameter at mid-depth (mm)", "time_ms",
                                              "stressed_zone_section_diameter_mm"),
        "compare_depth": ("How deep each projectile has gone", "Time since impact (ms)", "Depth of the tip (mm)",
                          "time_ms", "depth_mm"),
        "compare_speed": ("Projectile speed", "Time since impact (ms)", "Speed (m/s)", "time_ms", "speed_m_s"),
    }
    for stem, (title, xlabel, ylabel, xkey, ykey) in figures.items():
        data = {name: (h[xkey], h[ykey]) for name, h in series.items() if xkey in h and ykey in h}
        if data:
            written += plots.save_figure(plots.compare(data, title, xlabel, ylabel, MS, MM), out / stem)
    deposit = {name: (s["energy_deposit"]["depth_mm"], s["energy_deposit"]["dE_dx_J_per_cm"])
               for name, s in cases.items() if s.get("energy_deposit", {}).get("depth_mm")}
    if deposit:
        written += plots.save_figure(plots.compare(deposit, "Where along the track the energy is deposited",
                                                   "Depth in the gelatin (mm)", "Energy deposited (J per cm)"),
                                     out / "compare_energy_deposit")
    return written
