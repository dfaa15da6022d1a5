"""Workers against the queue on SQLite and real PostgreSQL: many workers, none runs a case twice, a worker
killed mid-case loses nothing, SIGTERM releases cleanly, cancel stops the solver, failures are classified,
a full disk fails the case clearly and a retry succeeds."""
from __future__ import annotations

import errno
import multiprocessing as mp
import os
import signal
import time
from pathlib import Path

import pytest

from app import queue as q
from app.db import make_engine, migrate
from service_helpers import (TINY_SCENE, client_for, drain, make_settings, run_worker_in_thread, wait_for,
                             worker_env)
from service_executor import DISK_FULL, RESULT_VTKHDF, autogroup, read_record


def submit_scenes(settings, titles, max_attempts=None):
    e = make_engine(settings.database_url)
    migrate(e)
    ids = []
    for t in titles:
        job, _ = q.submit(e, process_id="penetration", owner="", inputs={**TINY_SCENE, "title": t}, estimate=None,
                          max_attempts=max_attempts or settings.max_attempts)
        ids.append(job["id"])
    return e, ids


# ---- the claim statement alone: 4 processes, 400 jobs ----------------------------------------------

def _claim_loop(url, name, out):
    e = make_engine(url)
    got = []
    while (c := q.claim(e, name, 60)) is not None:
        assert q.finish(e, c.job_id, c.token, result_dir="x", summary={}, files=[])
        got.append(c.job_id)
    out.put(got)


def test_four_processes_claim_each_job_exactly_once(settings, capsys):
    e, ids = submit_scenes(settings, ["t"] * 400)
    ctx = mp.get_context("spawn")
    out = ctx.Queue()
    procs = [ctx.Process(target=_claim_loop, args=(settings.database_url, f"w{i}", out)) for i in range(4)]
    t0 = time.perf_counter()
    [p.start() for p in procs]
    got = [out.get(timeout=120) for _ in procs]
    [p.join(30) for p in procs]
    dt = time.perf_counter() - t0
    claimed = [j for g in got for j in g]
    assert sorted(claimed) == sorted(ids)                  # every job once, none twice
    assert all(p.exitcode == 0 for p in procs)
    with capsys.disabled():
        print(f"\n  [{e.dialect.name}] 400 claims+finishes by 4 processes: {400 / dt:.0f}/s incl. process start, "
              f"split {[len(g) for g in got]}")


# ---- real worker processes ----------------------------------------------------------------------

def test_four_workers_run_200_cases_none_twice(settings, tmp_path, worker_procs, capsys):
    record = tmp_path / "record.jsonl"
    e, ids = submit_scenes(settings, ["chunks=1 dt=0"] * 200)
    env = worker_env(settings, record)
    t0 = time.perf_counter()
    procs = [worker_procs.start(env, "--processes", "1", "--exit-when-idle", log=tmp_path / f"w{i}.log")
             for i in range(4)]
    for p in procs:
        p.wait(timeout=300)
    dt = time.perf_counter() - t0
    assert [p.returncode for p in procs] == [0, 0, 0, 0], (tmp_path / "w0.log").read_text()[-3000:]
    events = read_record(record)
    starts = [ev["job"] for ev in events if ev["event"] == "start"]
    dones = [ev["job"] for ev in events if ev["event"] == "done"]
    assert sorted(starts) == sorted(ids) and sorted(dones) == sorted(ids)     # each ran exactly once
    rows, total = q.list_jobs(e, None, ["successful"], limit=1000)
    assert total == 200 and all(r["attempts"] == 1 for r in rows)
    by_worker = {}
    for r in rows:
        by_worker[r["worker"]] = by_worker.get(r["worker"], 0) + 1
    assert len(by_worker) >= 2
    assert all(ev["numba_threads"] == "1" for ev in events if ev["event"] == "start")
    # the solver processes run below the API and the supervisors (WOUNDSIM_SOLVER_NICE, default 10)
    assert all(ev["nice"] >= os.nice(0) + 10 for ev in events if ev["event"] == "start")
    # ... and, where the kernel groups CPU time by session (autogroups), in an autogroup of their own at
    # that nice, else the nice would count only against their own supervisor (worker/runner.lower_priority)
    mine = autogroup()
    if mine is not None:
        groups = [ev["autogroup"] for ev in events if ev["event"] == "start"]
        assert all(g is not None and g.split()[0] != mine.split()[0] and int(g.split()[-1]) >= 10
                   for g in groups), groups
    with capsys.disabled():
        print(f"\n  [{e.dialect.name}] 200 cases by 4 workers (a spawned solver process each): {dt:.1f} s, "
              f"{200 / dt:.1f} cases/s, split {sorted(by_worker.values())}")


def test_worker_killed_mid_case_loses_nothing(settings, tmp_path, worker_procs):
    record = tmp_path / "record.jsonl"
    s = make_settings(tmp_path, settings.database_url, WOUNDSIM_LEASE_S=1.5)
    e, (job_id,) = submit_scenes(s, ["chunks=30 dt=0.1"])
    env = worker_env(s, record)
    a = worker_procs.start(env, "--processes", "1", log=tmp_path / "a.log")
    wait_for(lambda: (j := q.get_job(e, job_id))["status"] == "running" and j["progress"] > 0, 60,
             message="the first worker to run the case")
    # start the second worker only now, so the first one surely holds the case
    b = worker_procs.start(env, "--processes", "1", log=tmp_path / "b.log")
    first = q.get_job(e, job_id)
    assert first["worker"].split(":")[1] == str(a.pid)
    first_child = next(ev["pid"] for ev in read_record(record) if ev["event"] == "start")
    a.send_signal(signal.SIGKILL)
    a.wait(10)
    done = wait_for(lambda: (j := q.get_job(e, job_id))["status"] in ("successful", "failed") and j, 60,
                    message="the case to finish on the other worker")
    assert done["status"] == "successful", done
    assert done["attempts"] == 2 and done["worker"].split(":")[1] == str(b.pid)
    events = read_record(record)
    assert [ev["event"] for ev in events if ev["event"] in ("start", "done")] == ["start", "start", "done"]
    assert events[-1]["attempt"].startswith("attempt-2-")
    # the orphaned solver process of the killed worker stops at its next progress call
    wait_for(lambda: not _alive(first_child), 10, message="the orphaned solver process to exit")
    result = q.get_result(e, job_id)
    names = {f["name"] for f in result["files"]}
    assert {"summary.json", "result.vtkhdf", "web/manifest.json", "plots/depth.png"} <= names
    assert (s.results_dir / done["result_dir"] / "result.vtkhdf").is_file()
    assert len(list((s.results_dir / job_id).iterdir())) == 1        # the dead attempt's folder is gone
    assert worker_procs.stop_all() == [-signal.SIGKILL, 0]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:                          # a zombie counts as gone
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


def test_sigterm_releases_the_lease_and_another_worker_finishes(sqlite_settings, tmp_path, worker_procs):
    s = sqlite_settings
    record = tmp_path / "record.jsonl"
    e, (job_id,) = submit_scenes(s, ["chunks=200 dt=0.05"])
    env = worker_env(s, record)
    a = worker_procs.start(env, "--processes", "1", "--grace-s", "0.3", log=tmp_path / "a.log")
    wait_for(lambda: q.get_job(e, job_id)["progress"] > 0, 60, message="the case to run")
    a.send_signal(signal.SIGTERM)
    assert a.wait(20) == 0
    j = q.get_job(e, job_id)
    assert (j["status"], j["attempts"], j["lease_token"]) == ("accepted", 0, None)
    assert "worker shut down" in j["message"]
    assert not (s.results_dir / job_id).exists() or not any((s.results_dir / job_id).iterdir())
    with e.begin() as c:          # make the rerun short
        from sqlalchemy import update
        from app.models import jobs
        c.execute(update(jobs).where(jobs.c.id == job_id).values(inputs={**TINY_SCENE, "title": "chunks=2 dt=0"}))
    drain(s)
    assert q.get_job(e, job_id)["status"] == "successful"


def test_cancel_stops_a_running_solver(sqlite_settings, tmp_path, monkeypatch):
    monkeypatch.setenv("WOUNDSIM_TEST_RECORD", str(tmp_path / "record.jsonl"))
    s = sqlite_settings
    e, (job_id,) = submit_scenes(s, ["chunks=400 dt=0.05"])
    w, t = run_worker_in_thread(s)
    try:
        wait_for(lambda: q.get_job(e, job_id)["progress"] > 0, 60, message="the case to run")
        t0 = time.monotonic()
        assert q.cancel(e, job_id)["cancel_requested"]
        wait_for(lambda: q.get_job(e, job_id)["status"] == "dismissed", 20, message="dismissed")
        assert time.monotonic() - t0 < 10          # well before the 20 s the case would take
        assert [ev["event"] for ev in read_record(tmp_path / "record.jsonl")] == ["start", "cancelled"]
    finally:
        w.request_stop()
        w.request_stop()
        t.join(20)


@pytest.mark.parametrize("title, status, kind, attempts, text", [
    ("fail=case", "failed", "case", 1, "left the block through its side"),
    ("fail=system", "failed", "system", 2, "internal error in the solver (RuntimeError)"),
    ("fail=write-once", "successful", None, 2, None),
    ("fail=system-once", "successful", None, 2, None),
])
def test_failures_are_classified_and_system_failures_retried(sqlite_settings, title, status, kind, attempts, text,
                                                             monkeypatch):
    # a short back-off: the draining worker must wait for the retry rather than exit
    monkeypatch.setattr("worker.main.retry_delay_s", lambda attempts: 0.5)
    s = sqlite_settings
    e, (job_id,) = submit_scenes(s, [title], max_attempts=2)
    drain(s)
    j = q.get_job(e, job_id)
    assert (j["status"], j["failure_kind"], j["attempts"]) == (status, kind, attempts)
    if text:
        assert text in j["error"]
        assert "/srv/secret" not in j["error"] and "Traceback" not in j["error"]


def test_solver_process_that_dies_is_a_system_failure(sqlite_settings, monkeypatch):
    monkeypatch.setattr("worker.main.retry_delay_s", lambda attempts: 0.0)
    s = make_settings(sqlite_settings.data_dir.parent, WOUNDSIM_EXECUTOR="service_executor:die")
    e, (job_id,) = submit_scenes(s, ["t"], max_attempts=1)
    drain(s)
    j = q.get_job(e, job_id)
    assert (j["status"], j["failure_kind"]) == ("failed", "system")
    assert "killed by signal 9" in j["error"]


def test_worker_uses_spawned_processes(sqlite_settings):
    from worker.main import Worker
    assert Worker(sqlite_settings).ctx.get_start_method() == "spawn"


# ---- a result write that fails (disk full) -------------------------------------------------------

EXEC = "/processes/penetration/execution"
DISK_FULL_ERROR = "the result could not be written: no space left on device (ENOSPC) in the service's results folder"
RESULT_FILES = {"summary.json", "result.vtkhdf", "web/manifest.json", "web/step_0000.vtp", "plots/depth.png",
                "plots/depth.svg"}


def _files_under(path: Path) -> list[str]:
    return sorted(p.relative_to(path).as_posix() for p in path.rglob("*") if p.is_file()) if path.exists() else []


def test_disk_full_fails_the_job_clearly_keeps_the_store_consistent_and_a_resubmission_succeeds(
        tmp_path, fake_estimator, monkeypatch):
    monkeypatch.setattr("worker.main.retry_delay_s", lambda attempts: 0.0)
    monkeypatch.setenv("WOUNDSIM_TEST_RECORD", str(tmp_path / "record.jsonl"))
    s = make_settings(tmp_path, WOUNDSIM_MAX_ATTEMPTS=2)
    scene = {**TINY_SCENE, "title": "fail=disk-full chunks=2 dt=0"}
    with client_for(s) as c:
        e = c.app.state.engine
        (s.results_dir / DISK_FULL).write_text("always")             # every result write fails until freed
        jid = c.post(EXEC, json={"inputs": scene}, headers={"Idempotency-Key": "disk-1"}).json()["jobID"]
        drain(s)
        j = q.get_job(e, jid)
        # failed for a system reason, after every allowed attempt, with a message a user can act on
        assert (j["status"], j["failure_kind"], j["attempts"], j["max_attempts"]) == ("failed", "system", 2, 2)
        assert j["error"] == DISK_FULL_ERROR                          # no traceback, no path, no exception name
        # consistent: no lease, no result row, no half-written files left on the (full) disk
        assert (j["lease_token"], j["lease_expires"], j["result_dir"]) == (None, None, None)
        assert j["finished"] is not None and j["progress"] < 100
        assert q.get_result(e, jid) is None
        assert _files_under(s.results_dir / jid) == []
        assert [ev["event"] for ev in read_record(tmp_path / "record.jsonl")] == ["start", "disk-full"] * 2
        status = c.get(f"/jobs/{jid}").json()
        assert status["status"] == "failed" and status["failure"] == {"kind": "system", "message": DISK_FULL_ERROR}
        r = c.get(f"/jobs/{jid}/results")
        assert r.status_code == 404 and r.json()["type"].endswith("result-not-ready")
        assert "no space left on device" in r.json()["detail"]
        for name in ("result.vtkhdf", "web/step_0000.vtp", "summary.json"):
            assert c.get(f"/jobs/{jid}/files/{name}").status_code == 404
        assert c.get("/health").json()["jobs"] == {"accepted": 0, "running": 0}

        # the disk is freed; the same Idempotency-Key still names the failed submission, a new one reruns
        (s.results_dir / DISK_FULL).unlink()
        again = c.post(EXEC, json={"inputs": scene}, headers={"Idempotency-Key": "disk-1"})
        assert again.json()["jobID"] == jid and again.json()["status"] == "failed"
        retry = c.post(EXEC, json={"inputs": scene}, headers={"Idempotency-Key": "disk-2"})
        assert retry.status_code == 201 and retry.json()["jobID"] != jid
        drain(s)
        rid = retry.json()["jobID"]
        done = q.get_job(e, rid)
        assert (done["status"], done["attempts"]) == ("successful", 1)
        body = c.get(f"/jobs/{rid}/results").json()
        assert {f["name"] for f in body["files"]} == RESULT_FILES
        assert c.get(f"/jobs/{rid}/files/result.vtkhdf").content == RESULT_VTKHDF
        assert q.get_job(e, jid)["status"] == "failed" and q.list_jobs(e, None)[1] == 2


def test_disk_full_once_is_retried_by_the_queue_and_the_retry_succeeds(sqlite_settings, tmp_path, monkeypatch):
    monkeypatch.setattr("worker.main.retry_delay_s", lambda attempts: 2.0)
    monkeypatch.setenv("WOUNDSIM_TEST_RECORD", str(tmp_path / "record.jsonl"))
    s = sqlite_settings
    e, (jid,) = submit_scenes(s, ["fail=disk-full chunks=2 dt=0"], max_attempts=3)
    s.results_dir.mkdir(parents=True, exist_ok=True)
    (s.results_dir / DISK_FULL).write_text("1")                      # the next result write fails, then room again
    w, t = run_worker_in_thread(s, exit_when_idle=True)
    try:
        between = wait_for(lambda: (j := q.get_job(e, jid))["status"] == "accepted" and j["attempts"] == 1 and j,
                           30, interval=0.02, message="the job back in the queue after the failed write")
        assert between["message"] == "retrying after a system failure: " + DISK_FULL_ERROR
        assert (between["lease_token"], between["error"], between["progress"]) == (None, None, 0)
        assert q.get_result(e, jid) is None and _files_under(s.results_dir / jid) == []
        t.join(60)
        assert not t.is_alive()
    finally:
        if t.is_alive():
            w.request_stop()
            w.request_stop()
            t.join(20)
    j = q.get_job(e, jid)
    assert (j["status"], j["attempts"], j["failure_kind"], j["error"]) == ("successful", 2, None, None)
    assert Path(j["result_dir"]).name.startswith("attempt-2-")
    assert {f["name"] for f in q.get_result(e, jid)["files"]} == RESULT_FILES
    assert (s.results_dir / j["result_dir"] / "result.vtkhdf").read_bytes() == RESULT_VTKHDF
    assert [p.name for p in (s.results_dir / jid).iterdir()] == [Path(j["result_dir"]).name]
    assert [ev["event"] for ev in read_record(tmp_path / "record.jsonl")] == ["start", "disk-full", "start", "done"]


def test_a_result_folder_that_cannot_be_created_is_a_clear_system_failure_and_retried(sqlite_settings,
                                                                                      monkeypatch):
    import worker.main as wm
    monkeypatch.setattr(wm, "retry_delay_s", lambda attempts: 0.0)
    real_mkdir, real_fail, calls, failures = wm.make_result_dir, q.fail, [], []

    def full_once(path):
        calls.append(path)
        if len(calls) == 1:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        real_mkdir(path)

    def recording_fail(*args, **kw):
        failures.append((kw["kind"], kw["error"]))
        return real_fail(*args, **kw)

    monkeypatch.setattr(wm, "make_result_dir", full_once)
    monkeypatch.setattr(q, "fail", recording_fail)
    s = sqlite_settings
    e, (jid,) = submit_scenes(s, ["chunks=1 dt=0"], max_attempts=2)
    drain(s)
    assert failures == [("system", "the result folder could not be created: no space left on device (ENOSPC)")]
    j = q.get_job(e, jid)
    assert (j["status"], j["attempts"]) == ("successful", 2) and len(calls) == 2
