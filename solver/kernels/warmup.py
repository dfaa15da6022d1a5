"""Compile the kernels in a child process, so that every run executes code loaded from numba's cache.

Why: numba's cache stores a function's object code as MCJIT emitted it for that function's own
library, but a process that compiles the kernels runs them through the libraries it built on the
way (callees and parfor bodies compiled and linked separately). With the fast-math flags that
let LLVM reassociate and contract (FASTMATH in solver/kernels/hex8.py) the two differ in
round-off: measured 2e-11 relative in the element forces of one element pass (2 056 elements,
random velocities), 1e-12 in the pressures; without `reassoc` and `contract` they are bitwise
equal. Round-off is amplified by the contact and the stop criteria: the linear-EOS BB at
20 m/s stopped at 5.4 mm (0.437 ms) in every process that compiled the kernels and at 5.6 mm in
every process that loaded them, and a subcycled 7N6 preview took 1 412 instead of 1 420 steps
to 0.3 ms. Results must not depend on whether a process happened to find the cache warm, so the
first process to need the kernels compiles them in a child (this module's `main`, a handful of
tiny scenes that reach every kernel signature) and then loads them from the cache like every
later process does.

`ensure_kernels_cached()` runs once per process, at the import of solver.kernels: a marker file
in the cache folder (named after the numba version and the CPU) says the warm-up has been done
for these sources; a lock file serialises concurrent first starts (two workers). The child
marks itself with WOUNDSIM_KERNEL_WARMUP_CHILD; WOUNDSIM_KERNEL_WARMUP=0 turns the whole thing
off (then a compiling process's results can differ from a cached one's in round-off).
`compiled_in_process()` names the kernels a process compiled itself (no cache entry: a warm-up
that missed a signature, or the warm-up off or failed); run_case records it in the result's
provenance, and tests/unit/test_kernel_cache.py asserts that it stays empty.
"""
from __future__ import annotations

import fcntl
import json
import os
import subprocess
import sys
import time
from pathlib import Path

CHILD_ENV = "WOUNDSIM_KERNEL_WARMUP_CHILD"
SWITCH_ENV = "WOUNDSIM_KERNEL_WARMUP"
TIMEOUT_S = 1800.0          # a cold compile takes 2-3 min on the 2-core CI machine
_outcome: str | None = None    # what ensure_kernels_cached did in this process


def _marker(cache_dir: Path) -> Path:
    import numba
    import llvmlite.binding as ll
    return cache_dir / f"warmup-numba{numba.__version__}-{ll.get_host_cpu_name()}.json"


def ensure_kernels_cached(cache_dir: Path) -> str:
    """Make sure the kernels are in numba's cache (compiling them in a child if they are not);
    returns what was done, also kept for `warmup_outcome()`."""
    global _outcome
    if _outcome is None:
        if os.environ.get(CHILD_ENV) == "1":
            _outcome = "this process is the warm-up child"
        elif os.environ.get(SWITCH_ENV, "1") == "0":
            _outcome = f"warm-up off ({SWITCH_ENV}=0): kernels compile in this process"
        else:
            _outcome = _warm(Path(cache_dir))
    return _outcome


def warmup_outcome() -> str:
    return _outcome or "not checked"


def _warm(cache_dir: Path) -> str:
    marker = _marker(cache_dir)
    if marker.exists():
        return "kernels loaded from the cache"
    cache_dir.mkdir(parents=True, exist_ok=True)
    with open(cache_dir / "warmup.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)        # a second first-start waits for the first one's child
        if marker.exists():
            return "kernels loaded from the cache (compiled by a concurrent process)"
        started = time.perf_counter()
        print(f"woundsim: compiling the numba kernels in a child process (once per source version, "
              f"2-3 min on 2 cores) into {cache_dir}", file=sys.stderr, flush=True)
        env = {**os.environ, CHILD_ENV: "1"}
        root = str(Path(__file__).resolve().parents[2])
        env["PYTHONPATH"] = os.pathsep.join(filter(None, (root, os.environ.get("PYTHONPATH"))))
        try:
            done = subprocess.run([sys.executable, "-m", "solver.kernels.warmup", str(marker)], env=env,
                                  capture_output=True, text=True, timeout=TIMEOUT_S)
        except (OSError, subprocess.SubprocessError) as exc:
            return f"warm-up child failed ({exc}): kernels compile in this process"
        if done.returncode != 0 or not marker.exists():
            tail = (done.stderr or done.stdout).strip().splitlines()[-3:]
            print("woundsim: kernel warm-up failed, compiling in this process:\n  " + "\n  ".join(tail),
                  file=sys.stderr, flush=True)
            return f"warm-up child failed (exit {done.returncode}): kernels compile in this process"
        return f"kernels compiled by a warm-up child in {time.perf_counter() - started:.0f} s, loaded from the cache"


def compiled_in_process() -> list[str]:
    """Kernels this process compiled itself instead of loading them from the cache."""
    from numba.core.registry import CPUDispatcher
    names = []
    for module_name, module in list(sys.modules.items()):
        if not module_name.startswith("solver.") or module is None:
            continue
        for name, obj in list(vars(module).items()):
            if (isinstance(obj, CPUDispatcher) and obj.__module__ == module_name
                    and sum(obj.stats.cache_misses.values()) > 0):
                names.append(f"{module_name}.{name}")
    return sorted(set(names))


# ------------------------------------------------------------------------------ the child
# Tiny scenes that reach every kernel and every signature a run uses: a yawed 7N6 (rigid, as the
# planner makes it; full model, time subcycling), a V-MAX (deformable: selective-reduced metal, tied
# parts, erosion and shedding; quarter model), a rigid BB, the verification rigid rotation and patch test
# (element and node pass called directly, the element-volume kernel) and the kernel benchmark's contact-free block.
WARMUP_SCENES = (
    {"projectile": "7n6", "impact_velocity_m_s": 918, "yaw_deg": 1.5, "preset": "preview",
     "block": {"length_mm": 30, "width_mm": 20, "height_mm": 20}, "end_time_ms": 0.004,
     "effects": {"time_subcycling": True}},
    {"projectile": "vmax-5.45", "impact_velocity_m_s": 918, "preset": "preview",
     "block": {"length_mm": 30, "width_mm": 20, "height_mm": 20}, "end_time_ms": 0.004},
    {"projectile": "bb-4.5", "impact_velocity_m_s": 100, "preset": "preview",
     "block": {"length_mm": 10, "width_mm": 20, "height_mm": 20}, "end_time_ms": 0.004},
)


def main(marker: str) -> int:
    import tempfile

    from solver.run import run_case
    from solver.scene import parse_scene
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="woundsim-warmup-") as tmp:
        for i, scene in enumerate(WARMUP_SCENES):
            run_case(parse_scene({**scene, "outputs": {"vtkhdf": False, "vtp": False, "plots": False}}),
                     Path(tmp) / f"scene{i}", threads=1)
    from solver.verify.cases import CASES
    CASES["rigid-rotation"]()
    CASES["patch-test"]()
    from solver.bench import bench_kernel
    bench_kernel(n_elements=64, threads=1, runs=1, steps=3)
    Path(marker).write_text(json.dumps({"compiled": compiled_in_process(),
                                        "seconds": round(time.perf_counter() - started, 1)}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
