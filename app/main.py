"""The API application: `create_app(settings)`.

Run with `woundsim serve` (API + local workers) or `uvicorn --factory app.main:create_app`.
The API process never imports numba: the solver runs only in the worker's spawned processes.
"""
from __future__ import annotations

import logging
from pathlib import Path

from fastapi import FastAPI
from fastapi.responses import JSONResponse
from fastapi.staticfiles import StaticFiles

from app import problems
from app.db import make_engine, migrate
from app.finished import FinishedAnswers
from app.problems import PROBLEM_JSON, problem_response
from app.routes import catalogue, jobs, landing, processes
from app.settings import Settings

log = logging.getLogger("woundsim.api")

WEB_DIR = Path(__file__).resolve().parent.parent / "web"
MAX_BODY_BYTES = 1 << 20     # scenes are a few kB


class BodyLimit:
    """Refuse request bodies over MAX_BODY_BYTES (declared or streamed) with 413."""

    def __init__(self, app, limit: int = MAX_BODY_BYTES):
        self.app, self.limit = app, limit

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        declared = dict(scope.get("headers") or []).get(b"content-length")
        if declared is not None and (not declared.isdigit() or int(declared) > self.limit):
            return await _too_large(scope, receive, send, self.limit)
        seen = 0

        async def limited():
            nonlocal seen
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > self.limit:
                    raise _BodyTooLarge()
            return message

        try:
            await self.app(scope, limited, send)
        except _BodyTooLarge:
            await _too_large(scope, receive, send, self.limit)


class NoSniff:
    """`X-Content-Type-Options: nosniff` on every response that does not set it itself.

    Plain ASGI, not `@app.middleware("http")`: starlette's BaseHTTPMiddleware runs every request
    through a task group and memory streams of its own, work the API's hottest reads do not need."""

    HEADER = b"x-content-type-options"

    def __init__(self, app):
        self.app = app

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)

        async def send_with_header(message):
            if message["type"] == "http.response.start":
                headers = list(message.get("headers") or [])
                if not any(name.lower() == self.HEADER for name, _ in headers):
                    headers.append((self.HEADER, b"nosniff"))
                message = {**message, "headers": headers}
            await send(message)

        await self.app(scope, receive, send_with_header)


class _BodyTooLarge(Exception):
    pass


async def _too_large(scope, receive, send, limit):
    response = problem_response(None, 413, "request too large", f"request bodies are limited to {limit} bytes")
    await response(scope, receive, send)


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or Settings.from_env()
    engine = make_engine(settings.database_url)
    migrate(engine)
    settings.results_dir.mkdir(parents=True, exist_ok=True)

    app = FastAPI(
        title="woundsim",
        version=_version(),
        summary="3D explicit finite-element simulation of bullets penetrating ballistic gelatin",
        description="Submit a case (`POST /processes/penetration/execution`), follow it (`GET /jobs/{id}`, "
                    "`GET /jobs/{id}/events`), download its results (`GET /jobs/{id}/results`). Follows OGC API – "
                    "Processes – Part 1; errors are `application/problem+json` (RFC 9457).",
        docs_url="/docs", redoc_url=None,
    )
    app.state.settings = settings
    app.state.engine = engine
    app.state.finished = FinishedAnswers()
    problems.install(app)
    for module in (landing, processes, jobs, catalogue):
        app.include_router(module.router)

    if (WEB_DIR / "index.html").is_file():
        app.mount("/", StaticFiles(directory=WEB_DIR, html=True), name="web")
    else:
        @app.get("/", include_in_schema=False)
        def _root():
            return JSONResponse(landing.landing())

    app.add_middleware(NoSniff)
    app.add_middleware(BodyLimit)
    log.info("API ready: database %s, results in %s, auth %s", engine.dialect.name, settings.results_dir,
             "on" if settings.auth_enabled else "off (loopback only)")
    return app


def _version() -> str:
    from solver import __version__
    return __version__


__all__ = ["create_app", "PROBLEM_JSON"]
