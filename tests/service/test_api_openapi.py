"""Property test of the API against its own OpenAPI document (issue #8): every operation in `app.openapi()`,
requests generated from the documented parameters and bodies (and, mixed in, requests that break them), sent
over real HTTP to uvicorn. No request may get a 5xx; every 4xx is problem+json; a refused request changes
nothing; only a 201 that is not a replay adds a job; parameters that follow the document are never refused
as invalid parameters.

The job-id and file-name parameters also draw from real jobs in every state (queued, running, successful with
files, failed, dismissed), so the deep paths of each route run, not only its 404."""
from __future__ import annotations

import json
import os
import traceback

import httpx
import pytest
from hypothesis import HealthCheck, given, settings as hsettings

from app import queue as q
from app.main import create_app
from openapi_strategies import Strategies
from service_helpers import TINY_SCENE, LiveServer, fake_estimate, make_settings
from service_executor import RESULT_VTKHDF

EXAMPLES_PER_OPERATION = int(os.environ.get("WOUNDSIM_TEST_OPENAPI_EXAMPLES", "50"))
EXEC = "/processes/penetration/execution"


def _seed(engine, settings) -> dict[str, str]:
    """One job in each state; claims take the oldest queued job, so each is claimed right after it is queued."""
    from worker.main import list_result_files

    def new(title):
        job, _ = q.submit(engine, process_id="penetration", owner="", inputs={**TINY_SCENE, "title": title},
                          estimate=fake_estimate_for(title), max_attempts=3)
        return job["id"]

    ids = {"running": new("running")}
    c = q.claim(engine, "seed:1:x", 3600)
    q.heartbeat(engine, c.job_id, c.token, 3600, progress=40, info={"fraction": 0.4, "eta_s": 3.0})
    ids["successful"] = new("successful")
    c = q.claim(engine, "seed:1:x", 3600)
    out = settings.results_dir / c.job_id / "attempt-1-seed"
    (out / "web").mkdir(parents=True)
    (out / "result.vtkhdf").write_bytes(RESULT_VTKHDF)
    (out / "summary.json").write_text(json.dumps({"headline": {"depth_of_penetration_mm": 4.5}}))
    (out / "web" / "manifest.json").write_text("{}")
    assert q.finish(engine, c.job_id, c.token, result_dir=f"{c.job_id}/attempt-1-seed",
                    summary={"headline": {"depth_of_penetration_mm": 4.5}}, files=list_result_files(out))
    ids["failed"] = new("failed")
    c = q.claim(engine, "seed:1:x", 3600)
    q.fail(engine, c.job_id, c.token, kind="case", error="the projectile left the block through its side")
    ids["dismissed"] = new("dismissed")
    q.cancel(engine, ids["dismissed"])
    ids["accepted"] = new("accepted")
    return ids


def fake_estimate_for(title):
    from solver.scene import Scene
    return fake_estimate(Scene.model_validate({**TINY_SCENE, "title": title}))


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    from app import estimates
    saved, estimates.estimate = estimates.estimate, fake_estimate
    s = make_settings(tmp_path_factory.mktemp("openapi"))
    app = create_app(s)
    ids = _seed(app.state.engine, s)
    try:
        with LiveServer(app) as srv, httpx.Client(base_url=srv.base, timeout=15) as http:
            yield app, http, ids
    finally:
        estimates.estimate = saved
        app.state.engine.dispose()


SSE_QUIET_S = 2.0       # an event stream with nothing new to say (Last-Event-ID = the job's current change) stays
                        # open and silent: after this long without a byte the test has seen enough of it


def _send(http: httpx.Client, req) -> tuple[int, dict, bytes]:
    """The response's status, headers and body; of an event stream only its first event."""
    timeout = httpx.Timeout(15, read=SSE_QUIET_S) if req.path.endswith("/events") else httpx.Timeout(15)
    with http.stream(req.method, req.url, params=req.params, headers=req.headers, content=req.content,
                     timeout=timeout) as r:
        if r.headers.get("content-type", "").startswith("text/event-stream"):
            body = b""
            try:
                for line in r.iter_lines():
                    body += line.encode() + b"\n"
                    if line == "" and b"data:" in body:
                        break
            except httpx.ReadTimeout:
                assert b"data:" not in body
        else:
            body = r.read()
        return r.status_code, dict(r.headers), body


def check(app, http, op: dict, req) -> None:
    engine = app.state.engine
    before = q.list_jobs(engine, None, limit=1)[1]
    code, headers, body = _send(http, req)
    after = q.list_jobs(engine, None, limit=1)[1]
    text = body.decode("utf-8", "replace")
    assert code < 500, (code, text[:500])
    assert "Traceback" not in text and 'File "' not in text
    ctype = headers.get("content-type", "")
    if 400 <= code < 500:
        assert ctype.startswith("application/problem+json"), (code, ctype, text[:300])
        problem = json.loads(body)
        assert problem["status"] == code and isinstance(problem["title"], str) and problem["title"]
        assert isinstance(problem["type"], str)
        errors = problem.get("errors") or []
        assert all(isinstance(e["field"], str) and isinstance(e["message"], str) for e in errors), problem
        if req.conforming:
            # the document describes path and query parameters fully: following it never trips their validation
            assert not [e for e in errors if e.get("in") in ("path", "query")], (req, problem)
        assert after == before, "a refused request changed the job table"
    elif 200 <= code < 300:
        assert str(code) in op["responses"], (code, list(op["responses"]))
        if ctype.startswith("application/json"):
            json.loads(body)
    created = code == 201 and "idempotent-replayed" not in headers
    assert after - before == (1 if created else 0), (code, before, after)


def test_every_operation_of_the_openapi_document_holds_up_to_generated_requests(live):
    app, http, ids = live
    doc = app.openapi()
    from solver.reference.projectiles import CATALOGUE
    job_ids = list(ids.values())
    strategies = Strategies(doc, examples={
        "job_id": job_ids + [ids["successful"].upper()],
        "process_id": ["penetration"],
        "bullet_id": sorted(CATALOGUE),
        "name": ["summary.json", "result.vtkhdf", "web/manifest.json", "web/../summary.json", "../../woundsim.db"],
        "Idempotency-Key": ["key-1", "key-2", "x" * 200, "x" * 201],
        "Last-Event-ID": ["0", "1", "2", "99", "-1"],
        "body /processes/{process_id}/execution": {"inputs": TINY_SCENE},
        "body /estimates": TINY_SCENE,
    })
    operations = strategies.operations()
    assert len(operations) >= 15 and (  # the walk sees every route (a renamed one fails here, not silently)
        {("POST", "/processes/{process_id}/execution"), ("GET", "/jobs/{job_id}/events"),
         ("GET", "/jobs/{job_id}/files/{name}"), ("DELETE", "/jobs/{job_id}"), ("POST", "/estimates")}
        <= {(m, p) for m, p, _ in operations})
    failures = []
    for method, path, op in operations:
        @hsettings(max_examples=EXAMPLES_PER_OPERATION, deadline=None, database=None,
                   suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
        @given(req=strategies.request(method, path, op))
        def run(req):
            check(app, http, op, req)

        try:
            run()
        except Exception as exc:  # noqa: BLE001 - gather every operation's failure, then report them all
            notes = "\n".join(getattr(exc, "__notes__", []))
            failures.append(f"{method} {path}: {''.join(traceback.format_exception_only(exc)).strip()}\n{notes}")
    assert not failures, "\n\n".join(failures)
    # the state the generated requests left behind still reads back as documented
    for jid in job_ids:
        assert http.get(f"/jobs/{jid}").status_code == 200
    assert http.post(EXEC, json={"inputs": TINY_SCENE}).status_code == 201
