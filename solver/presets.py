"""Accuracy presets: what each level of accuracy means for the mesh, the time step and output.

Element size near the shot line is given relative to the projectile diameter so the same preset
means the same resolution of the bullet–gel interaction for a 4.5 mm BB and a 5.6 mm bullet.
The price of each preset is shown by `woundsim study accuracy` and `POST /estimates`.
"""
from __future__ import annotations

from dataclasses import dataclass, asdict


@dataclass(frozen=True)
class AccuracyPreset:
    name: str
    elements_per_diameter: float      # gelatin element size near the shot line = d / this
    fine_radius_diameters: float      # radius of the uniformly fine zone, in projectile diameters
    transverse_growth: float          # geometric growth of the element size outside the fine zone
    max_element_size: float           # [m] cap on the element size far from the shot line
    depth_growth: float               # growth of element size along z beyond the fine depth
    projectile_elements_per_radius: int
    time_step_safety: float           # global dt = safety × min(element dt)
    snapshots: int                    # default number of snapshots over the run
    history_interval: float           # [s] history sampling interval (≤ 1 µs as issue #3 asks)
    description: str

    def public(self) -> dict:
        d = asdict(self)
        d["max_element_size_mm"] = d.pop("max_element_size") * 1e3
        d["history_interval_us"] = d.pop("history_interval") * 1e6
        return d


PRESETS: dict[str, AccuracyPreset] = {p.name: p for p in (
    AccuracyPreset("preview", 3.0, 1.0, 1.3, 12e-3, 1.0, 2, 0.9, 6, 1e-6,
                   "coarse look within seconds, trends only: 3 cells per diameter within one diameter, then "
                   "cells growing 1.3x up to 12 mm (until 2026-12-24 the fine zone reached 2.5 diameters with "
                   "1.25x growth up to 8 mm: 2.4x the elements and twice the time)"),
    AccuracyPreset("standard", 8.0, 1.0, 1.3, 8e-3, 1.0, 3, 0.9, 11, 1e-6,
                   "default, minutes on a lab machine: the shot line resolved with 8 cells per diameter within one "
                   "diameter, then cells growing 1.3x; the gel's strength is calibrated on the FBI BB shot at this "
                   "preset (84.5 mm when fitted, 86.7 mm since 2026-12-24, session 28; FBI 85 +- 10 mm) and the same BB went "
                   "87.2 mm at fine (2026-12-20)"),
    AccuracyPreset("fine", 12.0, 1.0, 1.25, 6e-3, 1.0, 4, 0.9, 21, 0.5e-6,
                   "a finer mesh (about 3x the elements and 4x the time of standard) for convergence checks: "
                   "12 cells per diameter within one diameter; the FBI BB calibration shot went 87.2 mm here "
                   "(2026-12-20) against 86.7 mm at standard (2026-12-24)"),
    AccuracyPreset("reference", 16.0, 1.5, 1.2, 4e-3, 1.0, 6, 0.8, 21, 0.25e-6,
                   "convergence reference; expensive"),
)}

PRESET_NAMES = tuple(PRESETS)

# A bullet that turned past this yaw tumbled; its exit velocity and neck then depend on when it turned
TUMBLE_YAW_DEG = 60.0
# the preset the gelatin's strength was calibrated at (FBI BB shot, solver/reference/materials.py)
CALIBRATED_PRESET = "standard"


def accuracy_cautions(preset: str, tumbled: bool, before_the_run: bool = False) -> list[dict]:
    """What a result at `preset` cannot be trusted for, from the measured studies (README "What accuracy
    costs", 2026-12-20): a list of {"code", "message"} for the result's headline and page. Before the run
    (the estimate) `tumbled` means the bullet is expected to tumble (a yawed bullet in gel does)."""
    cautions = []
    tumble = "If the bullet tumbles (a yawed bullet in gel does)," if before_the_run else "The bullet tumbled."
    if preset != CALIBRATED_PRESET:
        deeper = PRESETS[preset].elements_per_diameter > PRESETS[CALIBRATED_PRESET].elements_per_diameter
        # (the depths quoted were measured at fine and preview; reference has no BB run)
        cautions.append({"code": "gel_calibrated_at_standard", "message": (
            f"The gelatin's strength is calibrated on the FBI BB shot at the {CALIBRATED_PRESET} preset. On a "
            + ("finer mesh the same BB goes a little deeper (87.2 mm at fine, 86.7 mm at standard, FBI 85 ± 10 mm): "
               "depths here differ from the validated setting by a few per cent." if deeper else
               "coarser mesh the same BB goes shorter (52.1 mm at preview, 86.7 mm at standard, FBI 85 ± 10 mm): "
               "depths here run well short of the validated setting.")
        )})
    if tumbled and preset == "preview":
        cautions.append({"code": "tumble_chaotic_at_preview", "message": (
            f"{tumble} At preview its exit velocity and neck are chaotic: the 7N6 at 918 m/s exited at "
            "47.4, 46.1 and 37.9 m/s for impact velocities 1e-4 apart (2026-12-24; 34.8, 41.2 and 40.3 m/s with the "
            "stable step in every subcycled cycle), against 216.7 m/s at standard. Read trends only, or run an "
            "ensemble (woundsim study accuracy --repeats)."
        )})
    elif tumbled:
        cautions.append({"code": "tumble_not_mesh_converged", "message": (
            f"{tumble} Its exit velocity and neck are not mesh-converged: the 7N6 at 918 m/s exits at 216.7 m/s "
            "at standard (neck 124.3 mm; 209.6 m/s and 122.0 mm for an impact speed 1e-4 higher), at 345.9 m/s "
            "with cells of d/10 (neck 162.7 mm) and at 376.2 m/s at fine (neck 181.1 mm; all 2026-12-24/25): on a "
            "coarser mesh its yaw grows faster, so it turns earlier and loses more speed in the gel. Most of that faster "
            "growth is a contact artefact at the bullet's 1 mm flat tip, a sideways push from the tilted faces of the "
            "coarse gel cells (2026-12-25, `woundsim study moment`): the turn at standard, and its closeness to "
            "gelatin shots, is not a resolved prediction."
        )})
    return cautions
