"""Jobs: list, status, server-sent progress events, cancel, results and result files."""
from __future__ import annotations

import asyncio
import time
from pathlib import Path
from typing import Annotated
from urllib.parse import urlencode

from fastapi import APIRouter, Depends, Header, Query, Request, Response
from fastapi.responses import FileResponse
from fastapi.sse import EventSourceResponse, format_sse_event
from sqlalchemy import Engine
from starlette.concurrency import run_in_threadpool

from app import queue
from app.auth import current_owner
from app.deps import JOB_ID, find_owned_job, get_engine, get_settings, owned_job
from app.problems import T_NO_SUCH_JOB, T_RESULT_NOT_READY, Problem
from app.schemas import JobList, JobStatus, Link, Results, StatusInfo, file_role, status_info
from app.settings import Settings

router = APIRouter(tags=["jobs"])

SSE_POLL_S = 0.5
SSE_KEEPALIVE_S = 15.0
SSE_MAX_STREAM_S = 3600.0       # a stream ends after this; EventSource reconnects with Last-Event-ID
FILE_HEADERS = {"X-Content-Type-Options": "nosniff",
                "Content-Security-Policy": "default-src 'none'; style-src 'unsafe-inline'; sandbox"}


@router.get("/jobs", response_model=JobList, summary="the caller's jobs, newest first")
def list_jobs(request: Request, owner: str = Depends(current_owner), engine: Engine = Depends(get_engine),
              status: Annotated[list[JobStatus] | None, Query(description="filter; repeat for several")] = None,
              processID: Annotated[str | None, Query(max_length=64)] = None,
              limit: Annotated[int, Query(ge=1, le=1000)] = 50,
              offset: Annotated[int, Query(ge=0, le=10_000_000)] = 0) -> JobList:
    rows, total = queue.list_jobs(engine, owner, status or (), processID, limit, offset)
    base = {k: v for k, v in (("processID", processID),) if v}

    def href(off: int) -> str:
        params = [("status", s) for s in (status or ())] + list(base.items()) + [("limit", limit), ("offset", off)]
        return "/jobs?" + urlencode(params)

    links = [Link(href=href(offset), rel="self", type="application/json")]
    if offset + len(rows) < total:
        links.append(Link(href=href(offset + limit), rel="next", type="application/json"))
    if offset > 0:
        links.append(Link(href=href(max(0, offset - limit)), rel="prev", type="application/json"))
    return JobList(jobs=[status_info(r) for r in rows], numberMatched=total, numberReturned=len(rows), links=links)


def _detail(engine: Engine, job: dict) -> StatusInfo:
    position = queue.queue_position(engine, job) if job["status"] == "accepted" else None
    if job["status"] == "successful":
        result = queue.get_result(engine, job["id"])
        if result is not None:
            job = {**job, "effects_final": result["summary"].get("effects")}
    return status_info(job, detail=True, queue_position=position)


def _json(body: bytes) -> Response:
    return Response(content=body, media_type="application/json")


@router.get("/jobs/{job_id}", response_model=StatusInfo, summary="status, progress, ETA, effects, failure")
async def get_job(request: Request, job_id: str = JOB_ID, owner: str = Depends(current_owner),
                  engine: Engine = Depends(get_engine)) -> Response:
    # the hot read under load: a finished job's answer from memory (app/finished.py), else its database
    # work in one worker-thread call, not one per dependency (app/README.md, load figures)
    finished, key = request.app.state.finished, ("status", job_id.lower(), owner)
    body = finished.get(key)
    if body is None:
        info = await run_in_threadpool(lambda: _detail(engine, find_owned_job(engine, job_id, owner)))
        body = info.model_dump_json(by_alias=True).encode()
        finished.put(key, info.status, body)
    return _json(body)


@router.delete("/jobs/{job_id}", response_model=StatusInfo,
               summary="cancel: a queued case is dismissed at once, a running one stops at its next chunk",
               responses={202: {"description": "cancellation requested; the worker stops the case shortly"},
                          409: {"description": "the case already finished"}})
def cancel_job(response: Response, job: dict = Depends(owned_job), owner: str = Depends(current_owner),
               engine: Engine = Depends(get_engine)) -> StatusInfo:
    if job["status"] in ("successful", "failed"):
        raise Problem(409, "job already finished", f"job {job['id']} is {job['status']}; there is nothing to cancel")
    after = queue.cancel(engine, job["id"], owner)
    if after is None:                                  # pragma: no cover - deleted between the two reads
        raise Problem(404, "no such job", type=T_NO_SUCH_JOB)
    if after["status"] in ("successful", "failed"):
        raise Problem(409, "job already finished", f"job {job['id']} is {after['status']}; there is nothing to cancel")
    response.status_code = 202 if after["status"] == "running" else 200
    return _detail(engine, after)


@router.get("/jobs/{job_id}/events", response_class=Response,
            summary="server-sent events: one 'status' event (the statusInfo) per change; ends with the job",
            responses={200: {"content": {"text/event-stream": {"schema": {"type": "string"}}},
                             "description": "event: status / id: change counter / data: the statusInfo JSON"},
                       204: {"description": "the job had already ended at the event the client last saw"}})
async def job_events(request: Request, job: dict = Depends(owned_job), engine: Engine = Depends(get_engine),
                     last_event_id: str | None = Header(None, alias="Last-Event-ID")):
    try:
        last_seen = int(last_event_id) if last_event_id is not None else -1
    except ValueError:
        last_seen = -1
    if queue.is_terminal(job["status"]) and job["seq"] == last_seen:
        return Response(status_code=204)      # EventSource stops reconnecting on 204
    job_id = job["id"]

    async def stream():
        seen, started, quiet_since = last_seen, time.monotonic(), time.monotonic()
        yield format_sse_event(retry=2000, comment="woundsim job events")
        while True:
            polled = await run_in_threadpool(queue.job_seq, engine, job_id)
            if polled is None:
                return
            seq, status = polled
            if seq != seen:
                current = await run_in_threadpool(queue.get_job, engine, job_id)
                if current is None:
                    return
                seen = current["seq"]
                data = status_info(current).model_dump_json()
                yield format_sse_event(data_str=data, event="status", id=str(seen))
                quiet_since = time.monotonic()
                status = current["status"]
            if queue.is_terminal(status):
                return
            now = time.monotonic()
            if now - started > SSE_MAX_STREAM_S:
                return
            if now - quiet_since > SSE_KEEPALIVE_S:
                yield b": keep-alive\n\n"
                quiet_since = now
            if await request.is_disconnected():
                return
            await asyncio.sleep(SSE_POLL_S)

    return EventSourceResponse(stream(), headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})


def _result_or_404(engine: Engine, job: dict) -> dict:
    if job["status"] != "successful":
        detail = {"accepted": "the case is still queued", "running": "the case is still running",
                  "failed": f"the case failed: {job.get('error') or ''}".rstrip(": "),
                  "dismissed": "the case was cancelled"}[job["status"]]
        raise Problem(404, "result not ready", detail, type=T_RESULT_NOT_READY, jobStatus=job["status"])
    result = queue.get_result(engine, job["id"])
    if result is None:                              # pragma: no cover - finish() writes both in one transaction
        raise Problem(404, "result not ready", "no result stored", type=T_RESULT_NOT_READY)
    return result


@router.get("/jobs/{job_id}/results", response_model=Results,
            summary="headline numbers and histories, with links to every result file")
async def get_results(request: Request, job_id: str = JOB_ID, owner: str = Depends(current_owner),
                      engine: Engine = Depends(get_engine)) -> Response:
    finished, key = request.app.state.finished, ("results", job_id.lower(), owner)
    body = finished.get(key)
    if body is None:
        def load() -> tuple[dict, dict]:            # one worker-thread call, as in get_job
            job = find_owned_job(engine, job_id, owner)
            return job, _result_or_404(engine, job)

        job, result = await run_in_threadpool(load)
        body = _results(job, result).model_dump_json(by_alias=True).encode()
        finished.put(key, job["status"], body)
    return _json(body)


def _results(job: dict, result: dict) -> Results:
    summary = dict(result["summary"])
    declared = {f["name"]: f for f in summary.pop("files", None) or [] if isinstance(f, dict) and "name" in f}
    jid = job["id"]
    files = []
    for f in result["files"]:
        extra = {k: v for k, v in declared.get(f["name"], {}).items() if k not in ("name", "href", "size", "type")}
        files.append({**extra, "name": f["name"], "href": f"/jobs/{jid}/files/{f['name']}", "type": f["media_type"],
                      "size": f["size"], "role": file_role(f["name"])})
    links = [Link(href=f"/jobs/{jid}/results", rel="self", type="application/json"),
             Link(href=f"/jobs/{jid}", rel="up", type="application/json", title="job status")]
    links += [Link(href=f["href"], rel="enclosure" if f["role"] != "manifest" else "describedby",
                   type=f["type"], title=f["name"]) for f in files]
    return Results(**{**summary, "jobID": jid, "files": files, "links": links})


def _not_found() -> Problem:
    return Problem(404, "no such file", "the job has no result file of that name")


def _safe_name(request: Request, name: str) -> str:
    """Refuse anything that could name a file outside the job's result folder."""
    raw = request.scope.get("raw_path", b"").split(b"/files/", 1)[-1].lower()
    if b"%2f" in raw or b"%5c" in raw or b"%00" in raw or b"%2e" in raw:
        raise _not_found()
    if (not name or len(name) > 500 or "\\" in name or "\x00" in name or name.startswith("/")
            or any(part in ("", ".", "..") for part in name.split("/"))):
        raise _not_found()
    return name


@router.get("/jobs/{job_id}/files/{name:path}", summary="one result file, with its media type",
            responses={200: {"content": {"application/octet-stream": {}}}, 404: {"description": "no such file"}})
def get_file(name: str, request: Request, job: dict = Depends(owned_job), engine: Engine = Depends(get_engine),
             settings: Settings = Depends(get_settings)):
    name = _safe_name(request, name)
    if job["status"] != "successful" or not job.get("result_dir"):
        raise _not_found()
    result = queue.get_result(engine, job["id"])
    listed = {f["name"]: f for f in (result or {}).get("files", [])}
    if name not in listed:
        raise _not_found()
    results_root = settings.results_dir.resolve()
    root = (results_root / job["result_dir"]).resolve()
    target = (root / name).resolve()
    if not root.is_relative_to(results_root) or not target.is_relative_to(root) or not target.is_file():
        raise _not_found()
    return FileResponse(target, media_type=listed[name]["media_type"], headers=FILE_HEADERS,
                        filename=Path(name).name, content_disposition_type="inline")
