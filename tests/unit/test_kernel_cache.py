"""A run's numbers must not depend on whether its process compiled the kernels or loaded them from
numba's cache: compiled in-process they differ from the cached code in round-off (the fast-math
flags), which the contact and the stop criteria amplify (BB 20 m/s, linear EOS: 5.4 vs 5.6 mm).
solver/kernels/warmup.py compiles them in a child process instead, so every run uses cached code.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# scenes other than the warm-up's own (other blocks, extents and effects), so that a signature
# the warm-up does not reach would show up here
RUN_SCENES = """
import json, sys, tempfile
from solver.run import run_case
from solver.scene import parse_scene
NO = {"vtkhdf": False, "vtp": False, "plots": False}
scenes = %s
out, messages = [], []
for scene in scenes:
    s = run_case(parse_scene({**scene, "outputs": NO}), tempfile.mkdtemp(), threads=1,
                 progress=lambda info: messages.append(info.get("message")))
    out.append({"steps": s["timings"]["steps"], "time": s["histories"]["time_ms"],
                "speed": s["histories"]["speed_m_s"], "depth": s["histories"]["depth_mm"]})
if %s:
    from solver.verify.cases import CASES
    CASES["rigid-rotation"]()
    CASES["patch-test"]()
from solver.kernels.warmup import compiled_in_process, warmup_outcome
print("RESULT" + json.dumps({"compiled": compiled_in_process(), "outcome": warmup_outcome(), "runs": out,
                            "first_message": messages[0]}))
"""

SHORT_SCENES = [
    {"projectile": "7n6", "impact_velocity_m_s": 700, "yaw_deg": 2.0, "spin": False, "preset": "preview",
     "block": {"length_mm": 40, "width_mm": 30, "height_mm": 30}, "end_time_ms": 0.003},
    {"projectile": "vmax-5.45", "impact_velocity_m_s": 800, "preset": "preview",
     "effects": {"model_extent": "half", "time_subcycling": True},
     "block": {"length_mm": 40, "width_mm": 30, "height_mm": 30}, "end_time_ms": 0.003},
    {"projectile": {"type": "sphere", "diameter_mm": 6.0, "material": "lead"}, "impact_velocity_m_s": 300,
     "preset": "preview",
     "block": {"length_mm": 20, "width_mm": 30, "height_mm": 30}, "end_time_ms": 0.003},
]


def _run(scenes, verify: bool, env: dict | None = None, timeout: float = 600.0) -> dict:
    done = subprocess.run([sys.executable, "-c", RUN_SCENES % (repr(scenes), verify)], cwd=ROOT,
                          env={**os.environ, **(env or {})}, capture_output=True, text=True, timeout=timeout)
    assert done.returncode == 0, done.stderr[-2000:]
    line = next(l for l in done.stdout.splitlines() if l.startswith("RESULT"))
    return json.loads(line[len("RESULT"):])


def test_this_process_warmed_the_kernels_in_a_child_or_found_them_cached():
    from solver.kernels.warmup import warmup_outcome
    outcome = warmup_outcome()
    assert "loaded from the cache" in outcome, outcome


def test_runs_and_verification_cases_compile_no_kernel_in_their_own_process():
    result = _run(SHORT_SCENES, verify=True)
    assert result["compiled"] == [], (f"kernels compiled in the run's process (a signature the warm-up "
                                      f"scenes in solver/kernels/warmup.py do not reach): {result['compiled']}")
    assert all(r["steps"] > 0 for r in result["runs"])
    # a job's first progress message says what a cold start is waiting for
    assert "compiled kernels" in result["first_message"], result["first_message"]


@pytest.mark.slow
def test_a_cold_cache_gives_the_same_numbers_as_a_warm_one(tmp_path):
    """On a cold cache: the warm-up reaches every signature of other scenes and the verification
    cases (the default-suite test above only sees what its cache holds, which an earlier process may
    have added by compiling in-process), and the first process (which warms the cache) agrees
    bitwise with a later one. Before the warm-up child, the BB at 20 m/s with the linear EOS stopped
    at 5.4 mm in the compiling process and at 5.6 mm in later ones (speed at 0.56 ms 3.93 vs 4.57 m/s)."""
    scene = [{"projectile": "bb-4.5", "impact_velocity_m_s": 20, "preset": "preview",
              "effects": {"shock_eos": False}, "block": {"length_mm": 20, "width_mm": 40, "height_mm": 40}}]
    env = {"WOUNDSIM_NUMBA_CACHE": str(tmp_path / "cache")}
    cold = _run(scene, verify=False, env=env, timeout=1500.0)
    assert "warm-up child" in cold["outcome"] and cold["compiled"] == []
    others = _run(SHORT_SCENES, verify=True, env=env)
    assert others["outcome"] == "kernels loaded from the cache"
    assert others["compiled"] == [], f"signatures the warm-up does not reach: {others['compiled']}"
    warm = _run(scene, verify=False, env=env)
    assert warm["compiled"] == [] and cold["runs"] == warm["runs"]


def test_cache_folder_follows_the_sources_their_folder_and_their_times(tmp_path):
    """numba files its cache under a hash of the source folder's path and drops an entry whose file's
    time or size changed, so the warm-up's marker must be new for another checkout of the same sources
    and for a rewritten file: else that process finds the marker and still compiles in-process."""
    import shutil

    from solver.kernels import SOLVER_DIR, source_hash
    copy = tmp_path / "solver"
    shutil.copytree(SOLVER_DIR, copy, ignore=shutil.ignore_patterns("__pycache__"))   # times kept
    assert source_hash(copy) != source_hash(SOLVER_DIR)
    first = source_hash(copy)
    assert source_hash(copy) == first
    rewritten = copy / "kernels" / "cycle.py"
    stat = rewritten.stat()
    os.utime(rewritten, ns=(stat.st_atime_ns, stat.st_mtime_ns + 10 ** 9))       # same text, new time
    assert source_hash(copy) != first
    os.utime(rewritten, ns=(stat.st_atime_ns, stat.st_mtime_ns))
    assert source_hash(copy) == first


# solver modules the kernel sources import that contribute nothing compiled: their values are packed into
# arrays at run time (materials' parameters, the hex's face table for the contact's face list). The warm-up
# (kernels/warmup.py) is not scanned: it imports the cases it runs (solver.run, solver.bench, ...) to compile
# the kernels
NOT_COMPILED_FROM = {"solver.reference.materials", "solver.mesh.hexmesh"}


def test_every_solver_module_the_kernels_import_is_in_the_cache_hash():
    """The cache folder's hash must cover every file a kernel compiles from: numba keys a cached kernel on
    its own file only, so a jitted callee from a file left out of the hash (solver/cycle_step.py, which
    subcycle.py compiles, was, sessions 28-29) could change while the cached callers kept its old code."""
    import ast

    from solver.kernels import SOLVER_DIR, kernel_sources
    sources = {path.resolve() for path in kernel_sources(SOLVER_DIR)}
    missing = set()
    for path in sources:
        if path == (SOLVER_DIR / "kernels" / "warmup.py").resolve():
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([node.module] if isinstance(node, ast.ImportFrom) and node.module else
                     [a.name for a in node.names] if isinstance(node, ast.Import) else [])
            for name in names:
                if not name.startswith("solver.") or name in NOT_COMPILED_FROM:
                    continue
                module = SOLVER_DIR.parent.joinpath(*name.split("."))
                file = module.with_suffix(".py") if module.with_suffix(".py").exists() else module / "__init__.py"
                if file.resolve() not in sources:
                    missing.add(name)
    assert not missing, f"kernel sources import {sorted(missing)}, which the cache hash leaves out"
