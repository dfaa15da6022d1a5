"""Validation cases against gelatin shots (issue #3), run by `woundsim verify --slow`.

Unlike the verification cases (exact answers), these hold the whole case pipeline (mesh,
effects planner, contact, erosion, analysis) against measured gelatin data:

    bb-calibration     4.5 mm steel BB at 179.8 m/s stops at 8.5 ± 1.0 cm (FBI protocol,
                       physics_reference §1d)
    bb-velocity-trend  the same BB at 150 and 210 m/s: depth rises with velocity
    7n6-918            7N6 at 918 m/s through 300 mm: intact, neck 8-11 cm within ±25 %
                       (Korać 2001, Fackler's rule), exits; exit velocity beside the seed's ~200 m/s
    v-max-918          V-MAX at 918 m/s: frontal area ≥ 1.5x, stops in the first half (seed paper)

Every case also checks the numerical health the issue asks for: energy balance error < 2 %,
hourglass energy < 10 % of the internal work (live + eroded internal energy), and no projectile
node deeper than 20 % of the local element size inside live gelatin. Each case runs at the
preset written below (the scene default, `standard`, except the deformable V-MAX, see there).
"""
from __future__ import annotations

import json
import tempfile
from pathlib import Path

from solver.verify.cases import VerifyResult, _below, _relative_check

BB_BLOCK = {"length_mm": 150, "width_mm": 80, "height_mm": 80}
BLOCK_300 = {"length_mm": 300, "width_mm": 120, "height_mm": 120}
LEAN_OUTPUTS = {"vtkhdf": False, "vtp": False, "plots": False}

_runs: dict[str, dict] = {}      # scene json -> summary (the 179.8 m/s BB serves two cases)


def _summary(scene_dict: dict) -> dict:
    from solver.run import run_case
    from solver.scene import parse_scene
    scene = parse_scene({**scene_dict, "outputs": LEAN_OUTPUTS})
    key = scene.model_dump_json()
    if key not in _runs:
        with tempfile.TemporaryDirectory(prefix="woundsim-validation-") as out:
            _runs[key] = run_case(scene, Path(out))
    return _runs[key]


def _health(prefix: str, summary: dict) -> list[VerifyResult]:
    h = summary["headline"]
    detail = (f"HG/IE(live) {h['hourglass_to_internal_energy']}, {summary['model']['elements']} elements, "
              f"{summary['timings']['steps']} steps")
    return [
        _below(f"{prefix}-energy-balance", h["max_energy_balance_error"], 0.02, "|balance error|", detail=detail),
        # the balance books contact work as an energy of the system, so energy the contact creates
        # is measured on its own, against the balance's 2 % (solver/case_recorder.py)
        _below(f"{prefix}-contact-energy", h["contact_energy_created_fraction"], 0.02,
               "contact-created / initial energy", detail=detail),
        _below(f"{prefix}-hourglass", h["hourglass_to_internal_work"], 0.10, "hourglass / internal work",
               detail=detail),
        _below(f"{prefix}-penetration", h["max_penetration_to_element_size"], 0.20, "depth / element size",
               detail=detail),
    ]


def _depth_mm(summary: dict) -> float:
    h = summary["headline"]
    return float(h["depth_of_penetration_mm"] if h["depth_of_penetration_mm"] is not None else h["max_depth_mm"])


def _bb(velocity: float) -> dict:
    return _summary({"title": f"BB {velocity:g} m/s", "projectile": "bb-4.5", "impact_velocity_m_s": velocity,
                     "block": BB_BLOCK, "preset": "standard"})


def bb_calibration() -> list[VerifyResult]:
    s = _bb(179.8)
    detail = f"{s['model']['preset']} preset, {s['model']['extent']} model, stop: {s['timings']['stop_reason']}"
    depth = _relative_check("bb-depth", _depth_mm(s), 85.0, 10.0 / 85.0, "mm", detail=detail)
    return [depth, *_health("bb", s)]


def bb_velocity_trend() -> list[VerifyResult]:
    depths = {v: _depth_mm(_bb(v)) for v in (150.0, 179.8, 210.0)}
    rise = min(depths[179.8] - depths[150.0], depths[210.0] - depths[179.8])
    detail = ", ".join(f"{v:g} m/s: {d:.1f} mm" for v, d in depths.items())
    ok = rise > 0.0
    return [VerifyResult("bb-trend-smallest-rise", rise, 0.0, 0.0, "mm", ok, absolute=True, criterion="> 0",
                         detail="depth must rise monotonically with velocity; " + detail,
                         extra={"depths_mm": {str(k): v for k, v in depths.items()}})]


def n6_918() -> list[VerifyResult]:
    # yaw 1.5° in the x-z plane seeds the tumble; spin off: the gel's overturning moment is
    # ~1e3x the gyroscopic one within a few cm, and spin forces a full model (4x a half one)
    s = _summary({"title": "7N6 918 m/s", "projectile": "7n6", "impact_velocity_m_s": 918, "yaw_deg": 1.5,
                  "spin": False, "block": BLOCK_300, "preset": "standard"})
    h = s["headline"]
    neck = h["neck_length_mm"] if h["neck_length_mm"] is not None else float("nan")
    exit_v = h["exit_velocity_m_s"] if h["exited"] else float("nan")
    rigid = h.get("rigid_check")
    detail = (f"exited {h['exited']}, depth {h['max_depth_mm']} mm, stop: {s['timings']['stop_reason']}, "
              f"max yaw {h['max_yaw_deg']}°, exit velocity {exit_v} m/s (seed paper ~200), "
              f"rigid check {json.dumps(rigid)}")
    results = [
        _below("7n6-eroded-metal", h["eroded_projectile_mass_fraction"], 0.01, "eroded / projectile mass",
               detail="rigid projectile (planner): no metal erodes; see rigid check" if rigid else detail),
        # neck 8-11 cm, each end widened by Fackler's ±25 %: 60-137.5 mm, centre 98.75 mm
        _relative_check("7n6-neck", neck, 98.75, 38.75 / 98.75, "mm", detail=detail),
        VerifyResult("7n6-exits", 1.0 if h["exited"] else 0.0, 1.0, 0.0, "1 = exited", bool(h["exited"]),
                     absolute=True, criterion="= 1", detail=detail),
        VerifyResult("7n6-exit-velocity", exit_v, 200.0, 0.0, "m/s (reported beside the seed's ~200)",
                     bool(h["exited"]), absolute=True, criterion="reported", detail="reported, not gated: " + detail),
    ]
    if rigid:
        results.append(_below("7n6-rigid-pressure", rigid["ratio"], 1.0, "peak mean pressure / jacket yield",
                              detail=detail))
    return results + _health("7n6", s)


def vmax_918() -> list[VerifyResult]:
    # deformable lead and polymer set the time step (~20x below the gel's), so this case runs at
    # the `preview` gel resolution to stay within minutes
    s = _summary({"title": "V-MAX 918 m/s", "projectile": "vmax-5.45", "impact_velocity_m_s": 918,
                  "spin": False, "block": BLOCK_300, "preset": "preview"})
    h = s["headline"]
    detail = (f"depth {h['depth_of_penetration_mm']} mm, exited {h['exited']}, {s['model']['preset']} preset, "
              f"eroded {100 * h['eroded_projectile_mass_fraction']:.0f} % of the mass, "
              f"stop: {s['timings']['stop_reason']}")
    stopped_at = _depth_mm(s) if not h["exited"] else float("inf")
    stops = _below("v-max-stops-in-first-half", stopped_at, BLOCK_300["length_mm"] / 2, "mm", detail=detail)
    if h.get("speed_at_end_m_s") is not None:      # still moving when the run ended: not shown to stop there
        stops.passed = False
    return [
        stops,
        VerifyResult("v-max-frontal-area", h["frontal_area_ratio"], 1.5, 0.0, "x initial",
                     bool(h["frontal_area_ratio"] >= 1.5), absolute=True, criterion=">= 1.5", detail=detail),
        *_health("v-max", s),
    ]


VALIDATION_CASES = {
    "bb-calibration": bb_calibration,
    "bb-velocity-trend": bb_velocity_trend,
    "7n6-918": n6_918,
    "v-max-918": vmax_918,
}
