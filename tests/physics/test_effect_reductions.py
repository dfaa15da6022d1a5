"""Effects planner, equivalence half (issue #7): for each reduction the planner makes, the
unreduced model (forced through `scene.effects`) gives the same headline results within 3 % on a
small scene, and the reduced model is cheaper; where an effect matters, the planner keeps it.

tests/unit/test_effects.py tests the decisions themselves; here both models run (`run_case`,
preview preset on COMPARISON_MESH, 1 numba thread, no result files) and their headlines are compared:

* quarter vs full model: axisymmetric shots (a BB at the calibration speed and a 7N6 at 918 m/s
  through short blocks, both exit); the quarter model must also cost at most 0.3 of the full
  model's elements × time steps (the issue's target; deterministic, unlike wall time, which is
  only printed);
* half vs full model: a 7N6 yawed 3° in the x–z plane, spin off;
* rigid vs deformable projectile: the steel BB at the calibration speed (quarter model);
* far-field coarsening on vs off (solver/mesh/block.py): the quarter-model BB and 7N6 shots above;
* time subcycling (solver/kernels/subcycle.py), which the planner switches on for quarter and half
  models of rigid projectiles (every scene here): on against forced off on the two quarter shots and the yawed half-model 7N6; forced on
  against off on the full-model BB, whose exit velocity moved by -3.7 % in session 11 and -1.9 % in
  session 13 (round-off apart): why the planner keeps it off for full models (SUBCYCLING_MISSES);
* every other pair runs with subcycling forced off on both sides, so that each pair measures one
  reduction alone (the planner's quarter model of a straight shot is also subcycled);
* linear vs shock EOS: the planner drops the shock EOS only up to 20 m/s (the linear bulk law is
  within 2 % of the gel's Hugoniot there, solver/effects.py), so a BB at 20 m/s, which stops
  after ~4 mm;
* effects that matter and are kept: the shock EOS at the calibration speed, the deformable
  V-MAX (it mushrooms), and the yaw of a yawed shot (a forced quarter model cannot rotate).

The stressed zone of the fast shots is taken at 0.72 MPa (0.9 x the calibrated gel flow stress of 0.8 MPa;
0.45 MPa with the 0.5 MPa of sessions 3-16,
the onset of plastic flow, solver/analysis/stressed_zone.py) instead of the scene default
0.22 MPa: on these small preview blocks the 0.22 MPa zone runs into the coarse elements near the
sides (up to 8 mm, so its diameter moves in 16 mm steps) and, after exit, out to the block's
sides, where it says more about the block than about the shot (7N6 quarter vs full: 77.8 vs
82.1 mm). The 20 m/s BB keeps the default 0.22 MPa: its 0.45 MPa zone (old gel) is the plastic zone around
a 4 mm dimple, three fine elements across, and (with the centroid measure used before session 6)
its maximum flipped by one element ring (8.5 vs
9.5 mm for linear vs shock EOS, with identical zone histories up to 165 us), while its 0.22 MPa
zone (12 mm) lies inside the fine part of the mesh. Headline differences are relative to the
unreduced model. Every pair runs once per session (cached), each headline is its own test; a headline
that misses 3 % because of a solver shortcoming is marked xfail(strict=True) in KNOWN_MISSES
with what was measured, so it fails the moment the solver is fixed. The tolerance is the
issue's and is never loosened here. `benchmarks/effect_reductions.py` prints the same pairs as a
table.
"""
from __future__ import annotations

import contextlib
import dataclasses
import json
import tempfile
from dataclasses import dataclass
from pathlib import Path

import pytest

from solver.reference.materials import GELATIN_10PCT_4C

REL_TOL = 0.03                  # the issue's 3 %
QUARTER_MAX_WORK_RATIO = 0.3    # the issue's cost target for the quarter model (elements x steps)
# 0.9 x the calibrated gel flow stress (see the module docstring): 0.72 MPa
ZONE_THRESHOLD_MPA = round(0.9 * GELATIN_10PCT_4C.strength.yield_stress / 1e6, 6)
SCENE_DEFAULT_ZONE_MPA = 0.22   # the scene's default threshold (the published card's yield)
NO_FILES = {"vtkhdf": False, "vtp": False, "plots": False}

BB_CALIBRATION = {"projectile": "bb-4.5", "impact_velocity_m_s": 179.8,
                  "block": {"length_mm": 30, "width_mm": 80, "height_mm": 80}}
N7N6_918 = {"projectile": "7n6", "impact_velocity_m_s": 918, "spin": False,
            "block": {"length_mm": 40, "width_mm": 80, "height_mm": 80}}
N7N6_YAW3 = {**N7N6_918, "yaw_deg": 3.0}
BB_20 = {"projectile": "bb-4.5", "impact_velocity_m_s": 20,
         "block": {"length_mm": 20, "width_mm": 40, "height_mm": 40}}
VMAX_30US = {"projectile": "vmax-5.45", "impact_velocity_m_s": 918, "spin": False,
             "block": {"length_mm": 30, "width_mm": 40, "height_mm": 40}, "end_time_ms": 0.03}


def scene_dict(base: dict, effects: dict | None = None, zone_threshold_mpa: float = ZONE_THRESHOLD_MPA,
               planner_subcycling: bool = False) -> dict:
    """The test scene; time subcycling forced off unless `effects` says otherwise or
    planner_subcycling leaves it to the planner (one reduction per pair)."""
    effects = dict(effects or {})
    if not planner_subcycling:
        effects.setdefault("time_subcycling", False)
    return {**base, "preset": "preview", "stressed_zone_threshold_mpa": zone_threshold_mpa,
            "outputs": NO_FILES, "effects": effects}


@dataclass(frozen=True)
class Pair:
    """A scene where the planner reduces one effect, and the effects that force it back on."""
    name: str
    reduction: str
    base: dict
    planner: dict                 # the planner's decision on the base scene (the reduction)
    unreduced: dict               # scene.effects that force the unreduced model
    headlines: tuple[str, ...]
    max_work_ratio: float = 1.0   # bound on (elements x steps) reduced / unreduced
    zone_threshold_mpa: float = ZONE_THRESHOLD_MPA
    members: int = 1              # runs per side, the impact velocity nudged (ENSEMBLE_MEMBERS)


# The BB pairs compare the means of ENSEMBLE_MEMBERS runs per side, the impact velocity nudged by
# ±1e-4 (solver.study.perturbation_factors, as `woundsim study accuracy --repeats`): at preview one
# BB run's exit velocity moved by 1.7-3.8 % under such a nudge (session 19, 5 members each: quarter
# model 70.9-72.6 m/s, full model 66.7-69.3, quarter on the tensor mesh 69.5-70.9), as much as the 3 %
# tolerance, so a single pair passed or missed by the luck of one member (quarter-bb passed at +2.6 %
# with 71.9 vs 70.1 m/s, the top of the full model's range; its means differed by +5.2 %). Session 20
# (the contact's cap on held projectile pairs): the quarter model's members 71.9 / 72.9 / 72.3 m/s, the
# full model's 70.6 / 70.9 / 70.7. The 7N6 pairs (no tumble in their 40 mm blocks) are single runs.
ENSEMBLE_MEMBERS = 3

PAIRS = (
    Pair("quarter-bb", "quarter model (BB 179.8 m/s, 30 mm block)", BB_CALIBRATION,
         {"model_extent": "quarter"}, {"model_extent": "full"},
         ("exit_velocity_m_s", "max_stressed_zone_diameter_mm"), QUARTER_MAX_WORK_RATIO,
         members=ENSEMBLE_MEMBERS),
    Pair("quarter-7n6", "quarter model (7N6 918 m/s, 40 mm block)", N7N6_918,
         {"model_extent": "quarter"}, {"model_extent": "full"},
         ("exit_velocity_m_s", "max_stressed_zone_diameter_mm"), QUARTER_MAX_WORK_RATIO),
    Pair("half-7n6-yaw3", "half model (7N6 918 m/s, 3° yaw in x–z, no spin)", N7N6_YAW3,
         {"model_extent": "half"}, {"model_extent": "full"},
         ("exit_velocity_m_s", "max_stressed_zone_diameter_mm")),
    Pair("rigid-bb", "rigid projectile (steel BB 179.8 m/s, quarter)", BB_CALIBRATION,
         {"rigid_projectile": True}, {"rigid_projectile": False},
         ("exit_velocity_m_s", "max_stressed_zone_diameter_mm"), members=ENSEMBLE_MEMBERS),
    Pair("linear-eos-bb-20", "linear EOS (BB 20 m/s, stops inside)", BB_20,
         {"shock_eos": False}, {"shock_eos": True},
         ("depth_of_penetration_mm", "max_stressed_zone_diameter_mm"), zone_threshold_mpa=SCENE_DEFAULT_ZONE_MPA,
         members=ENSEMBLE_MEMBERS),
    Pair("far-field-7n6", "coarser far-field cells (7N6 918 m/s, 40 mm block, quarter)", N7N6_918,
         {"far_field_coarsening": True}, {"far_field_coarsening": False},
         ("exit_velocity_m_s", "max_stressed_zone_diameter_mm")),
    Pair("far-field-bb", "coarser far-field cells (BB 179.8 m/s, 30 mm block, quarter)", BB_CALIBRATION,
         {"far_field_coarsening": True}, {"far_field_coarsening": False},
         ("exit_velocity_m_s", "max_stressed_zone_diameter_mm"), members=ENSEMBLE_MEMBERS),
)
BY_NAME = {p.name: p for p in PAIRS}

# (pair, headline) -> what was measured when it missed 3 % because of a solver shortcoming
# (preview, 1 thread). Re-measured 2026-12-16 (session 6) with the gel's stiffness-form hourglass
# springs (solver/reference/materials.py: viscous scale 0.3 -> 0.05, springs 0.1) and the stressed
# zone measured on the iso-surface of von Mises (solver/analysis/stressed_zone.py, instead of the
# largest centroid radius): quarter-bb exit +4.0 -> +2.1 % and linear-eos-bb-20 zone +19.6 -> +2.9 %
# now pass (their marks went), rigid-bb zone +8.9 -> +4.4 %. Session 10: every scene here runs with
# the far field coarsened (the planner's default; the far-field pairs compare it with the tensor mesh).
# Session 20: the BB pairs compare ensemble means (ENSEMBLE_MEMBERS). linear-eos-bb-20's zone, a strict
# miss since session 17 (15.5 vs 16.3 mm, -4.9 %, one member each, round-off), is -2.3 % on the means
# (15.63 vs 16.00 mm; members 15.5 / 15.5 / 15.9 vs 16.3 / 15.8 / 15.9) and passes; quarter-bb's exit
# velocity, which missed on the means before the contact's cap (+5.2 %), passes (+2.3 %), its zone
# misses (-3.9 %). Session 21 (a failing cell's step over sqrt(its stress factor), solver/erosion.py):
# quarter-bb exit +1.9 % (70.80 vs 69.50 m/s; members 71.9 / 70.7 / 69.8 vs 69.2 / 69.6 / 69.7) and zone
# -2.7 % (27.37 vs 28.13 mm; members 27.2 / 27.5 / 27.4 vs 28.3 / 28.1 / 28.0): both pass, the zone's
# mark went (session 20: 27.07 vs 28.17 mm, -3.9 %; session 19, before the cap: -4.7 %).
KNOWN_MISSES: dict[tuple[str, str], str] = {
    ("quarter-7n6", "max_stressed_zone_diameter_mm"):
        "measured 51.3 mm quarter vs 57.6 mm full (-10.9 %; exit 845.7 vs 841.5 m/s, +0.5 %; session 21, a failing "
        "cell's step over sqrt(its stress factor)); session 20: 52.2 vs 59.0 mm (-11.5 %; exit 843.3 vs 843.0 m/s; the "
        "contact's cap on held projectile pairs); session 19 (the reverted failing-cell step): 51.3 vs 58.0 mm "
        "(-11.6 %; exit 849.3 vs 837.2 m/s); before: "
        "52.2 mm quarter vs 58.5 mm full (-10.8 %; exit 849.2 vs 839.8 m/s, +1.1 %; the same in session 18, "
        "when the zone histories were compared: within 3.3 % up to the exit at 0.075 ms, 42.7 vs 44.1 mm, and 50.6 vs "
        "53.8 mm at 0.100 ms; the full model's then jumps to 58.3 mm in the last 4 us of the run, 30 us after the exit, "
        "while its edge, 27-29 mm from the line, crosses the 6-8 mm cells towards the 40 mm half-width: the zone "
        "after exit, not the shot) with the calibrated gel "
        "of session 16 (zone at 0.72 MPa) and the far field protected to 5 diameters (session 17; quarter model on "
        "the tensor mesh 51.8 mm); before: 41.6 mm quarter vs 43.9 mm full (-5.2 %; exit 848.8 vs 839.3 m/s, +1.1 %) with the far field "
        "coarsened (session 10; 42.2 vs 43.6, -3.2 %, on the tensor mesh): the iso-surface zone (with the old "
        "hourglass control too: 42.2 vs 43.7, -3.4 %); the largest-centroid measure gave -2.3 %; the full model's "
        "bullet does not stay on the axis after exit",
    ("rigid-bb", "exit_velocity_m_s"):
        "measured means of 3 members 70.80 m/s rigid vs 75.87 m/s deformable (-6.7 %; members 71.9 / 70.7 / 69.8 vs "
        "75.4 / 77.0 / 75.2, session 21, a failing cell's step over sqrt(its stress factor): the deformable ball, "
        "not subcycled, did not move); session 20: 72.37 vs 75.87 (-4.6 %; members 71.9 / 72.9 / 72.3, the "
        "contact's cap on held projectile pairs); session 19, with the reverted "
        "failing-cell step: 71.53 vs 75.90, -5.8 %). Before: 71.9 m/s rigid vs 75.5 m/s deformable (-4.8 %) with the calibrated "
        "gel of session 16 (session 17; the same in session 18). Session 18 (the comment above test_rigid_ball_gives_the_deformable_balls_headline_"
        "within_3_percent_at_fine) ran the pair on finer meshes of the gel and of the ball. The gap is a "
        "discretisation error of the contact between the ball's facets and the gel's cells, on both sides: it "
        "closes to 0.1-1.6 % once the ball's cells are no larger than the gel's, or the gel is at `fine`. At "
        "preview the deformable ball also dents itself (plastic strain 7.6 % at a mean nose pressure of 0.075 of "
        "its yield). "
        "before: 80.1 m/s rigid vs 84.4 m/s deformable (-5.1 %, session 13; 84.3 and -5.0 % in session 10) with "
        "the far field coarsened (session 10; "
        "79.0 vs 83.3, -5.2 %, on the tensor mesh; -2.1 % with the viscous-only gel hourglass "
        "control of session 5): the rigid BB's exit velocity follows the gel's hourglass viscosity (viscous only: "
        "82.3 m/s at scale 0.3, 79.2 at 0.05; with springs 0.1: 81.4 / 80.1 / 79.0 m/s at scale 0.15 / 0.1 / 0.05) "
        "while the deformable BB stays at 82.4-84.0 m/s. Not the time step (session 7): with both runs' step capped "
        "at 50 ns (6 987 steps each) rigid 79.6 vs deformable 83.8 m/s (-5.0 %); rigid at 200 / 100 ns caps 81.4 / "
        "78.8 m/s. The contact is: it dissipates 0.553 J against the rigid ball and 0.207 J against the deformable "
        "one (whole body, at exit; bullet kinetic energy 1.187 vs 1.318 J), the rigid pairs resolving each "
        "penetration on the gel node alone where the deformable ones share it with the ball's surface nodes",
    ("rigid-bb", "max_stressed_zone_diameter_mm"):
        "measured means of 3 members 27.37 mm rigid vs 25.60 mm deformable (+6.9 %; members 27.2 / 27.5 / 27.4 vs "
        "25.8 / 25.5 / 25.5, session 21); session 20: 27.07 vs 25.60 mm (+5.7 %); 27.03 vs 25.60 mm in session 19; before: "
        "27.0 mm rigid vs 25.8 mm deformable (+4.7 %, calibrated gel, zone at 0.72 MPa, sessions 17 and 18; "
        "at `fine` 20.2 vs 20.2 mm, see test_rigid_ball_gives_the_deformable_balls_headline_within_3_percent_at_fine); "
        "before: 26.0 mm rigid vs 24.8 mm deformable (+4.8 %, sessions 12 and 13; 24.9 and +4.4 % in session 10): "
        "see the exit velocity of this pair",
}
# The cost test's misses. The 20 m/s BB's stop depth (the first sample below 5 m/s while it crawls,
# its speed ringing by +-0.5 m/s) once flipped between 5.4 mm (806 or 942 steps) and 5.6 mm: the
# results depended on whether the process had compiled the kernels or loaded them from numba's cache
# (round-off, solver/kernels/warmup.py); every run now executes cached code and stops at 5.6 mm, as
# the shock-EOS run does (depth +0.0 %, a pass).
COST_MISSES: dict[str, str] = {
    "linear-eos-bb-20":
        "measured element updates 1.003 (2 056 elements x 669 steps linear EOS vs 667 shock EOS; depth 4.0 vs 3.9 mm, "
        "session 21, with a failing cell's step over sqrt(its stress factor), solver/erosion.py): the crawling "
        "ball's stop comes 2 steps later; the EOS saves wall time per element update only, which is not asserted",
}
# (the linear-EOS BB at 20 m/s crawled 6 steps longer than the shock-EOS one, 940 vs 936 steps, a strict
# miss in sessions 12-16; with the calibrated gel of session 16 both take 668 steps, session 17)
# the cost and the effect-kept tests: measured as above
SHOCK_EOS_KEPT_MISS = ("measured means of 3 members: BB 179.8 m/s exit velocity linear EOS 69.33 vs shock EOS 70.80 m/s "
                       "(-2.1 %; members 68.9 / 69.1 / 70.0 vs 71.9 / 70.7 / 69.8, session 21, with a failing cell's step "
                       "over sqrt(its stress factor); the base members alone: 68.9 vs 71.9, -4.2 %, a pass by luck). Before, "
                       "one member each: linear EOS 72.9 vs shock EOS 71.9 m/s (+1.4 %) with the "
                       "calibrated gel of session 16 and the far field protected to 5 diameters (session 17; +4.5 %, "
                       "74.3 vs 71.1, a pass, with the far field protected to 1.5 fine radii); before: linear EOS 81.8 vs shock EOS 80.1 m/s (+2.1 %, session 13; "
                       "82.0 and +2.4 % in session 12; "
                       "session 10 -0.3 %, session 5 -2.4 %, -5.9 % with the penalty contact): the shock EOS changes the calibration shot's exit "
                       "velocity by less than 3 %, so keeping it there is not shown to matter")


# ---------------------------------------------------------------------------- running
# The mesh the pairs run on: `preview` as it was until 2026-12-24 (session 25), its fine zone out to
# 2.5 diameters and cells growing 1.25x up to 8 mm. The preset's own mesh since then (fine zone 1
# diameter, 1.3x, 12 mm; 2.4x fewer elements) puts the stressed zone's edge in cells 3-12 mm wide on
# these small blocks, so the zone diameter moves in steps of two cells and says more about the mesh
# than about the reduction: measured on it (session 25, 1 thread) quarter-bb zone, linear-eos-bb-20
# zone and the subcycled 7n6-quarter zone miss 3 % (the last +11.5 %, 56.3 vs 50.5 mm) while every
# exit velocity and depth still holds. The reductions themselves are mesh-independent; the mesh they
# are compared on is the one their figures below were measured on.
COMPARISON_MESH = {"fine_radius_diameters": 2.5, "transverse_growth": 1.25, "max_element_size": 8e-3}


@contextlib.contextmanager
def comparison_mesh():
    """`preview` with COMPARISON_MESH, in this process and for the duration of the block only."""
    from solver import presets
    landed = presets.PRESETS["preview"]
    presets.PRESETS["preview"] = dataclasses.replace(landed, **COMPARISON_MESH)
    try:
        yield
    finally:
        presets.PRESETS["preview"] = landed


class Runner:
    """Runs scenes with run_case (1 thread) once each; results cached by scene. A `preview` scene
    runs on COMPARISON_MESH."""

    def __init__(self, root: Path | None = None):
        self.root = Path(root) if root else Path(tempfile.mkdtemp(prefix="effect_reductions_"))
        self.cache: dict[str, dict] = {}

    def run(self, scene: dict) -> dict:
        key = json.dumps(scene, sort_keys=True)
        if key not in self.cache:
            from solver.run import run_case
            from solver.scene import parse_scene
            out = self.root / f"case{len(self.cache)}"
            with comparison_mesh():
                self.cache[key] = run_case(parse_scene(scene), out, threads=1)
        return self.cache[key]

    def pair(self, pair: Pair) -> tuple[dict, dict]:
        """(reduced, unreduced) runs of the pair's base scene (the ensemble's first members)."""
        reduced, full = self.members(pair, 1)
        return reduced[0], full[0]

    def members(self, pair: Pair, count: int | None = None) -> tuple[list[dict], list[dict]]:
        """(reduced, unreduced) runs of the first `count` ensemble members (default: all of the
        pair's): the base scene first, then the impact velocity nudged by -1e-4, +1e-4, ..."""
        from solver.study import DEFAULT_PERTURBATION, perturbation_factors
        reduced, full = [], []
        for factor in perturbation_factors(count or pair.members, DEFAULT_PERTURBATION):
            base = {**pair.base, "impact_velocity_m_s": pair.base["impact_velocity_m_s"] * factor}
            reduced.append(self.run(scene_dict(base, zone_threshold_mpa=pair.zone_threshold_mpa)))
            full.append(self.run(scene_dict(base, pair.unreduced, pair.zone_threshold_mpa)))
        return reduced, full


def decision(summary: dict, name: str):
    return next(e["value"] for e in summary["effects"] if e["name"] == name)


def work(summary: dict) -> float:
    """Element updates: elements x steps, times the share that time subcycling updates."""
    t = summary["timings"]
    return t["elements"] * t["steps"] * t.get("element_update_ratio", 1.0)


def cost_ratios(reduced: dict, full: dict) -> tuple[float, float]:
    """(element updates, time-loop wall time) of the reduced model over the unreduced one."""
    return work(reduced) / work(full), reduced["timings"]["time_loop_s"] / full["timings"]["time_loop_s"]


def relative_difference(reduced: float, full: float) -> float:
    return (reduced - full) / abs(full)


def yaw_growth_deg(summary: dict) -> float:
    """Largest change of the yaw from its first recorded value (for a rigid bullet the headline
    yaw is measured from its initial orientation, so the change is what both models share)."""
    yaw = summary["histories"]["yaw_deg"]
    return max(abs(y - yaw[0]) for y in yaw)


def describe(pair: Pair, headline: str, reduced: dict, full: dict) -> str:
    a, b = reduced["headline"][headline], full["headline"][headline]
    work_ratio, wall_ratio = cost_ratios(reduced, full)
    diff = f"{100 * relative_difference(a, b):+.1f} %" if a is not None and b is not None else "n/a"
    return (f"{pair.reduction}: {headline} reduced {a} vs unreduced {b} ({diff}); cost reduced/unreduced: "
            f"element updates {work_ratio:.3f} ({reduced['timings']['elements']} x {reduced['timings']['steps']} "
            f"vs {full['timings']['elements']} x {full['timings']['steps']}), time loop {wall_ratio:.2f} "
            f"({reduced['timings']['time_loop_s']:.1f} s vs {full['timings']['time_loop_s']:.1f} s)")


@pytest.fixture(scope="module")
def runner(tmp_path_factory):
    import numba
    threads = numba.get_num_threads()
    yield Runner(tmp_path_factory.mktemp("effect_reductions"))
    numba.set_num_threads(threads)      # run_case(threads=1) set it for the whole process


# ---------------------------------------------------------------------------- equivalence
def _cases():
    for pair in PAIRS:
        for headline in pair.headlines:
            reason = KNOWN_MISSES.get((pair.name, headline))
            marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
            yield pytest.param(pair.name, headline, marks=marks, id=f"{pair.name}-{headline}")


@pytest.mark.parametrize("name, headline", list(_cases()))
def test_reduced_model_gives_the_unreduced_headline_within_3_percent(runner, name, headline):
    pair = BY_NAME[name]
    reduced_runs, full_runs = runner.members(pair)
    message = describe(pair, headline, reduced_runs[0], full_runs[0])
    for reduced, full in zip(reduced_runs, full_runs):
        # the reduced run is the planner's own choice, the other one its forced opposite
        for effect, value in pair.planner.items():
            assert decision(reduced, effect) == value, f"planner no longer reduces {effect}: {message}"
            assert decision(full, effect) == pair.unreduced[effect]
        assert reduced["headline"][headline] is not None and full["headline"][headline] is not None, \
            f"headline missing in one model (exit vs stop?): {message}"
        if headline == "exit_velocity_m_s":
            assert reduced["headline"]["exited"] and full["headline"]["exited"], message
        if headline == "depth_of_penetration_mm":
            assert not reduced["headline"]["exited"] and not full["headline"]["exited"], message
    a_members = [r["headline"][headline] for r in reduced_runs]
    b_members = [r["headline"][headline] for r in full_runs]
    a, b = sum(a_members) / len(a_members), sum(b_members) / len(b_members)
    if pair.members > 1:
        message += (f"; means of {pair.members} members (impact velocity nudged by ±1e-4): {a:.2f} vs {b:.2f} "
                    f"({100 * relative_difference(a, b):+.1f} %), members {a_members} vs {b_members}")
    print(message)
    assert abs(relative_difference(a, b)) <= REL_TOL, message


@pytest.mark.parametrize("name", [
    pytest.param(p.name, marks=[pytest.mark.xfail(strict=True, reason=COST_MISSES[p.name])])
    if p.name in COST_MISSES else p.name for p in PAIRS])
def test_reduced_model_is_cheaper(runner, name):
    pair = BY_NAME[name]
    reduced, full = runner.pair(pair)
    work_ratio, wall_ratio = cost_ratios(reduced, full)
    message = describe(pair, pair.headlines[0], reduced, full)
    print(message)
    if pair.name.startswith("linear-eos"):
        # the EOS changes the cost of an element update, not the elements or (much) the steps:
        # the saving is in the wall time only, which is printed, not asserted (load-dependent)
        assert work_ratio <= 1.0, message
    else:
        assert work_ratio < 1.0, message
    assert work_ratio <= pair.max_work_ratio, message


# ---------------------------------------------------------------------------- rigid ball, resolved gel
# The rigid-bb pair by mesh (session 18, 2026-12-23, 1 thread; the pair's scene at each preset; "ball" = the
# deformable ball's cells per radius, `fine` uses 4, the others 3): exit velocity rigid vs deformable [m/s],
# stressed zone rigid vs deformable [mm], the deformable ball's internal energy (quarter model) at 0.1 ms:
#   preview  (gel 1.5 mm, ball 0.75 mm):   71.9 vs  75.5 (-4.8 %), 27.0 vs 25.8 (+4.7 %), 0.063 J, plastic strain 7.6 %
#   standard (gel 0.56 mm, ball 0.75 mm): 119.6 vs 112.9 (+5.9 %), 21.0 vs 22.0 (-4.6 %), 0.012 J, 0.6 %
#     the same, the ball linear-elastic:  119.6 vs 114.7 (+4.3 %), 21.0 vs 21.4 (-1.9 %)
#   standard, ball 4 cells per radius:    118.8 vs 107.6 (+10.4 %), 21.0 vs 23.0 (-8.7 %), 0.017 J, 1.9 %
#     the same, the ball linear-elastic:  118.8 vs 112.6 (+5.5 %), 21.0 vs 21.7 (-3.2 %)
#   standard, ball 5 cells per radius:    113.3 vs 114.6 (-1.1 %), 21.7 vs 21.7 (0.0 %)
#   standard, ball 6 cells per radius:    113.0 vs 112.8 (+0.2 %), 21.4 vs 21.5 (-0.5 %)
#   fine     (gel 0.375 mm, ball 0.56 mm): 119.3 vs 117.4 (+1.6 %), 20.2 vs 20.2 (0.0 %)
#   fine, ball 3 cells per radius:        119.9 vs 119.8 (+0.1 %), 19.9 vs 20.3 (-2.0 %)
#   fine, ball 5 cells per radius:        121.3 vs 119.6 (+1.4 %), 20.5 vs 20.5 (0.0 %)
# Neither side is mesh-converged on its own: at `standard` the rigid ball's exit falls from 119.6 to 113.0 m/s
# as its facets go from 3 to 6 per radius, and at `fine` it stays at 119.3-121.3. Both follow how the ball's
# facets meet the gel's cells. The deformable ball also dents itself at the contacts: its mean nose pressure is
# 0.075 of its yield, so a real BB does not yield, but the one-step impacts of single lumped gel nodes do. The
# two agree within 1.6 % once the ball's cells are no larger than the gel's (standard, 5-6 per radius), or where
# the gel is at `fine`. So the preview miss above is this contact discretisation error, in both models. At
# `fine`, with the preset's own 4 per radius, the reduction holds within 3 %.
RIGID_BB_RESOLVED_PRESET = "fine"


@pytest.mark.slow
@pytest.mark.parametrize("headline", BY_NAME["rigid-bb"].headlines)
def test_rigid_ball_gives_the_deformable_balls_headline_within_3_percent_at_fine(runner, headline):
    pair = BY_NAME["rigid-bb"]
    reduced, full = (runner.run({**scene_dict(pair.base, effects), "preset": RIGID_BB_RESOLVED_PRESET})
                     for effects in (None, pair.unreduced))
    message = describe(pair, headline, reduced, full)
    print(message)
    assert decision(reduced, "rigid_projectile") is True and decision(full, "rigid_projectile") is False
    assert reduced["headline"]["exited"] and full["headline"]["exited"], message
    a, b = reduced["headline"][headline], full["headline"][headline]
    assert abs(relative_difference(a, b)) <= REL_TOL, message


# ---------------------------------------------------------------------------- time subcycling
SUBCYCLING_SCENES = {
    "7n6-quarter": N7N6_918, "bb-quarter": BB_CALIBRATION, "7n6-yaw3-half": N7N6_YAW3,
    "bb-full": {**BB_CALIBRATION, "effects": {"model_extent": "full"}},
}
# The full-model BB, forced subcycled: 77.1 vs 80.1 m/s (-3.7 %, session 11, a strict xfail then; 77.6 with the
# level-0 zone at 8 projectile radii, 78.7 = -1.7 % with every element kept at level 0: the rigid BB's exit speed
# follows the step size, which subcycling shortens by 1-2 %, 1216 vs 1191 steps); 78.0 vs 79.5 m/s (-1.9 %, a
# pass) in session 13 after a rebuild of the kernels that changed only round-off. A pair whose difference moves
# by 2 points with round-off is not shown to stay within 3 %: why the planner keeps subcycling off for full models.
SUBCYCLING_MISSES: dict[tuple[str, str], str] = {}


def _subcycling_cases():
    for name in SUBCYCLING_SCENES:
        for headline in ("exit_velocity_m_s", "max_stressed_zone_diameter_mm"):
            reason = SUBCYCLING_MISSES.get((name, headline))
            marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
            yield pytest.param(name, headline, marks=marks, id=f"{name}-{headline}")


def subcycling_runs(runner: Runner, name: str) -> tuple[dict, list[dict], list[dict]]:
    """(planner's run, subcycled runs, plain runs) of SUBCYCLING_SCENES[name]; the subcycled run is the
    planner's where it subcycles, else subcycling forced on. The BB scenes run ENSEMBLE_MEMBERS members per
    side, as the BB pairs (see there): session 28, quarter BB, the members 71.9 / 70.7 / 69.8 m/s plain (+1e-4
    apart in impact velocity) and 69.6 / 71.4 / 69.7 subcycled, so the base members alone differ by -3.2 %
    and the means by -0.8 %; the 7N6 scenes are single runs."""
    from solver.study import DEFAULT_PERTURBATION, perturbation_factors
    base = dict(SUBCYCLING_SCENES[name])
    forced = base.pop("effects", {})
    members = ENSEMBLE_MEMBERS if base["projectile"].startswith("bb") else 1
    planned, subcycled, plain = None, [], []
    for factor in perturbation_factors(members, DEFAULT_PERTURBATION):
        member = {**base, "impact_velocity_m_s": base["impact_velocity_m_s"] * factor}
        planned_member = runner.run(scene_dict(member, forced, planner_subcycling=True))
        planned = planned if planned is not None else planned_member
        subcycled.append(planned_member if decision(planned_member, "time_subcycling")
                         else runner.run(scene_dict(member, {**forced, "time_subcycling": True})))
        plain.append(runner.run(scene_dict(member, {**forced, "time_subcycling": False})))
    return planned, subcycled, plain


def mean_headline(runs: list[dict], headline: str) -> float:
    return sum(r["headline"][headline] for r in runs) / len(runs)


@pytest.mark.parametrize("name, headline", list(_subcycling_cases()))
def test_time_subcycling_keeps_the_headline_within_3_percent_and_updates_fewer_elements(runner, name, headline):
    planned, subcycled, plain = subcycling_runs(runner, name)
    # the planner subcycles quarter and half models of rigid projectiles and leaves full models plain
    assert decision(planned, "time_subcycling") is (planned["model"]["extent"] in ("quarter", "half")
                                                    and planned["model"]["rigid_projectile"])
    assert all(decision(r, "time_subcycling") for r in subcycled)
    assert not any(decision(r, "time_subcycling") for r in plain)
    a, b = mean_headline(subcycled, headline), mean_headline(plain, headline)
    work_ratio, wall_ratio = cost_ratios(subcycled[0], plain[0])
    members = (f"; members {' / '.join(str(r['headline'][headline]) for r in subcycled)} vs "
               f"{' / '.join(str(r['headline'][headline]) for r in plain)}" if len(plain) > 1 else "")
    message = (f"time subcycling ({name}): {headline} {a:.2f} vs {b:.2f} ({100 * relative_difference(a, b):+.1f} %"
               f"{members}); element updates {work_ratio:.3f}, time loop {wall_ratio:.2f}")
    print(message)
    assert work_ratio < 0.9, message
    assert abs(relative_difference(a, b)) <= REL_TOL, message


# ---------------------------------------------------------------------------- effects kept
@pytest.mark.xfail(strict=True, reason=SHOCK_EOS_KEPT_MISS)
def test_shock_eos_is_kept_at_the_calibration_speed_where_it_changes_the_exit_velocity(runner):
    # on ENSEMBLE_MEMBERS-member means, as the BB pairs: one member's exit velocity moves by 1-3 %
    # with a 1e-4 nudge of the impact velocity, as much as the effect measured
    from solver.study import DEFAULT_PERTURBATION, perturbation_factors
    linear_runs, planned_runs = [], []
    for factor in perturbation_factors(ENSEMBLE_MEMBERS, DEFAULT_PERTURBATION):
        base = {**BB_CALIBRATION, "impact_velocity_m_s": BB_CALIBRATION["impact_velocity_m_s"] * factor}
        planned_runs.append(runner.run(scene_dict(base)))
        linear_runs.append(runner.run(scene_dict(base, {"shock_eos": False})))
    assert all(decision(r, "shock_eos") is True for r in planned_runs)
    a_members = [r["headline"]["exit_velocity_m_s"] for r in linear_runs]
    b_members = [r["headline"]["exit_velocity_m_s"] for r in planned_runs]
    a, b = sum(a_members) / len(a_members), sum(b_members) / len(b_members)
    message = (f"BB 179.8 m/s exit velocity, means of {ENSEMBLE_MEMBERS} members: linear EOS {a:.2f} vs shock EOS "
               f"(planner) {b:.2f} ({100 * (a - b) / b:+.1f} %), members {a_members} vs {b_members}")
    print(message)
    assert abs(a - b) / b > REL_TOL, message


def test_vmax_is_kept_deformable_because_it_mushrooms(runner):
    planned = runner.run(scene_dict(VMAX_30US))
    rigid = runner.run(scene_dict(VMAX_30US, {"rigid_projectile": True}))
    assert planned["model"]["rigid_projectile"] is False and rigid["model"]["rigid_projectile"] is True
    area = planned["headline"]["frontal_area_ratio"]
    check = rigid["headline"]["rigid_check"]
    message = (f"V-MAX 918 m/s after 30 us: frontal area ratio {area} deformable vs 1 (rigid, by construction); "
               f"forced rigid: peak mean nose pressure {check['peak_mean_pressure_MPa']} MPa = {check['ratio']} x "
               f"the {check['material']} yield; depth {planned['headline']['max_depth_mm']} vs "
               f"{rigid['headline']['max_depth_mm']} mm")
    print(message)
    assert "frontal_area_ratio" not in rigid["headline"]
    assert area > 1.5, message                    # issue #3: a mushroomed V-MAX presents >= 1.5x
    assert check["holds"] is False, message       # the rigid run's own check flags the assumption


def test_a_forced_quarter_model_cannot_yaw(runner):
    half = runner.run(scene_dict(N7N6_YAW3))                      # the planner's half model
    quarter = runner.run(scene_dict(N7N6_YAW3, {"model_extent": "quarter"}))
    assert half["model"]["extent"] == "half" and quarter["model"]["extent"] == "quarter"
    grow_half, grow_quarter = yaw_growth_deg(half), yaw_growth_deg(quarter)
    message = (f"7N6 3° yaw, 40 mm: yaw grows by {grow_half:.2f}° in the half model, {grow_quarter:.2f}° in a "
               f"forced quarter model; exit velocity {half['headline']['exit_velocity_m_s']} vs "
               f"{quarter['headline']['exit_velocity_m_s']} m/s")
    print(message)
    assert grow_quarter < 0.01, message
    assert grow_half > 1.0, message
