"""The queue's semantics on SQLite and on real PostgreSQL: leases, fencing, attempts, cancel, idempotency."""
from __future__ import annotations

import threading
import time

import pytest
from sqlalchemy import update

from app import queue as q
from app.db import make_engine, migrate
from app.models import jobs

LEASE = 0.4


@pytest.fixture
def engine(db_url):
    e = make_engine(db_url)
    migrate(e)
    yield e
    e.dispose()


def submit(engine, key=None, h="h", owner="", max_attempts=3, inputs=None):
    job, _ = q.submit(engine, process_id="penetration", owner=owner, inputs=inputs or {"n": 1}, estimate=None,
                      max_attempts=max_attempts, idempotency_key=key, request_hash=h)
    return job


def test_migrations_match_models_and_rerun(engine):
    from alembic.autogenerate import compare_metadata
    from alembic.migration import MigrationContext
    from app.models import metadata
    migrate(engine)                                   # a second run is a no-op
    with engine.connect() as c:
        diffs = compare_metadata(MigrationContext.configure(c), metadata)
    assert diffs == []


def test_claim_takes_oldest_first_and_nothing_when_empty(engine):
    a, b = submit(engine), submit(engine)
    assert q.claim(engine, "w", 30).job_id == a["id"]
    assert q.claim(engine, "w", 30).job_id == b["id"]
    assert q.claim(engine, "w", 30) is None


def test_claims_follow_submission_order_within_one_clock_tick(engine):
    # SQLite's clock ticks in milliseconds: quick submissions share `created`, FIFO must hold anyway
    ids = [submit(engine)["id"] for _ in range(20)]
    assert [q.claim(engine, "w", 30).job_id for _ in ids] == ids
    listed, _ = q.list_jobs(engine, None, limit=100)
    assert [j["id"] for j in listed] == ids[::-1]          # newest first


def test_lease_fencing_and_expiry(engine):
    job = submit(engine)
    a = q.claim(engine, "A", LEASE)
    assert a.attempts == 1
    assert q.claim(engine, "B", 30) is None                      # lease still held
    assert q.heartbeat(engine, job["id"], a.token, LEASE, progress=40, info={"eta_s": 3}).held
    assert q.get_job(engine, job["id"])["progress"] == 40
    time.sleep(LEASE + 0.3)
    b = q.claim(engine, "B", 30)                                  # expired lease: back in the queue
    assert b is not None and b.job_id == job["id"] and b.attempts == 2
    assert q.get_job(engine, job["id"])["progress"] == 0          # a fresh attempt starts from zero
    # A lost its lease: nothing it does counts
    assert not q.heartbeat(engine, job["id"], a.token, 30).held
    assert not q.finish(engine, job["id"], a.token, result_dir="x", summary={}, files=[])
    assert q.fail(engine, job["id"], a.token, kind="case", error="late") is None
    assert not q.release(engine, job["id"], a.token)
    assert q.get_result(engine, job["id"]) is None
    assert q.finish(engine, job["id"], b.token, result_dir="r", summary={"headline": {"d": 1}}, files=[])
    done = q.get_job(engine, job["id"])
    assert done["status"] == "successful" and done["progress"] == 100 and done["lease_token"] is None
    assert q.get_result(engine, job["id"])["summary"] == {"headline": {"d": 1}}


def test_finish_refused_once_the_lease_expired_even_if_unclaimed(engine):
    job = submit(engine)
    a = q.claim(engine, "A", LEASE)
    time.sleep(LEASE + 0.2)
    assert not q.finish(engine, job["id"], a.token, result_dir="x", summary={}, files=[])
    assert q.get_job(engine, job["id"])["status"] == "running"    # until someone reclaims it


def test_attempts_are_capped(engine):
    job = submit(engine, max_attempts=2)
    for _ in range(2):
        assert q.claim(engine, "w", LEASE).job_id == job["id"]
        time.sleep(LEASE + 0.2)
    assert q.claim(engine, "w", LEASE) is None
    failed = q.get_job(engine, job["id"])
    assert failed["status"] == "failed" and failed["failure_kind"] == "system"
    assert "worker was lost" in failed["error"]


def test_system_failure_retries_after_backoff_case_failure_does_not(engine):
    sys_job, case_job = submit(engine), submit(engine)
    c1 = q.claim(engine, "w", 30)
    assert q.fail(engine, c1.job_id, c1.token, kind="system", error="disk", retry_delay_s=0.5) == "accepted"
    c2 = q.claim(engine, "w", 30)
    assert c2.job_id == case_job["id"]                            # the retried one waits for its back-off
    assert q.fail(engine, c2.job_id, c2.token, kind="case", error="left the block", retry_delay_s=0) == "failed"
    assert q.claim(engine, "w", 30) is None
    time.sleep(0.6)
    c3 = q.claim(engine, "w", 30)
    assert c3.job_id == sys_job["id"] and c3.attempts == 2
    j = q.get_job(engine, case_job["id"])
    assert (j["status"], j["failure_kind"], j["error"]) == ("failed", "case", "left the block")


def test_system_failure_on_last_attempt_is_final(engine):
    job = submit(engine, max_attempts=1)
    c = q.claim(engine, "w", 30)
    assert q.fail(engine, job["id"], c.token, kind="system", error="boom") == "failed"
    assert q.get_job(engine, job["id"])["failure_kind"] == "system"


def test_release_does_not_count_the_attempt(engine):
    job = submit(engine)
    c = q.claim(engine, "w", 30)
    assert q.release(engine, job["id"], c.token)
    j = q.get_job(engine, job["id"])
    assert (j["status"], j["attempts"], j["lease_token"]) == ("accepted", 0, None)
    assert q.claim(engine, "w2", 30).attempts == 1


def test_cancel_queued_dismisses_now_running_sets_flag(engine):
    running, queued = submit(engine), submit(engine)
    c = q.claim(engine, "w", 30)
    assert c.job_id == running["id"]
    assert q.cancel(engine, queued["id"])["status"] == "dismissed"
    after = q.cancel(engine, running["id"])
    assert after["status"] == "running" and after["cancel_requested"]
    hb = q.heartbeat(engine, running["id"], c.token, 30)
    assert hb.held and hb.cancel_requested
    assert q.dismiss(engine, running["id"], c.token)
    assert q.get_job(engine, running["id"])["status"] == "dismissed"
    assert q.claim(engine, "w", 30) is None


def test_cancelled_job_whose_worker_died_is_dismissed_not_rerun(engine):
    job = submit(engine)
    q.claim(engine, "w", LEASE)
    q.cancel(engine, job["id"])
    time.sleep(LEASE + 0.2)
    assert q.claim(engine, "w2", 30) is None
    assert q.get_job(engine, job["id"])["status"] == "dismissed"


def test_owner_scoping(engine):
    job = submit(engine, owner="alice")
    assert q.get_job(engine, job["id"], "bob") is None
    assert q.get_job(engine, job["id"], "alice")["id"] == job["id"]
    assert q.list_jobs(engine, "bob")[1] == 0
    assert q.cancel(engine, job["id"], "bob") is None
    assert q.get_job(engine, job["id"])["status"] == "accepted"


def test_idempotency_key(engine):
    a = submit(engine, key="k1", h="same")
    b, created = q.submit(engine, process_id="penetration", owner="", inputs={"n": 1}, estimate=None, max_attempts=3,
                          idempotency_key="k1", request_hash="same")
    assert b["id"] == a["id"] and not created
    with pytest.raises(q.IdempotencyConflict):
        submit(engine, key="k1", h="other")
    assert submit(engine, key="k1", h="same", owner="bob")["id"] != a["id"]   # keys are per owner
    assert q.list_jobs(engine, None)[1] == 2


def test_concurrent_submissions_with_one_key_make_one_job(engine):
    ids, errors = [], []
    barrier = threading.Barrier(12)

    def go():
        barrier.wait()
        try:
            ids.append(submit(engine, key="race", h="x")["id"])
        except Exception as exc:  # noqa: BLE001
            errors.append(exc)

    threads = [threading.Thread(target=go) for _ in range(12)]
    [t.start() for t in threads]
    [t.join(30) for t in threads]
    assert errors == [] and len(ids) == 12 and len(set(ids)) == 1
    assert q.list_jobs(engine, None)[1] == 1


def test_progress_is_capped_below_100_until_finished(engine):
    job = submit(engine)
    c = q.claim(engine, "w", 30)
    q.heartbeat(engine, job["id"], c.token, 30, progress=100, info={"fraction": 1.0})
    assert q.get_job(engine, job["id"])["progress"] == 99
    seq = q.get_job(engine, job["id"])["seq"]
    q.heartbeat(engine, job["id"], c.token, 30)                   # a bare heartbeat is not a visible change
    assert q.get_job(engine, job["id"])["seq"] == seq


def test_db_clock_is_used_for_leases(engine):
    """Leases compare against the database clock; a job whose lease lies in the past is claimable."""
    job = submit(engine)
    c = q.claim(engine, "w", 3600)
    with engine.begin() as conn:
        conn.execute(update(jobs).where(jobs.c.id == job["id"]).values(lease_expires=q.db_now() - 1))
    assert not q.heartbeat(engine, job["id"], c.token, 30).held
    assert q.claim(engine, "w2", 30).attempts == 2
