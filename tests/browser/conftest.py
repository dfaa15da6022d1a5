"""Browser tests: headless Debian Chromium driven by Playwright for Python, against a real woundsim service.

Needs `apt-get install -y chromium` and `pip install -e '.[test]'` (playwright; its browsers are NOT
installed — we launch /usr/bin/chromium). Without either, every test here skips and says which is missing.
Screenshots go to $WOUNDSIM_ARTIFACTS (default tests/browser/artifacts/).
"""
from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path
from urllib.parse import urlparse

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

CHROMIUM = os.environ.get("WOUNDSIM_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run",
                 "--enable-unsafe-swiftshader"]   # WebGL on the CPU (SwiftShader) for vtk.js
VIEWPORT = {"width": 1366, "height": 768}         # a laptop screen
LOCAL_HOSTS = {"127.0.0.1", "localhost", "[::1]", "::1"}
ARTIFACTS = Path(os.environ.get("WOUNDSIM_ARTIFACTS") or HERE / "artifacts")


def _missing() -> str | None:
    try:
        import playwright  # noqa: F401
    except ImportError:
        return "playwright is not installed (pip install -e '.[test]')"
    if not (Path(CHROMIUM).exists() or shutil.which(CHROMIUM)):
        return f"no Chromium at {CHROMIUM} (apt-get install -y chromium)"
    return None


def pytest_collection_modifyitems(config, items):
    why = _missing()
    if why:
        for item in items:
            if item.path.parent == HERE:
                item.add_marker(pytest.mark.skip(reason=why))


@pytest.fixture(scope="session")
def artifacts() -> Path:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    return ARTIFACTS


@pytest.fixture(scope="module")
def service(tmp_path_factory):
    """The API + a worker with two solver processes running the synthetic case (real files, fast).

    Module scope: it patches app.estimates.estimate while it runs, which must not leak into other tests."""
    from webservice import live_service
    os.environ.setdefault("WOUNDSIM_SYNTHETIC_CHUNK_S", "0.3")
    os.environ.setdefault("WOUNDSIM_SYNTHETIC_CHUNKS", "10")
    with live_service(tmp_path_factory.mktemp("web-service"), "synthetic") as url:
        yield url


@pytest.fixture(scope="session")
def browser():
    from playwright.sync_api import sync_playwright
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield b
        b.close()


class PageWatch:
    """Every request a page makes, and every console error / uncaught exception."""

    def __init__(self, page):
        self.requests: list[str] = []
        self.errors: list[str] = []
        page.on("request", lambda r: self.requests.append(r.url))
        page.on("pageerror", lambda e: self.errors.append(f"uncaught: {e}"))
        page.on("console", self._console)

    EXPECTED = ("status of 422",)   # the form's estimate of an invalid value: the problem+json we show

    def _console(self, m):
        if m.type == "error" and not any(e in m.text for e in self.EXPECTED):
            self.errors.append(f"console.{m.type}: {m.text}")

    def outside(self) -> list[str]:
        out = []
        for url in self.requests:
            u = urlparse(url)
            if u.scheme in ("data", "blob", "about"):
                continue
            if u.hostname not in LOCAL_HOSTS:
                out.append(url)
        return out


@pytest.fixture
def page(browser):
    context = browser.new_context(viewport=VIEWPORT, device_scale_factor=1)
    pg = context.new_page()
    pg.set_default_timeout(20_000)
    pg.watch = PageWatch(pg)
    yield pg
    context.close()
