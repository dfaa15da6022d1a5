"""The verification cases of `woundsim verify` (issue #2), each one a test.

Targets and tolerances come from the issue and the cited sources (solver_anchors.md §5,
physics_reference.md §5b/§6); they are written in solver/verify/cases.py beside each case.
"""
import pytest

from solver.verify.cases import CASES, run_case


@pytest.mark.parametrize("case", list(CASES))
def test_verification_case(case):
    results = run_case(case)
    assert results, f"{case} returned no result"
    failures = [f"{r.name}: measured {r.measured:.6g} {r.unit}, target {r.target:.6g}, "
                f"tolerance {r.tolerance:g}{'' if r.absolute else ' (relative)'} — {r.detail}"
                for r in results if not r.passed]
    assert not failures, "\n".join(failures)
