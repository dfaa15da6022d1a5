"""Request and response bodies (OGC API – Processes statusInfo plus our documented additions)."""
from __future__ import annotations

import time
from datetime import datetime, timezone
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from solver.scene import Scene

PROCESS_ID = "penetration"
JobStatus = Literal["accepted", "running", "successful", "failed", "dismissed"]


class Link(BaseModel):
    href: str
    rel: str
    type: str | None = None
    title: str | None = None


class Execute(BaseModel):
    """OGC execute request: the scene's fields are the process inputs."""
    model_config = ConfigDict(extra="forbid")
    inputs: Scene


class Failure(BaseModel):
    kind: Literal["case", "system"] = Field(description="'case': the case itself cannot be simulated (retrying "
                                                        "the same scene will not help); 'system': the service failed")
    message: str


class StatusInfo(BaseModel):
    jobID: str
    processID: str
    type: Literal["process"] = "process"
    status: JobStatus
    message: str | None = None
    created: datetime
    started: datetime | None = None
    finished: datetime | None = None
    updated: datetime
    progress: int = Field(ge=0, le=100)
    eta_s: float | None = Field(None, description="seconds until the case should finish: the solver's own "
                                                  "estimate while running; the predicted run time while queued "
                                                  "(queue wait not included)")
    queue_position: int | None = Field(None, description="queued cases ahead of this one")
    attempts: int
    max_attempts: int
    cancel_requested: bool
    preset: str | None = None
    predicted: dict[str, Any] | None = Field(None, description="the estimate at the case's preset at submission")
    effects: Any = Field(None, description="the physics effects chosen for the case (final once it has run)")
    run: dict[str, Any] | None = Field(None, description="latest solver progress: sim_time_ms, steps, depth_mm, "
                                                        "speed_m_s, eta_s")
    failure: Failure | None = None
    inputs: dict[str, Any] | None = Field(None, description="the scene as validated (single-job view only)")
    links: list[Link] = []


class JobList(BaseModel):
    jobs: list[StatusInfo]
    numberMatched: int
    numberReturned: int
    links: list[Link]


class FileInfo(BaseModel):
    model_config = ConfigDict(extra="allow")
    name: str
    href: str
    type: str
    size: int
    role: str


class Results(BaseModel):
    model_config = ConfigDict(extra="allow")
    jobID: str
    headline: dict[str, Any] = {}
    histories: dict[str, Any] = {}
    effects: Any = None
    timings: dict[str, Any] = {}
    files: list[FileInfo]
    links: list[Link]


def _ts(value: float | None) -> datetime | None:
    return None if value is None else datetime.fromtimestamp(value, tz=timezone.utc)


def file_role(name: str) -> str:
    if name.endswith(".vtkhdf"):
        return "result"
    if name == "summary.json":
        return "summary"
    if name.endswith("manifest.json"):
        return "manifest"
    if name.endswith(".vtp"):
        return "surface"
    if name.startswith("plots/"):
        return "plot"
    return "file"


def status_info(job: dict, *, detail: bool = False, queue_position: int | None = None) -> StatusInfo:
    jid = job["id"]
    estimate = job.get("estimate") or {}
    preset = (job.get("inputs") or {}).get("preset")
    predicted = (estimate.get("presets") or {}).get(preset) if preset else None
    info = job.get("progress_info") or None
    eta = None
    if job["status"] == "running" and info and info.get("eta_s") is not None:
        eta = max(0.0, float(info["eta_s"]) - max(0.0, time.time() - job["updated"]))
    elif job["status"] == "accepted" and predicted and predicted.get("predicted_wall_s") is not None:
        eta = float(predicted["predicted_wall_s"])
    elif job["status"] == "successful":
        eta = 0.0
    links = [Link(href=f"/jobs/{jid}", rel="self", type="application/json", title="status"),
             Link(href=f"/jobs/{jid}/events", rel="monitor", type="text/event-stream", title="progress events")]
    if job["status"] == "successful":
        links.append(Link(href=f"/jobs/{jid}/results", rel="http://www.opengis.net/def/rel/ogc/1.0/results",
                          type="application/json", title="results"))
    failure = None
    if job["status"] == "failed":
        failure = Failure(kind=job.get("failure_kind") or "system", message=job.get("error") or "failed")
    return StatusInfo(
        jobID=jid, processID=job["process_id"], status=job["status"], message=job.get("message"),
        created=_ts(job["created"]), started=_ts(job.get("started")), finished=_ts(job.get("finished")),
        updated=_ts(job["updated"]), progress=job.get("progress") or 0, eta_s=eta, queue_position=queue_position,
        attempts=job["attempts"], max_attempts=job["max_attempts"], cancel_requested=bool(job["cancel_requested"]),
        preset=preset, predicted=predicted, effects=job.get("effects_final") or estimate.get("effects"),
        run=info, failure=failure, inputs=job.get("inputs") if detail else None, links=links)
