"""Finished jobs' status and results answered from memory (app/finished.py): same documents, never stale."""
from __future__ import annotations

import pytest

from app import queue as q
from app.finished import FinishedAnswers
from service_helpers import TINY_SCENE, client_for

EXEC = "/processes/penetration/execution"


@pytest.fixture
def client(sqlite_settings, fake_estimator):
    with client_for(sqlite_settings) as c:
        yield c


def test_only_finished_jobs_are_kept_and_the_bound_holds():
    cache = FinishedAnswers(max_bytes=400)
    cache.put(("status", "a", ""), "running", b"x" * 10)
    cache.put(("status", "b", ""), "accepted", b"x" * 10)
    assert cache.get(("status", "a", "")) is None and cache.get(("status", "b", "")) is None and len(cache) == 0
    for i, status in enumerate(("successful", "failed", "dismissed")):
        cache.put(("status", str(i), ""), status, b"%d" % i * 90)
    assert [cache.get(("status", str(i), "")) for i in range(3)] == [b"0" * 90, b"1" * 90, b"2" * 90]
    cache.get(("status", "0", ""))                                  # the most recently used now
    cache.put(("status", "3", ""), "successful", b"3" * 90)        # 360 bytes: fits
    cache.put(("status", "4", ""), "successful", b"4" * 90)        # 450 > 400: the least recent goes ("1")
    assert cache.get(("status", "1", "")) is None and cache.get(("status", "0", "")) == b"0" * 90
    assert cache._bytes <= 400
    cache.put(("status", "big", ""), "successful", b"x" * 101)     # over a quarter of the bound: not kept
    assert cache.get(("status", "big", "")) is None
    assert cache.get(("status", "0", "someone else")) is None      # the owner is part of the key


def test_a_running_job_is_read_fresh_and_a_finished_one_is_the_same_document_from_memory(client):
    e = client.app.state.engine
    cache = client.app.state.finished
    jid = client.post(EXEC, json={"inputs": TINY_SCENE}).json()["jobID"]
    c = q.claim(e, "host:1:abc", 30)
    for progress in (10, 60):
        q.heartbeat(e, jid, c.token, 30, progress=progress, message=f"at {progress}")
        assert client.get(f"/jobs/{jid}").json()["progress"] == progress     # running: never from memory
    assert len(cache) == 0
    q.finish(e, jid, c.token, result_dir="x", summary={"depth_mm": 12.5, "effects": {"model": "quarter"}},
             files=[{"name": "summary.json", "media_type": "application/json", "size": 10}])
    first = client.get(f"/jobs/{jid}")
    first_results = client.get(f"/jobs/{jid}/results")
    assert first.status_code == 200 and first.json()["status"] == "successful"
    assert first_results.status_code == 200 and first_results.json()["depth_mm"] == 12.5
    assert len(cache) == 2
    # the database row is gone from under it: the answers still come, identical, from memory
    with e.begin() as conn:
        conn.exec_driver_sql("UPDATE jobs SET message = 'changed behind its back' WHERE id = ?", (jid,))
    again, again_results = client.get(f"/jobs/{jid}"), client.get(f"/jobs/{jid}/results")
    assert again.content == first.content and again_results.content == first_results.content
    assert again.headers["content-type"] == "application/json"
    assert again.headers["x-content-type-options"] == "nosniff"


def test_unknown_and_unfinished_answers_are_not_kept(client):
    cache = client.app.state.finished
    assert client.get("/jobs/00000000-0000-0000-0000-000000000000").status_code == 404
    jid = client.post(EXEC, json={"inputs": TINY_SCENE}).json()["jobID"]
    assert client.get(f"/jobs/{jid}").json()["status"] == "accepted"
    assert client.get(f"/jobs/{jid}/results").status_code == 404
    assert len(cache) == 0
