"""Landing page (OGC), conformance, and a health check."""
from __future__ import annotations

from fastapi import APIRouter, Depends
from fastapi.responses import JSONResponse
from sqlalchemy import Engine

from app import queue
from app.auth import current_owner
from app.deps import get_engine, get_settings
from app.settings import Settings

router = APIRouter(tags=["service"])

CONFORMANCE = [
    "http://www.opengis.net/spec/ogcapi-processes-1/1.0/conf/core",
    "http://www.opengis.net/spec/ogcapi-processes-1/1.0/conf/json",
    "http://www.opengis.net/spec/ogcapi-processes-1/1.0/conf/oas30",
    "http://www.opengis.net/spec/ogcapi-processes-1/1.0/conf/job-list",
    "http://www.opengis.net/spec/ogcapi-processes-1/1.0/conf/dismiss",
]


def landing() -> dict:
    return {
        "title": "woundsim",
        "description": "3D explicit FE simulation of bullets penetrating ballistic gelatin (OGC API – Processes)",
        "links": [
            {"href": "/api", "rel": "self", "type": "application/json", "title": "this document"},
            {"href": "/openapi.json", "rel": "service-desc", "type": "application/vnd.oai.openapi+json;version=3.0"},
            {"href": "/docs", "rel": "service-doc", "type": "text/html", "title": "interactive API docs"},
            {"href": "/conformance", "rel": "http://www.opengis.net/def/rel/ogc/1.0/conformance",
             "type": "application/json"},
            {"href": "/processes", "rel": "http://www.opengis.net/def/rel/ogc/1.0/processes", "type": "application/json"},
            {"href": "/jobs", "rel": "http://www.opengis.net/def/rel/ogc/1.0/job-list", "type": "application/json"},
            {"href": "/bullets", "rel": "data", "type": "application/json", "title": "projectile library"},
        ],
    }


@router.get("/api", summary="landing page")
def get_landing(owner: str = Depends(current_owner)) -> dict:
    return landing()


@router.get("/conformance", summary="OGC conformance classes")
def get_conformance(owner: str = Depends(current_owner)) -> dict:
    return {"conformsTo": CONFORMANCE}


@router.get("/health", summary="database reachable, and the workers that sent a heartbeat lately")
def health(owner: str = Depends(current_owner), engine: Engine = Depends(get_engine),
           settings: Settings = Depends(get_settings)):
    live = queue.live_workers(engine, within_s=max(3 * settings.lease_s, 10.0))
    _, queued = queue.list_jobs(engine, None, ["accepted"], limit=1)
    _, running = queue.list_jobs(engine, None, ["running"], limit=1)
    return JSONResponse({"status": "ok", "database": engine.dialect.name,
                         "workers": [{"host": w["host"], "pid": w["pid"], "processes": w["processes"],
                                      "version": w["version"]} for w in live],
                         "jobs": {"accepted": queued, "running": running}})
