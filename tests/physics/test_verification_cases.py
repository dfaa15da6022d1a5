"""The verification cases of `woundsim verify` (issue #2), each one a test.

Targets and tolerances come from the issue and the cited sources (solver_anchors.md §5,
physics_reference.md §5b/§6); they are written in solver/verify/cases.py beside each case.
"""
import pytest

from solver.verify.cases import CASES, SLOW_CASES, run_case


def _marked(case):
    # the validation shots against gelatin (solver/verify/validation.py) take minutes each
    return pytest.param(case, marks=pytest.mark.slow) if case in SLOW_CASES else case


@pytest.mark.parametrize("case", [_marked(c) for c in CASES])
def test_verification_case(case):
    results = run_case(case)
    assert results, f"{case} returned no result"
    failures = [f"{r.quantity}: measured {r.measured:.6g} {r.unit}, target {r.target:.6g}, "
                f"tolerance {r.tolerance:g}{'' if r.absolute else ' (relative)'} — {r.detail}"
                for r in results if not r.passed]
    assert not failures, "\n".join(failures)


def test_verify_cli_json_lists_every_case():
    import json
    import subprocess
    import sys
    proc = subprocess.run([sys.executable, "-m", "woundsim", "verify", "--case", "patch-test", "--case",
                           "rigid-rotation", "--json"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    rows = json.loads(proc.stdout)
    assert {r["name"] for r in rows} == {"patch-test", "rigid-rotation"}
    for r in rows:
        assert set(r) >= {"name", "measured", "target", "tolerance", "unit", "pass", "wall_s"}
        assert r["pass"] is True


def test_bench_kernel_json_keys():
    import json
    import subprocess
    import sys
    proc = subprocess.run([sys.executable, "-m", "woundsim", "bench", "kernel", "--elements", "2000", "--threads", "1",
                           "--runs", "1", "--json"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    d = json.loads(proc.stdout)
    assert set(d) >= {"ns_per_element_cycle", "elements", "threads", "compile_s", "bytes_per_element"}
    assert d["threads"] == 1 and d["elements"] > 1000 and d["bytes_per_element"] < 1024
