"""No page loads anything from outside the server: every request of every page goes to localhost, every
library is a vendored file, and each page carries a Content-Security-Policy that forbids other origins."""
from __future__ import annotations

import re
import time
from pathlib import Path

import httpx

WEB = Path(__file__).resolve().parents[2] / "web"
# URLs that appear in our own sources but are never fetched (XML namespaces)
NOT_FETCHED = ("http://www.w3.org/2000/svg", "http://www.w3.org/1999/xlink")


def _finished_case(base: str) -> str:
    r = httpx.post(f"{base}/processes/penetration/execution",
                   json={"inputs": {"projectile": "bb-4.5", "impact_velocity_m_s": 180,
                                    "block": {"length_mm": 100, "width_mm": 60, "height_mm": 60},
                                    "title": "dt=0.01 chunks=2"}})
    assert r.status_code == 201, r.text
    job = r.json()["jobID"]
    deadline = time.monotonic() + 90
    while httpx.get(f"{base}/jobs/{job}").json()["status"] != "successful":
        assert time.monotonic() < deadline, "the case did not finish"
        time.sleep(0.3)
    return job


def test_every_request_of_every_page_stays_on_the_server(page, service, artifacts):
    job = _finished_case(service)
    pages = ["index.html", "cases.html", f"case.html?id={job}", f"compare.html?ids={job}", ""]
    for path in pages:
        page.goto(f"{service}/{path}")
        page.wait_for_load_state("networkidle")
        if path.startswith("case.html"):
            page.wait_for_function("() => window.woundsim && window.woundsim.ready === true", timeout=60_000)
    assert page.watch.requests, "no requests were recorded"
    assert not page.watch.outside(), f"requests to other hosts: {page.watch.outside()}"
    assert not page.watch.errors, page.watch.errors


def test_pages_forbid_other_origins_and_sources_name_none():
    for html in WEB.glob("*.html"):
        text = html.read_text()
        csp = re.search(r'http-equiv="Content-Security-Policy" content="([^"]+)"', text)
        assert csp, f"{html.name} has no Content-Security-Policy"
        policy = csp.group(1)
        assert "default-src 'self'" in policy and "connect-src 'self'" in policy and "script-src 'self'" in policy
        assert "http" not in policy, f"{html.name}: the policy allows another origin"
        for src in re.findall(r'(?:src|href)="([^"]+)"', text):
            assert not re.match(r"^(https?:)?//", src), f"{html.name} loads {src} from outside"
    for f in [*WEB.glob("js/*.js"), *WEB.glob("css/*.css")]:
        for url in re.findall(r"https?://[^\s\"'`)]+", f.read_text()):
            assert url.startswith(NOT_FETCHED), f"{f.relative_to(WEB)} names {url}"
    vendored = {p.relative_to(WEB).as_posix() for p in (WEB / "vendor").rglob("*") if p.is_file()}
    for needed in ("vendor/uplot/uPlot.iife.min.js", "vendor/uplot/LICENSE", "vendor/vtk.js/vtk.js",
                   "vendor/vtk.js/LICENSE", "vendor/README.md"):
        assert needed in vendored, f"{needed} is not vendored"
