"""The researcher's path through the browser: fill the form, see the estimate and the field errors,
submit, watch the progress to 100 %, read the plots and the 3D view, compare two cases.

Runs against the real API and a real worker (spawned solver processes); the solver processes run
`synthetic_case.run_case`, which writes the browser files with the solver's own writers
(`test_real_solver.py` does the same with `solver.run.run_case` once that exists).
"""
from __future__ import annotations

import time

import httpx


RESULT_TIMEOUT_MS = 120_000


def wait_successful(base: str, job_id: str, timeout: float = 120.0) -> dict:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        job = httpx.get(f"{base}/jobs/{job_id}").json()
        if job["status"] in ("successful", "failed", "dismissed"):
            assert job["status"] == "successful", job
            return job
        time.sleep(0.3)
    raise AssertionError(f"job {job_id} did not finish in {timeout} s")


def fill_new_case(page, base: str, bullet: str, velocity: str):
    page.goto(f"{base}/index.html")
    page.wait_for_selector(f'input[name="projectile"][value="{bullet}"]', state="attached")
    page.locator(f'label[for="bullet-{bullet}"]').click()
    page.fill("#impact_velocity_m_s", velocity)
    page.wait_for_function("() => document.getElementById('est-time').textContent.trim() !== '–'")


def test_submit_follow_results_and_compare(page, service, artifacts):
    watch = page.watch

    # ---- the form and its estimate
    fill_new_case(page, service, "7n6", "918")
    est = page.text_content("#est-time")
    assert any(u in est for u in ("s", "min", "h")), est
    assert page.text_content("#preset-standard-est").strip() not in ("", "–")
    # what the chosen preset cannot tell, before the run: at preview the gel is not where it was calibrated
    assert page.locator("#est-cautions [data-code]").count() == 0          # standard, no yaw: nothing to say
    page.check("#preset-preview")
    page.wait_for_selector('#est-cautions [data-code="gel_calibrated_at_standard"]', timeout=20_000)
    page.check("#preset-standard")
    page.wait_for_function("() => !document.querySelector('#est-cautions [data-code]')", timeout=20_000)
    assert page.locator("#effects table tbody tr").count() >= 5          # planner's choices, with reasons
    page.screenshot(path=artifacts / "01_new_case.png", full_page=True)

    # ---- an invalid value is explained next to its field (from the API's problem+json)
    page.fill("#block\\.width_mm", "5")
    err = page.locator('[data-error-for="block.width_mm"]')
    err.wait_for(state="visible")
    page.wait_for_function("() => document.querySelector('[data-error-for=\"block.width_mm\"]').textContent.includes('10')")
    assert page.get_attribute("#block\\.width_mm", "aria-invalid") == "true"
    page.locator('[data-field="block.width_mm"]').screenshot(path=artifacts / "02_field_error.png")
    page.screenshot(path=artifacts / "02_new_case_invalid.png")
    page.fill("#block\\.width_mm", "150")
    page.wait_for_function("() => document.querySelector('[data-error-for=\"block.width_mm\"]').textContent === ''")

    # ---- keyboard: the preset radios and the submit button are reachable and operable
    page.focus("#preset-preview")
    page.keyboard.press("ArrowRight")                                   # preview → standard
    assert page.is_checked("#preset-standard")
    page.fill("#title", "7N6 at 918 m/s")

    # ---- submit, then watch the progress live
    page.focus("#submit")
    page.keyboard.press("Enter")
    page.wait_for_url("**/case.html?id=*")
    job_a = page.url.split("id=")[1]
    page.wait_for_selector(".run-panel", timeout=20_000)
    page.wait_for_function("() => (window.woundsim.progress || []).some(p => p > 0 && p < 100)", timeout=60_000)
    page.screenshot(path=artifacts / "03_case_running.png")
    page.wait_for_selector("#headline .metric", timeout=RESULT_TIMEOUT_MS)
    progress = page.evaluate("window.woundsim.progress")
    assert max(progress) == 100, progress
    assert any(0 < p < 100 for p in progress), f"no intermediate progress seen: {progress}"
    assert progress == sorted(progress), f"progress went backwards: {progress}"

    # ---- the result page: headline numbers, four plots, sections, 3D
    page.wait_for_function("() => window.woundsim.ready === true", timeout=60_000)
    labels = page.locator("#headline .metric .label").all_text_contents()
    assert labels[0] in ("Exit velocity", "Depth of penetration"), labels
    # a rigid bullet whose own check failed is flagged above the numbers (the synthetic 918 m/s case fails it)
    caution = page.text_content("#rigid-check")
    assert "did not hold" in caution and "390 MPa" in caution and "steel-1006" in caution, caution
    # and what its preset cannot tell (the synthetic 7N6 tumbles; standard: not mesh-converged)
    accuracy = page.text_content("#accuracy-cautions")
    assert "not mesh-converged" in accuracy and "216.7 m/s at standard" in accuracy, accuracy
    assert "Widest stressed zone" in labels
    for name in ("depth", "stressed_zone", "velocity_yaw", "energy_deposit"):
        card = page.locator(f'[data-plot="{name}"]')
        assert card.locator("canvas").count() >= 1, f"plot {name} has no canvas"
        assert card.locator(".plot-empty").count() == 0, f"plot {name} is empty"
        axis_labels = card.locator(".u-label").all_text_contents()  # legend entries exist
        assert axis_labels, name
    # axes carry units: the charts are given "[unit]" labels (drawn on the canvas; checked in the spec)
    specs = page.evaluate("""() => [...document.querySelectorAll('[data-plot]')].map(c => c.querySelector('.u-wrap') ? 1 : 0)""")
    assert sum(specs) == 4
    assert page.locator("#sections canvas").count() >= 3
    stats = page.evaluate("window.woundsim.viewer.pixelStats()")
    assert stats["nonBackground"] > 0.05, f"3D view looks blank: {stats}"
    assert stats["colours"] > 20, f"3D view has hardly any colours: {stats}"
    page.locator("#viewer-card").screenshot(path=artifacts / "05_viewer.png")
    # the time slider changes the snapshot
    before = page.text_content("#time-out")
    page.focus("#time-slider")
    page.keyboard.press("End")
    page.wait_for_function(f"() => document.getElementById('time-out').textContent !== {before!r}")
    page.wait_for_function("() => document.querySelector('.viewer-status').textContent.startsWith('t =')")
    page.select_option("#view-mode", "whole")
    page.wait_for_timeout(300)
    page.locator("#viewer-card").screenshot(path=artifacts / "05_viewer_whole.png")
    page.select_option("#view-mode", "cut")
    assert page.locator("#downloads a[href$='result.vtkhdf']").count() == 1
    assert page.locator("#downloads a[href$='.svg']").count() >= 4
    page.evaluate("window.scrollTo(0, 0)")
    page.screenshot(path=artifacts / "04_case_result.png", full_page=True)

    # ---- a second case (V-MAX) through the API, then compare the two
    r = httpx.post(f"{service}/processes/penetration/execution",
                   json={"inputs": {"projectile": "vmax-5.45", "impact_velocity_m_s": 918, "title": "V-MAX at 918 m/s"}})
    assert r.status_code == 201, r.text
    job_b = r.json()["jobID"]
    wait_successful(service, job_b)

    page.goto(f"{service}/cases.html")
    page.wait_for_selector(f'tr[data-job="{job_b}"] .badge.successful')
    page.wait_for_selector(f'tr[data-job="{job_a}"] .badge.successful')
    page.locator(f'tr[data-job="{job_a}"] input[type=checkbox]').check()
    page.locator(f'tr[data-job="{job_b}"] input[type=checkbox]').check()
    page.screenshot(path=artifacts / "06_cases.png")
    page.select_option("#f-status", "failed")
    page.wait_for_selector("td.empty")
    page.select_option("#f-status", "")
    page.wait_for_selector(f'tr[data-job="{job_a}"]')
    page.click("#compare-selected")
    page.wait_for_url("**/compare.html?ids=*")
    page.wait_for_function("() => window.woundsim.ready === true && document.querySelectorAll('[data-plot]').length >= 5")
    assert page.locator("#cmp-title").is_visible()
    assert page.locator("#cmp-table tbody tr").count() == 2
    page.screenshot(path=artifacts / "07_compare.png", full_page=True)
    for name in ("depth", "stressed_zone", "speed", "yaw", "energy_deposit"):
        legend = page.locator(f'[data-plot="{name}"] .u-legend .u-series').count()
        assert legend >= 2, f"compare plot {name}: expected 2 cases in the legend, found {legend}"

    assert not watch.outside(), f"requests left the server: {watch.outside()}"
    assert not watch.errors, watch.errors


def test_case_error_and_cancel_are_explained(page, service, artifacts):
    # a case the solver refuses: the message says what to change
    r = httpx.post(f"{service}/processes/penetration/execution",
                   json={"inputs": {"projectile": "7n6", "title": "fail=case dt=0.01 chunks=2"}})
    job = r.json()["jobID"]
    page.goto(f"{service}/case.html?id={job}")
    page.wait_for_selector(".notice.failed", timeout=60_000)
    text = page.text_content(".notice.failed")
    assert "could not be simulated" in text and "block.width_mm" in text
    page.screenshot(path=artifacts / "08_case_failed.png")

    # a slow case cancelled from its page
    r = httpx.post(f"{service}/processes/penetration/execution",
                   json={"inputs": {"projectile": "vmax-5.45", "title": "dt=0.5 chunks=60"}})
    job = r.json()["jobID"]
    page.goto(f"{service}/case.html?id={job}")
    page.wait_for_selector("#cancel")
    page.on("dialog", lambda d: d.accept())
    page.click("#cancel")
    page.wait_for_selector(".notice.dismissed", timeout=60_000)
    page.screenshot(path=artifacts / "09_case_cancelled.png")
    assert not page.watch.errors, page.watch.errors
