"""End to end with the real solver: the same path as test_workflow.py, but the worker's solver processes run
`solver.run.run_case` and the estimate comes from `solver.estimate`. Skips (saying what is missing) until
those exist."""
from __future__ import annotations

import pytest

from webservice import live_service, real_solver_missing

MISSING = real_solver_missing()
pytestmark = pytest.mark.skipif(MISSING is not None, reason=f"real solver not ready: {MISSING}")


@pytest.fixture(scope="module")
def real_service(tmp_path_factory):
    with live_service(tmp_path_factory.mktemp("real-service"), "real", processes=1) as url:
        yield url


# Two real cases that the solver completes in about a minute each on the CI machine: the
# calibration BB at two speeds (rigid sphere, quarter model). Full 7N6 / V-MAX shots are not
# yet stable with deformable bullets (issue #3); they stay out of this test until they are.
CASES = (("bb-4.5", "179.8"), ("bb-4.5", "260"))


def test_real_case_from_form_to_3d_and_compare(page, real_service, artifacts):
    base = real_service
    cases = []
    for bullet, velocity in CASES:
        page.goto(f"{base}/index.html")
        page.wait_for_selector(f'input[name="projectile"][value="{bullet}"]', state="attached")
        page.locator(f'label[for="bullet-{bullet}"]').click()
        page.fill("#impact_velocity_m_s", velocity)
        page.fill("#block\\.length_mm", "80")
        page.fill("#block\\.width_mm", "30")
        page.fill("#block\\.height_mm", "30")
        page.locator('label[for="preset-preview"]').click()
        page.wait_for_function("() => document.getElementById('est-time').textContent.trim() !== '–'")
        page.screenshot(path=artifacts / f"real_01_new_case_{bullet}_{velocity}.png", full_page=True)
        page.click("#submit")
        page.wait_for_url("**/case.html?id=*")
        cases.append(page.url.split("id=")[1])
        page.wait_for_selector("#headline .metric, .notice.failed", timeout=580_000)
        assert page.locator(".notice.failed").count() == 0, page.text_content(".notice.failed")
        page.wait_for_function("() => window.woundsim.ready === true", timeout=120_000)
        assert max(page.evaluate("window.woundsim.progress")) == 100
        stats = page.evaluate("window.woundsim.viewer.pixelStats()")
        assert stats["nonBackground"] > 0.05 and stats["colours"] > 20, stats
        page.evaluate("window.scrollTo(0, 0)")
        page.screenshot(path=artifacts / f"real_02_result_{bullet}_{velocity}.png", full_page=True)
    page.goto(f"{base}/compare.html?ids={','.join(cases)}")
    page.wait_for_function("() => window.woundsim.ready === true && document.querySelectorAll('[data-plot]').length >= 5")
    page.screenshot(path=artifacts / "real_03_compare.png", full_page=True)
    assert not page.watch.outside(), page.watch.outside()
