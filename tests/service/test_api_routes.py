"""Every API route through the ASGI app (SQLite), with validation errors, idempotency, auth and problem+json."""
from __future__ import annotations

import json
import subprocess
import sys
import threading
import time

import pytest
from fastapi.testclient import TestClient

from app import queue as q
from app.main import create_app
from service_helpers import REPO, TINY_SCENE, client_for, make_settings

PROBLEM = "application/problem+json"
EXEC = "/processes/penetration/execution"


@pytest.fixture
def client(sqlite_settings, fake_estimator):
    with client_for(sqlite_settings) as c:
        yield c


def submit(client, scene=None, headers=None, **changes):
    return client.post(EXEC, json={"inputs": {**TINY_SCENE, **(scene or {}), **changes}}, headers=headers or {})


def fields(r) -> list[str]:
    assert r.headers["content-type"].startswith(PROBLEM), r.text
    return [e["field"] for e in r.json()["errors"]]


def engine_of(client):
    return client.app.state.engine


# ---- landing, processes ---------------------------------------------------------------------------

def test_landing_conformance_health_docs(client):
    assert {link["href"] for link in client.get("/api").json()["links"]} >= {"/processes", "/jobs", "/conformance"}
    assert any("ogcapi-processes-1/1.0/conf/core" in c for c in client.get("/conformance").json()["conformsTo"])
    health = client.get("/health").json()
    assert health["status"] == "ok" and health["database"] == "sqlite" and health["jobs"] == {"accepted": 0,
                                                                                             "running": 0}
    assert client.get("/docs").status_code == 200
    paths = client.get("/openapi.json").json()["paths"]
    for p in ("/processes", "/processes/{process_id}", "/processes/{process_id}/execution", "/jobs", "/jobs/{job_id}",
              "/jobs/{job_id}/events", "/jobs/{job_id}/results", "/jobs/{job_id}/files/{name}", "/bullets",
              "/estimates"):
        assert p in paths


def test_root_serves_the_web_app_when_there_is_one(tmp_path, monkeypatch, fake_estimator):
    import app.main
    web = tmp_path / "web"
    web.mkdir()
    monkeypatch.setattr(app.main, "WEB_DIR", web)
    with client_for(make_settings(tmp_path / "a")) as c:          # no index.html: the landing page
        assert c.get("/").json()["title"] == "woundsim"
    (web / "index.html").write_text("<!doctype html><title>woundsim</title>")
    (web / "app.js").write_text("console.log(1)")
    with client_for(make_settings(tmp_path / "b")) as c:
        r = c.get("/")
        assert r.status_code == 200 and r.headers["content-type"].startswith("text/html") and "<title>" in r.text
        assert c.get("/app.js").status_code == 200
        assert c.get("/jobs").json()["numberMatched"] == 0           # API routes win over the static mount
        assert c.get("/api").json()["title"] == "woundsim"
        r = c.get("/no-such-page")
        assert r.status_code == 404 and r.headers["content-type"].startswith(PROBLEM)


def test_processes_describe_the_scene(client):
    from solver.scene import Scene
    listed = client.get("/processes").json()["processes"]
    assert [p["id"] for p in listed] == ["penetration"]
    d = client.get("/processes/penetration").json()
    assert d["sceneSchema"] == Scene.model_json_schema()
    assert set(d["inputs"]) == set(Scene.model_fields)
    width = d["inputs"]["block"]["schema"]["properties"]["width_mm"]
    assert (width["minimum"], width["maximum"]) == (10.0, 600.0)      # $refs inlined, ranges visible
    assert "$ref" not in json.dumps(d["inputs"])
    assert d["jobControlOptions"] == ["async-execute", "dismiss"]
    r = client.get("/processes/nope")
    assert r.status_code == 404 and r.json()["type"].endswith("no-such-process")


# ---- submission -----------------------------------------------------------------------------------

def test_submit_answers_201_with_location_and_status(client):
    r = submit(client, headers={"Prefer": "respond-async"})
    assert r.status_code == 201
    body = r.json()
    assert r.headers["location"] == f"/jobs/{body['jobID']}"
    assert r.headers["preference-applied"] == "respond-async"
    assert body["status"] == "accepted" and body["progress"] == 0 and body["preset"] == "preview"
    assert body["predicted"]["elements"] > 0 and body["eta_s"] == body["predicted"]["predicted_wall_s"]
    assert body["effects"] == [{"name": "rigid_projectile", "on": True}]
    job = client.get(r.headers["location"]).json()
    assert job["inputs"]["impact_velocity_m_s"] == 179.8 and job["inputs"]["projectile"]["id"] == "bb-4.5"
    assert job["queue_position"] == 0


@pytest.mark.parametrize("body, field", [
    ({"inputs": {**TINY_SCENE, "block": {"length_mm": 40, "width_mm": 5, "height_mm": 20}}}, "inputs.block.width_mm"),
    ({"inputs": {**TINY_SCENE, "impact_velocity_m_s": 2500}}, "inputs.impact_velocity_m_s"),
    ({"inputs": {**TINY_SCENE, "impact_velocity_m_s": "fast"}}, "inputs.impact_velocity_m_s"),
    ({"inputs": {**TINY_SCENE, "projectile": "9mm-unknown"}}, "inputs.projectile.id"),
    ({"inputs": {**TINY_SCENE, "preset": "ultra"}}, "inputs.preset"),
    ({"inputs": {**TINY_SCENE, "colour": "red"}}, "inputs.colour"),
    ({"inputs": {**TINY_SCENE, "snapshot_times_ms": [0.2, 0.1]}}, "inputs.snapshot_times_ms"),
    ({"inputs": {**TINY_SCENE, "effects": {"model_extent": "eighth"}}}, "inputs.effects"),
    ({"scene": TINY_SCENE}, "inputs"),
    ({"inputs": TINY_SCENE, "extra": 1}, "extra"),
])
def test_invalid_scenes_are_refused_naming_the_field_and_nothing_is_queued(client, body, field):
    r = client.post(EXEC, json=body)
    assert r.status_code == 422
    assert field in fields(r), r.json()
    assert r.json()["status"] == 422 and r.json()["type"] == "urn:woundsim:problem:invalid-input"
    assert q.list_jobs(engine_of(client), None)[1] == 0


def test_malformed_json_is_400(client):
    r = client.post(EXEC, content=b'{"inputs": {', headers={"Content-Type": "application/json"})
    assert r.status_code == 400 and r.headers["content-type"].startswith(PROBLEM)
    assert r.json()["title"] == "malformed JSON"


def test_mesh_file_projectiles_are_refused(client):
    r = submit(client, projectile={"type": "mesh_file", "path": "/etc/passwd", "region_materials": {"a": "lead"}})
    assert r.status_code == 422 and "inputs.projectile.type" in fields(r)
    assert q.list_jobs(engine_of(client), None)[1] == 0


def test_case_too_large_names_preset_and_block_and_the_limit(tmp_path, fake_estimator):
    s = make_settings(tmp_path, WOUNDSIM_MAX_ELEMENTS=10_000)
    with client_for(s) as c:
        ok = submit(c)                                   # 40×20×20 mm at 1.5 mm: 9,481 elements
        assert ok.status_code == 201, ok.text
        r = submit(c, preset="standard")                 # at 0.9 mm: 21,947 elements
        assert r.status_code == 422
        assert fields(r) == ["inputs.preset", "inputs.block"]
        assert "10,000" in r.json()["detail"] and "WOUNDSIM_MAX_ELEMENTS" in r.json()["detail"]
        assert "'preview'" in r.json()["detail"]         # says which preset would fit
        assert r.json()["limit"] == 10_000 and r.json()["elements"] == 21_947
        assert q.list_jobs(c.app.state.engine, None)[1] == 1


def _out_of_range_cases():
    from solver.reference.projectiles import CATALOGUE
    from solver.scene import MAX_IMPACT_VELOCITY_M_S as vmax
    bullet = CATALOGUE["7n6"]
    d, length = bullet.diameter * 1e3, bullet.length * 1e3
    assert 2 * d - 0.4 >= 10 and length > 10, "7n6 no longer fits these cases; pick another bullet"
    twice_d = f"at least twice the projectile diameter ({2 * d:.3g} mm)"
    cap = "above this service's limit of 10,000 (WOUNDSIM_MAX_ELEMENTS)"
    return [
        pytest.param({"impact_velocity_m_s": 0}, {"inputs.impact_velocity_m_s": "greater than 0"}, id="velocity-0"),
        pytest.param({"impact_velocity_m_s": -120.0}, {"inputs.impact_velocity_m_s": "greater than 0"},
                     id="velocity-negative"),
        pytest.param({"impact_velocity_m_s": vmax + 0.5}, {"inputs.impact_velocity_m_s": f"less than or equal to "
                                                                                         f"{vmax:g}"},
                     id="velocity-above-max"),
        pytest.param({"projectile": "7n6", "block": {"length_mm": 60, "width_mm": 2 * d - 0.4, "height_mm": 60}},
                     {"inputs.block.width_mm": twice_d, "inputs.block.height_mm": twice_d}, id="block-narrower-than-bullet"),
        pytest.param({"projectile": "7n6", "block": {"length_mm": 10, "width_mm": 40, "height_mm": 40}},
                     {"inputs.block.length_mm": f"at least the projectile length ({length:.3g} mm)"},
                     id="block-shorter-than-bullet"),
        pytest.param({"projectile": {"type": "sphere", "diameter_mm": 30}, "block": {"length_mm": 40, "width_mm": 40,
                                                                                     "height_mm": 40}},
                     {"inputs.block.width_mm": "diameter (60 mm)", "inputs.block.height_mm": "diameter (60 mm)"},
                     id="sphere-wider-than-block"),
        pytest.param({"projectile": "9mm-nope"}, {"inputs.projectile.id": "allowed: " + ", ".join(sorted(CATALOGUE))},
                     id="unknown-bullet"),
        pytest.param({"projectile": {"type": "library", "id": "7N6"}},
                     {"inputs.projectile.id": "allowed: " + ", ".join(sorted(CATALOGUE))}, id="unknown-bullet-id"),
        pytest.param({"preset": "standard"}, {"inputs.preset": cap, "inputs.block": cap}, id="elements-over-cap"),
    ]


@pytest.mark.parametrize("changes, limits", _out_of_range_cases())
def test_out_of_range_scenes_name_the_field_and_the_limit_and_queue_nothing(tmp_path, fake_estimator, changes,
                                                                              limits):
    """Issue #8: each out-of-range scene is a 4xx whose errors name the field and, in its message, the limit."""
    s = make_settings(tmp_path, WOUNDSIM_MAX_ELEMENTS=10_000)           # TINY_SCENE at 'preview' fits, 'standard' not
    with client_for(s) as c:
        r = submit(c, **changes)
        assert 400 <= r.status_code < 500 and r.json()["status"] == r.status_code, r.text
        by_field = {}
        for e in r.json()["errors"]:
            by_field.setdefault(e["field"], []).append(e["message"])
        assert set(fields(r)) == set(limits), r.json()
        for field, limit in limits.items():
            assert any(limit in m for m in by_field[field]), (field, limit, by_field[field])
        assert all(f in r.json()["detail"] for f in limits) or r.json()["type"].endswith("case-too-large")
        assert q.list_jobs(engine_of(c), None)[1] == 0                   # nothing queued
        assert not any(s.results_dir.iterdir())
        if "inputs.preset" not in limits:                                # the same scene, estimated, names the same
            est = c.post("/estimates", json={**TINY_SCENE, **changes})
            assert est.status_code == 422 and set(fields(est)) == {f.removeprefix("inputs.") for f in limits}
        assert submit(c).status_code == 201                              # the service itself is fine


def test_idempotency_key_returns_the_same_job(client):
    h = {"Idempotency-Key": "3f1c7a52-aaaa-4bbb-8ccc-000000000001"}
    a = submit(client, headers=h)
    b = submit(client, headers=h)
    assert a.status_code == b.status_code == 201
    assert a.json()["jobID"] == b.json()["jobID"] and b.headers["idempotent-replayed"] == "true"
    assert "idempotent-replayed" not in a.headers
    c = submit(client, headers=h, impact_velocity_m_s=200.0)
    assert c.status_code == 422 and fields(c) == ["Idempotency-Key"]
    bad = submit(client, headers={"Idempotency-Key": "x" * 300})
    assert bad.status_code == 400 and fields(bad) == ["Idempotency-Key"]
    assert q.list_jobs(engine_of(client), None)[1] == 1


def test_concurrent_submissions_are_each_accepted_once(client):
    """100 cases, each sent twice at the same moment with its Idempotency-Key: 100 jobs, none lost or doubled."""
    results = []
    barrier = threading.Barrier(20)

    def go(batch):
        barrier.wait()
        for i in batch:
            results.append((i, submit(client, headers={"Idempotency-Key": f"key-{i}"}, title=f"case {i}")))

    batches = [[i for i in range(100) if i % 10 == k] for k in range(10)] * 2
    threads = [threading.Thread(target=go, args=(b,)) for b in batches]
    [t.start() for t in threads]
    [t.join(120) for t in threads]
    assert len(results) == 200 and {r.status_code for _, r in results} == {201}
    by_case = {}
    for i, r in results:
        by_case.setdefault(i, set()).add(r.json()["jobID"])
    assert all(len(ids) == 1 for ids in by_case.values()) and len(by_case) == 100
    assert q.list_jobs(engine_of(client), None)[1] == 100


def test_100_concurrent_submissions_over_http_each_key_accepted_exactly_once(settings, fake_estimator, monkeypatch):
    """Issue #8 over real HTTP (uvicorn, SQLite and PostgreSQL): 100 requests at once — 40 with a key of their
    own, 12 keys sent 4 times with the same body, 6 keys sent twice with different bodies. Every key makes exactly
    one job; every request with a key's body gets 201 and that key's job; the different body gets 422."""
    import httpx
    from service_helpers import LiveServer

    # widen the look-up → insert window, so that requests with one key really race to insert; and make
    # sure of one race: the first two look-ups of "shared-0" that find nothing wait for each other, so both
    # go on to insert (left to timing alone, the requests of a key were sometimes served one after the other)
    real_find, real_submit, lost_races = q.find_idempotent, q.submit, []
    sure_race = threading.Barrier(2, timeout=10)

    def slow_find(engine, owner, key):
        found = real_find(engine, owner, key)
        if key == "shared-0" and found is None:
            try:
                sure_race.wait()
            except threading.BrokenBarrierError:       # a third look-up found nobody to pair with
                pass
        time.sleep(0.05)
        return found

    def counting_submit(*a, **kw):
        job, created = real_submit(*a, **kw)
        if not created:
            lost_races.append(job["id"])
        return job, created

    monkeypatch.setattr(q, "find_idempotent", slow_find)
    monkeypatch.setattr(q, "submit", counting_submit)
    plan = ([(f"own-{i}", f"own {i}") for i in range(40)]
            + [(f"shared-{k}", f"shared {k}") for k in range(12) for _ in range(4)]
            + [(f"clash-{k}", f"clash {k} body {b}") for k in range(6) for b in range(2)])
    assert len(plan) == 100
    responses: list = [None] * len(plan)
    barrier = threading.Barrier(len(plan))
    with client_for(settings) as c, LiveServer(c.app) as srv, \
            httpx.Client(base_url=srv.base, timeout=60, limits=httpx.Limits(max_connections=100)) as http:
        def go(i, key, title):
            barrier.wait()
            responses[i] = http.post(EXEC, json={"inputs": {**TINY_SCENE, "title": title}},
                                     headers={"Idempotency-Key": key})

        threads = [threading.Thread(target=go, args=(i, k, t)) for i, (k, t) in enumerate(plan)]
        [t.start() for t in threads]
        [t.join(120) for t in threads]
        assert all(r is not None for r in responses)
        by_key: dict = {}
        for (key, title), r in zip(plan, responses):
            by_key.setdefault(key, []).append((title, r))
        for key, got in by_key.items():
            ok = [(t, r) for t, r in got if r.status_code == 201]
            ids = {r.json()["jobID"] for _, r in ok}
            assert len(ids) == 1, (key, [(r.status_code, r.text[:200]) for _, r in got])
            assert all(r.headers["location"] == f"/jobs/{next(iter(ids))}" for _, r in ok)
            created = [r for _, r in ok if "idempotent-replayed" not in r.headers]
            assert len(created) == 1, (key, [dict(r.headers) for _, r in ok])          # accepted exactly once
            if key.startswith("clash-"):
                refused = [r for _, r in got if r.status_code != 201]
                assert len(ok) == 1 and len(refused) == 1 and refused[0].status_code == 422, key
                assert refused[0].json()["type"] == "urn:woundsim:problem:idempotency-key-reused"
            else:
                assert len(ok) == len(got), (key, [(r.status_code, r.text[:200]) for _, r in got])
        rows, total = q.list_jobs(engine_of(c), None, limit=1000)
        assert total == len(by_key) == 58
        assert sorted(r["idempotency_key"] for r in rows) == sorted(by_key)
        job_of = {r["idempotency_key"]: r["id"] for r in rows}
        assert all(job_of[k] == got[0][1].json()["jobID"] for k, got in by_key.items() if not k.startswith("clash-"))
    assert lost_races, "no two requests with one key raced to insert; the test did not exercise the race"


# ---- jobs -----------------------------------------------------------------------------------------

def test_job_list_pagination_and_status_filter(client):
    ids = [submit(client, title=f"n{i}").json()["jobID"] for i in range(5)]
    client.delete(f"/jobs/{ids[0]}")
    page = client.get("/jobs?limit=2").json()
    assert page["numberMatched"] == 5 and page["numberReturned"] == 2
    assert [j["jobID"] for j in page["jobs"]] == ids[::-1][:2]         # newest first
    nxt = next(link["href"] for link in page["links"] if link["rel"] == "next")
    page2 = client.get(nxt).json()
    assert [j["jobID"] for j in page2["jobs"]] == ids[::-1][2:4]
    assert any(link["rel"] == "prev" for link in page2["links"])
    only = client.get("/jobs", params={"status": "dismissed"}).json()
    assert [j["jobID"] for j in only["jobs"]] == [ids[0]]
    both = client.get("/jobs", params=[("status", "dismissed"), ("status", "accepted")]).json()
    assert both["numberMatched"] == 5
    r = client.get("/jobs?status=finished")
    assert r.status_code == 422 and fields(r) == ["status.0"]
    assert client.get("/jobs?limit=0").status_code == 422
    assert client.get("/jobs?offset=-1").status_code == 422


def test_unknown_job_is_404_problem(client):
    for method, path in (("GET", "/jobs/0b7e5e2c-0000-4000-8000-000000000000"),
                         ("DELETE", "/jobs/0b7e5e2c-0000-4000-8000-000000000000"),
                         ("GET", "/jobs/0b7e5e2c-0000-4000-8000-000000000000/results"),
                         ("GET", "/jobs/0b7e5e2c-0000-4000-8000-000000000000/events"),
                         ("GET", "/jobs/0b7e5e2c-0000-4000-8000-000000000000/files/summary.json")):
        r = client.request(method, path)
        assert r.status_code == 404 and r.headers["content-type"].startswith(PROBLEM)
        assert r.json()["type"].endswith("no-such-job")
    r = client.get("/jobs/not a uuid!")
    assert r.status_code == 422 and fields(r) == ["job_id"]


def test_cancel_queued_running_and_finished(client):
    e = engine_of(client)
    queued = submit(client, title="a").json()["jobID"]
    running = submit(client, title="b").json()["jobID"]
    finished = submit(client, title="c").json()["jobID"]
    r = client.delete(f"/jobs/{queued}")
    assert r.status_code == 200 and r.json()["status"] == "dismissed"
    assert client.delete(f"/jobs/{queued}").status_code == 200       # again: still dismissed
    c1 = q.claim(e, "w", 30)
    assert c1.job_id == running
    r = client.delete(f"/jobs/{running}")
    assert r.status_code == 202 and r.json()["status"] == "running" and r.json()["cancel_requested"]
    assert q.heartbeat(e, running, c1.token, 30).cancel_requested
    c2 = q.claim(e, "w", 30)
    q.finish(e, c2.job_id, c2.token, result_dir="x", summary={}, files=[])
    r = client.delete(f"/jobs/{finished}")
    assert r.status_code == 409 and r.headers["content-type"].startswith(PROBLEM)


def test_status_while_running_shows_progress_eta_and_run(client):
    e = engine_of(client)
    jid = submit(client).json()["jobID"]
    c = q.claim(e, "host:1:abc", 30)
    q.heartbeat(e, jid, c.token, 30, progress=42, message="step 420",
                info={"fraction": 0.42, "sim_time_ms": 0.021, "steps": 420, "eta_s": 12.0, "depth_mm": 7.5,
                      "speed_m_s": 150.0})
    j = client.get(f"/jobs/{jid}").json()
    assert (j["status"], j["progress"], j["message"], j["attempts"]) == ("running", 42, "step 420", 1)
    assert 0 < j["eta_s"] <= 12.0 and j["run"]["depth_mm"] == 7.5 and j["started"] is not None
    q.fail(e, jid, c.token, kind="case", error="the projectile left through the side")
    j = client.get(f"/jobs/{jid}").json()
    assert j["status"] == "failed" and j["failure"] == {"kind": "case",
                                                        "message": "the projectile left through the side"}
    r = client.get(f"/jobs/{jid}/results")
    assert r.status_code == 404 and r.json()["type"].endswith("result-not-ready")
    assert r.json()["jobStatus"] == "failed" and "left through the side" in r.json()["detail"]


def test_events_stream_until_the_job_ends(client):
    e = engine_of(client)
    jid = submit(client).json()["jobID"]

    streaming = threading.Event()

    def run_it():
        # claim only once the stream has sent its first event (on a loaded machine the stream can
        # take longer to open than any fixed delay, and would then start at 'running')
        streaming.wait(30)
        c = q.claim(e, "w", 30)
        for p in (25, 50, 75):
            time.sleep(0.6)
            q.heartbeat(e, jid, c.token, 30, progress=p, info={"fraction": p / 100, "eta_s": 1.0})
        time.sleep(0.6)
        q.finish(e, jid, c.token, result_dir="x", summary={}, files=[])

    t = threading.Thread(target=run_it)
    t.start()
    events = []
    with client.stream("GET", f"/jobs/{jid}/events") as s:
        assert s.status_code == 200 and s.headers["content-type"].startswith("text/event-stream")
        ev = {}
        for line in s.iter_lines():
            if line.startswith("event:"):
                ev["event"] = line.split(":", 1)[1].strip()
            elif line.startswith("id:"):
                ev["id"] = int(line.split(":", 1)[1])
            elif line.startswith("data:"):
                ev["data"] = json.loads(line.split(":", 1)[1])
            elif line == "" and "data" in ev:
                events.append(ev)
                ev = {}
                streaming.set()
    t.join()
    statuses = [(x["data"]["status"], x["data"]["progress"]) for x in events]
    assert statuses[0] == ("accepted", 0) and statuses[-1] == ("successful", 100)
    assert ("running", 50) in statuses
    assert all(x["event"] == "status" for x in events)
    ids = [x["id"] for x in events]
    assert ids == sorted(set(ids))
    # a reconnect after the end gets 204, which makes EventSource stop
    r = client.get(f"/jobs/{jid}/events", headers={"Last-Event-ID": str(ids[-1])})
    assert r.status_code == 204
    # a reconnect from an earlier id gets the final state at once
    r = client.get(f"/jobs/{jid}/events", headers={"Last-Event-ID": str(ids[0])})
    assert r.status_code == 200 and '"successful"' in r.text


# ---- bullets, estimates ---------------------------------------------------------------------------

def test_bullets(client):
    from solver.reference.projectiles import CATALOGUE
    bullets = client.get("/bullets").json()["bullets"]
    assert {b["id"] for b in bullets} == set(CATALOGUE)
    bb = client.get("/bullets/bb-4.5").json()
    assert bb["diameter_mm"] == 4.5 and bb["kind"] == "sphere"
    assert client.get("/bullets/nope").status_code == 404


def test_estimates(client):
    r = client.post("/estimates", json=TINY_SCENE)
    assert r.status_code == 200
    body = r.json()
    assert set(body["presets"]) == {"preview", "standard", "fine", "reference"} and body["chosen"] == "preview"
    assert all({"elements", "nodes", "steps", "predicted_wall_s", "element_size_mm"} <= set(p)
               for p in body["presets"].values())
    r = client.post("/estimates", json={**TINY_SCENE, "block": {"length_mm": 5}})
    assert r.status_code == 422 and fields(r) == ["block.length_mm"]
    assert q.list_jobs(engine_of(client), None)[1] == 0


def test_estimates_without_a_cost_model_is_503(sqlite_settings, monkeypatch):
    monkeypatch.setitem(sys.modules, "solver.estimate", None)        # import fails
    with client_for(sqlite_settings) as c:
        r = c.post("/estimates", json=TINY_SCENE)
        assert r.status_code == 503 and r.headers["content-type"].startswith(PROBLEM)
        assert submit(c).status_code == 503                          # no unbounded case slips through


def test_real_estimator_honours_the_contract(sqlite_settings):
    pytest.importorskip("solver.estimate", reason="solver.estimate (the lead's cost model) is not written yet")
    with client_for(sqlite_settings) as c:
        body = c.post("/estimates", json=TINY_SCENE).json()
        assert body["chosen"] in body["presets"]
        assert body["presets"]["preview"]["elements"] < body["presets"]["reference"]["elements"]


# ---- errors never leak, limits ----------------------------------------------------------------------

def test_unexpected_errors_are_500_problem_without_traceback(sqlite_settings, fake_estimator, monkeypatch):
    def boom(*a, **k):
        raise RuntimeError("secret detail /srv/private/key")
    monkeypatch.setattr(q, "list_jobs", boom)
    with TestClient(create_app(sqlite_settings), raise_server_exceptions=False) as c:
        r = c.get("/jobs")
    assert r.status_code == 500 and r.headers["content-type"].startswith(PROBLEM)
    assert "secret" not in r.text and "Traceback" not in r.text and "RuntimeError" not in r.text
    assert "reference" in r.json()["detail"]


def test_database_unavailable_is_503(sqlite_settings, fake_estimator, monkeypatch):
    from sqlalchemy.exc import OperationalError

    def down(*a, **k):
        raise OperationalError("SELECT 1", {}, Exception("connection refused to 10.0.0.5"))
    monkeypatch.setattr(q, "get_job", down)
    with TestClient(create_app(sqlite_settings), raise_server_exceptions=False) as c:
        r = c.get("/jobs/0b7e5e2c-0000-4000-8000-000000000000")
    assert r.status_code == 503 and r.headers["retry-after"] == "5" and "10.0.0.5" not in r.text


def test_oversized_bodies_are_413(client):
    r = client.post(EXEC, content=b"{" + b" " * (2 << 20) + b"}", headers={"Content-Type": "application/json"})
    assert r.status_code == 413 and r.headers["content-type"].startswith(PROBLEM)


def test_unknown_route_and_method_are_problems(client):
    r = client.get("/nope")
    assert r.status_code == 404 and r.headers["content-type"].startswith(PROBLEM)
    r = client.put("/jobs")
    assert r.status_code == 405 and r.headers["content-type"].startswith(PROBLEM)


# ---- auth -------------------------------------------------------------------------------------------

@pytest.fixture
def auth_client(tmp_path, fake_estimator):
    s = make_settings(tmp_path, WOUNDSIM_TOKENS="alice:alice-secret-1, bob:bob-secret-22,plain-token-333")
    with client_for(s) as c:
        yield c


def bearer(token):
    return {"Authorization": f"Bearer {token}"}


def test_every_route_needs_a_token(auth_client):
    jid = "0b7e5e2c-0000-4000-8000-000000000000"
    for method, path in (("GET", "/api"), ("GET", "/processes"), ("GET", "/processes/penetration"),
                         ("POST", EXEC), ("GET", "/jobs"), ("GET", f"/jobs/{jid}"), ("DELETE", f"/jobs/{jid}"),
                         ("GET", f"/jobs/{jid}/events"), ("GET", f"/jobs/{jid}/results"),
                         ("GET", f"/jobs/{jid}/files/summary.json"), ("GET", "/bullets"), ("POST", "/estimates"),
                         ("GET", "/health"), ("GET", "/conformance")):
        for headers in ({}, bearer("wrong-token-123"), {"Authorization": "Basic YWxpY2U6eA=="}):
            r = auth_client.request(method, path, headers=headers, json=TINY_SCENE if method == "POST" else None)
            assert r.status_code == 401, (method, path, headers, r.status_code)
            assert r.headers["content-type"].startswith(PROBLEM) and "Bearer" in r.headers["www-authenticate"]
    assert auth_client.get("/openapi.json").status_code == 200     # the API description itself is public
    assert auth_client.get("/docs").status_code == 200


def test_a_token_sees_only_its_own_jobs(auth_client):
    a = auth_client.post(EXEC, json={"inputs": TINY_SCENE}, headers=bearer("alice-secret-1"))
    assert a.status_code == 201
    jid = a.json()["jobID"]
    bob = bearer("bob-secret-22")
    for method, path in (("GET", f"/jobs/{jid}"), ("DELETE", f"/jobs/{jid}"), ("GET", f"/jobs/{jid}/events"),
                         ("GET", f"/jobs/{jid}/results"), ("GET", f"/jobs/{jid}/files/summary.json")):
        r = auth_client.request(method, path, headers=bob)
        assert r.status_code == 404 and r.json()["type"].endswith("no-such-job"), (method, path)
    assert auth_client.get("/jobs", headers=bob).json()["numberMatched"] == 0
    assert auth_client.get("/jobs", headers=bearer("plain-token-333")).json()["numberMatched"] == 0
    assert auth_client.get("/jobs", headers=bearer("alice-secret-1")).json()["numberMatched"] == 1
    assert auth_client.get(f"/jobs/{jid}", headers=bearer("alice-secret-1")).json()["status"] == "accepted"
    # bob's attempt to cancel did nothing; the same Idempotency-Key is separate per token
    key = {"Idempotency-Key": "shared-key"}
    ja = auth_client.post(EXEC, json={"inputs": TINY_SCENE}, headers={**bearer("alice-secret-1"), **key}).json()
    jb = auth_client.post(EXEC, json={"inputs": TINY_SCENE}, headers={**bob, **key}).json()
    assert ja["jobID"] != jb["jobID"]
    owners = {j["owner"] for j in q.list_jobs(auth_client.app.state.engine, None)[0]}
    assert owners == {"alice", "bob"}


def test_plain_tokens_get_a_stable_owner_name(tmp_path):
    from app.settings import Settings, SettingsError, _parse_tokens
    t = _parse_tokens("plain-token-333")
    assert list(t.values())[0].startswith("token-") and len(list(t.values())[0]) == 14
    assert _parse_tokens("a:12345678, b:abcdefgh") == {"12345678": "a", "abcdefgh": "b"}
    for bad in ("a:short", "a:12345678,b:12345678", ":12345678"):
        with pytest.raises(SettingsError):
            _parse_tokens(bad)
    with pytest.raises(SettingsError):
        Settings.from_env({"WOUNDSIM_LEASE_S": "soon"}, data_dir=tmp_path)
    assert Settings.from_env({}, data_dir=tmp_path).solver_nice == 10
    assert Settings.from_env({"WOUNDSIM_SOLVER_NICE": "0"}, data_dir=tmp_path).solver_nice == 0
    with pytest.raises(SettingsError, match="WOUNDSIM_SOLVER_NICE"):
        Settings.from_env({"WOUNDSIM_SOLVER_NICE": "-5"}, data_dir=tmp_path)


# ---- the API process stays light ------------------------------------------------------------------

def test_the_api_process_never_imports_numba(tmp_path):
    code = f"""
import sys, warnings
warnings.simplefilter("ignore")
sys.path.insert(0, {str(REPO / 'tests' / 'service')!r})
from fastapi.testclient import TestClient
from app.main import create_app
from app.settings import Settings
from app import estimates
try:
    import solver.estimate
except ImportError:
    from service_helpers import fake_estimate
    estimates.estimate = fake_estimate
from service_helpers import TINY_SCENE
c = TestClient(create_app(Settings.from_env({{}}, data_dir={str(tmp_path)!r})))
assert c.post("/processes/penetration/execution", json={{"inputs": TINY_SCENE}}).status_code == 201
for path in ("/processes/penetration", "/bullets", "/jobs"):
    assert c.get(path).status_code == 200
assert c.post("/estimates", json=TINY_SCENE).status_code == 200
import worker.main  # the worker's supervisor is light too
bad = sorted(m for m in sys.modules if m.split(".")[0] in ("numba", "llvmlite", "h5py", "vtk", "vtkmodules"))
print("HEAVY:", bad)
assert not bad
"""
    r = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
