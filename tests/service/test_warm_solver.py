"""A worker's idle slot keeps its next solver process started with the executor's libraries loaded
(WOUNDSIM_WARM_SOLVER, worker.main / worker.runner): a case claimed then runs in that process, which had
loaded before the case was even submitted; each case still gets a process of its own; a waiting process
that died is replaced; a stopping worker leaves none behind; with the setting off, the process starts at
the claim. (The real executor's preload, solver.run.preload, takes 2.5 s of a fresh process.)"""
from __future__ import annotations

import os
import time

import pytest

from app import queue as q
from app.db import make_engine, migrate
from app.settings import SettingsError
from service_helpers import TINY_SCENE, make_settings, run_worker_in_thread, wait_for
from service_executor import read_record


def _submit(settings, title="chunks=2 dt=0.01"):
    e = make_engine(settings.database_url)
    migrate(e)
    job, _ = q.submit(e, process_id="penetration", owner="", inputs={**TINY_SCENE, "title": title}, estimate=None,
                      max_attempts=1)
    return e, job["id"]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:       # a zombie (exited, not yet reaped) counts as gone
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split(") ", 1)[1][0] != "Z"
    except OSError:
        return False


def _events(record, kind):
    return [ev for ev in read_record(record) if ev["event"] == kind]


def _stop(worker, thread):
    worker.request_stop()
    worker.request_stop()
    thread.join(20)
    assert not thread.is_alive()


def test_a_case_claimed_by_an_idle_worker_runs_in_the_process_it_loaded_beforehand(tmp_path, monkeypatch):
    record = tmp_path / "record.jsonl"
    monkeypatch.setenv("WOUNDSIM_TEST_RECORD", str(record))
    s = make_settings(tmp_path, WOUNDSIM_EXECUTOR="warm_executor:run")
    assert s.warm_solver
    migrate(make_engine(s.database_url))
    w, t = run_worker_in_thread(s)
    try:
        wait_for(lambda: _events(record, "preload"), 60, message="the idle slot's solver process to load")
        waiting = _events(record, "preload")[0]
        submitted = time.time()
        e, first = _submit(s)
        wait_for(lambda: q.get_job(e, first)["status"] == "successful", 60, message="the first case")
        start = _events(record, "start")[0]
        assert start["pid"] == waiting["pid"]             # the process that loaded before the submission
        assert waiting["t"] < submitted
        # the slot starts its next process after the case; the next case runs there, not in the first one
        wait_for(lambda: len(_events(record, "preload")) == 2, 60, message="the next solver process")
        e, second = _submit(s)
        wait_for(lambda: q.get_job(e, second)["status"] == "successful", 60, message="the second case")
        starts = _events(record, "start")
        assert starts[1]["pid"] == _events(record, "preload")[1]["pid"] != starts[0]["pid"]
        assert not _alive(starts[0]["pid"])
        wait_for(lambda: len(_events(record, "preload")) == 3, 60, message="the third solver process")
        spare = _events(record, "preload")[-1]["pid"]
        assert _alive(spare)
    finally:
        _stop(w, t)
    wait_for(lambda: not _alive(spare), 10, message="the waiting solver process to end with its worker")


def test_a_waiting_solver_process_that_died_is_replaced_and_the_case_runs(tmp_path, monkeypatch):
    record = tmp_path / "record.jsonl"
    monkeypatch.setenv("WOUNDSIM_TEST_RECORD", str(record))
    s = make_settings(tmp_path, WOUNDSIM_EXECUTOR="warm_executor:run")
    migrate(make_engine(s.database_url))
    w, t = run_worker_in_thread(s)
    try:
        wait_for(lambda: _events(record, "preload"), 60, message="the idle slot's solver process to load")
        killed = _events(record, "preload")[0]["pid"]
        os.kill(killed, 9)
        wait_for(lambda: not _alive(killed), 10, message="the waiting process to die")
        e, job = _submit(s)
        wait_for(lambda: q.get_job(e, job)["status"] in ("successful", "failed"), 60, message="the case")
        assert q.get_job(e, job)["status"] == "successful"
        assert _events(record, "start")[0]["pid"] != killed
    finally:
        _stop(w, t)


def test_with_the_setting_off_the_solver_process_starts_at_the_claim(tmp_path, monkeypatch):
    record = tmp_path / "record.jsonl"
    monkeypatch.setenv("WOUNDSIM_TEST_RECORD", str(record))
    s = make_settings(tmp_path, WOUNDSIM_EXECUTOR="warm_executor:run", WOUNDSIM_WARM_SOLVER="0")
    assert not s.warm_solver
    migrate(make_engine(s.database_url))
    w, t = run_worker_in_thread(s)
    try:
        time.sleep(1.5)                         # long enough for a waiting process to have loaded
        assert _events(record, "preload") == []
        submitted = time.time()
        e, job = _submit(s)
        wait_for(lambda: q.get_job(e, job)["status"] == "successful", 60, message="the case")
        (loaded,) = _events(record, "preload")
        assert loaded["t"] > submitted and loaded["pid"] == _events(record, "start")[0]["pid"]
        time.sleep(1.0)
        assert len(_events(record, "preload")) == 1     # no process waits for the next case
    finally:
        _stop(w, t)


def test_an_executor_that_cannot_be_loaded_fails_its_case_as_a_system_failure(tmp_path):
    s = make_settings(tmp_path, WOUNDSIM_EXECUTOR="no_such_module_here:run")
    e, job = _submit(s)
    w, t = run_worker_in_thread(s)
    try:
        wait_for(lambda: q.get_job(e, job)["status"] == "failed", 60, message="the case to fail")
        j = q.get_job(e, job)
        assert j["failure_kind"] == "system"
        assert "the executor could not be loaded" in j["error"] and "Traceback" not in j["error"]
    finally:
        _stop(w, t)


@pytest.mark.parametrize("raw", ["yes", "2", "true"])
def test_the_setting_takes_0_or_1_only(tmp_path, raw):
    with pytest.raises(SettingsError, match="WOUNDSIM_WARM_SOLVER"):
        make_settings(tmp_path, WOUNDSIM_WARM_SOLVER=raw)
