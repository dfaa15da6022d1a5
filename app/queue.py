"""The job queue: submit, claim, heartbeat, finish, fail, release, cancel. Shared by API and worker.

Pure SQLAlchemy Core, one code path for SQLite and PostgreSQL:

* **claim** is one `UPDATE jobs … WHERE id = (SELECT id … LIMIT 1 FOR UPDATE SKIP LOCKED) RETURNING …`.
  PostgreSQL skips rows other workers hold; on SQLite the dialect drops the lock clause and the
  transaction is `BEGIN IMMEDIATE` (app.db), so claims are serialised.
* a claim is a **lease**: a fresh random `lease_token` and `lease_expires`, renewed by `heartbeat`.
  The lease is held while the token matches *and* it has not expired (database clock). Every write a
  worker makes about its job (heartbeat, progress, finish, fail, release) is fenced on that, so a
  worker that lost its lease can change nothing.
* an expired lease makes the job claimable again, until `max_attempts` starts; after that the
  reaper (run with every claim) marks it failed with failure_kind "system".
* cancelling a queued job dismisses it at once; a running job gets `cancel_requested`, which the
  worker reads with each heartbeat and hands to the solver as its `should_cancel`.
"""
from __future__ import annotations

import uuid
from dataclasses import dataclass
from typing import Any, Iterable

from sqlalchemy import Double, Engine, and_, case, false, func, insert, or_, select, true, update
from sqlalchemy.exc import IntegrityError
from sqlalchemy.ext.compiler import compiles
from sqlalchemy.sql.expression import FunctionElement

from app.db import readonly
from app.models import TERMINAL_STATUSES, jobs, results, workers


class db_now(FunctionElement):
    """Seconds since the epoch by the database's clock (one clock for every worker host)."""
    type = Double()
    inherit_cache = True


@compiles(db_now)
def _now_sqlite(element, compiler, **kw):
    return "((julianday('now') - 2440587.5) * 86400.0)"


@compiles(db_now, "postgresql")
def _now_pg(element, compiler, **kw):
    return "CAST(EXTRACT(EPOCH FROM clock_timestamp()) AS DOUBLE PRECISION)"


class IdempotencyConflict(Exception):
    """The Idempotency-Key was used before with a different request body."""

    def __init__(self, job: dict):
        self.job = job
        super().__init__(f"Idempotency-Key already used for job {job['id']} with a different request")


@dataclass(frozen=True)
class Claim:
    job_id: str
    token: str
    attempts: int
    max_attempts: int
    inputs: dict
    lease_expires: float


@dataclass(frozen=True)
class Heartbeat:
    held: bool                 # False: the lease is lost, stop the case and write nothing more
    cancel_requested: bool


def _held(job_id: str, token: str):
    """The fence: this job, this lease, still running, not expired."""
    return and_(jobs.c.id == job_id, jobs.c.lease_token == token, jobs.c.status == "running",
                jobs.c.lease_expires >= db_now())


_CLEAR_LEASE = {"lease_token": None, "lease_expires": None}


def _job_dict(row) -> dict:
    return dict(row._mapping)


# ---- API side ---------------------------------------------------------------------------------

def submit(engine: Engine, *, process_id: str, owner: str, inputs: dict, estimate: dict | None,
           max_attempts: int, idempotency_key: str | None = None, request_hash: str | None = None,
           priority: int = 0) -> tuple[dict, bool]:
    """Queue a job. Returns (job, created); a replayed Idempotency-Key returns the first job and False."""
    job_id = str(uuid.uuid4())
    now = db_now()
    values = dict(id=job_id, process_id=process_id, owner=owner, status="accepted", inputs=inputs,
                  estimate=estimate, idempotency_key=idempotency_key, request_hash=request_hash,
                  priority=priority, attempts=0, max_attempts=max_attempts, run_after=now,
                  cancel_requested=False, progress=0, message="queued", seq=1,
                  created=now, updated=now,
                  submit_order=select(func.coalesce(func.max(jobs.c.submit_order), 0) + 1).scalar_subquery())
    try:
        with engine.begin() as c:
            row = c.execute(insert(jobs).values(**values).returning(*jobs.c)).one()
        return _job_dict(row), True
    except IntegrityError:
        if idempotency_key is None:
            raise
    with readonly(engine) as c:
        row = c.execute(select(jobs).where(jobs.c.owner == owner,
                                           jobs.c.idempotency_key == idempotency_key)).one()
    job = _job_dict(row)
    if job["request_hash"] != request_hash:
        raise IdempotencyConflict(job)
    return job, False


def find_idempotent(engine: Engine, owner: str, idempotency_key: str) -> dict | None:
    with readonly(engine) as c:
        row = c.execute(select(jobs).where(jobs.c.owner == owner,
                                           jobs.c.idempotency_key == idempotency_key)).first()
    return None if row is None else _job_dict(row)


def get_job(engine: Engine, job_id: str, owner: str | None = None) -> dict | None:
    """The job, or None if it does not exist or belongs to another owner (owner None: any)."""
    cond = [jobs.c.id == job_id]
    if owner is not None:
        cond.append(jobs.c.owner == owner)
    with readonly(engine) as c:
        row = c.execute(select(jobs).where(*cond)).first()
    return None if row is None else _job_dict(row)


def job_seq(engine: Engine, job_id: str) -> tuple[int, str] | None:
    """(seq, status): a cheap poll for change (server-sent events)."""
    with readonly(engine) as c:
        row = c.execute(select(jobs.c.seq, jobs.c.status).where(jobs.c.id == job_id)).first()
    return None if row is None else (row.seq, row.status)


def list_jobs(engine: Engine, owner: str | None, statuses: Iterable[str] = (), process_id: str | None = None,
              limit: int = 50, offset: int = 0) -> tuple[list[dict], int]:
    cond = []
    if owner is not None:
        cond.append(jobs.c.owner == owner)
    statuses = list(statuses)
    if statuses:
        cond.append(jobs.c.status.in_(statuses))
    if process_id:
        cond.append(jobs.c.process_id == process_id)
    with readonly(engine) as c:
        total = c.execute(select(func.count()).select_from(jobs).where(*cond)).scalar_one()
        rows = c.execute(select(jobs).where(*cond).order_by(jobs.c.created.desc(), jobs.c.submit_order.desc(), jobs.c.id)
                         .limit(limit).offset(offset)).all()
    return [_job_dict(r) for r in rows], total


def get_result(engine: Engine, job_id: str) -> dict | None:
    with readonly(engine) as c:
        row = c.execute(select(results).where(results.c.job_id == job_id)).first()
    return None if row is None else _job_dict(row)


def cancel(engine: Engine, job_id: str, owner: str | None = None) -> dict | None:
    """Dismiss a queued job now; flag a running one for its worker. Returns the job after the change."""
    cond = [jobs.c.id == job_id] + ([jobs.c.owner == owner] if owner is not None else [])
    now = db_now()
    with engine.begin() as c:
        c.execute(update(jobs).where(*cond, jobs.c.status == "accepted")
                  .values(status="dismissed", message="cancelled before it started", finished=now,
                          updated=now, seq=jobs.c.seq + 1, **_CLEAR_LEASE))
        c.execute(update(jobs).where(*cond, jobs.c.status == "running", jobs.c.cancel_requested == false())
                  .values(cancel_requested=True, message="cancellation requested", updated=now,
                          seq=jobs.c.seq + 1))
        row = c.execute(select(jobs).where(*cond)).first()
    return None if row is None else _job_dict(row)


def queue_position(engine: Engine, job: dict) -> int:
    """How many accepted jobs would be claimed before this one."""
    with readonly(engine) as c:
        return c.execute(select(func.count()).select_from(jobs).where(
            jobs.c.status == "accepted",
            or_(jobs.c.priority > job["priority"],
                and_(jobs.c.priority == job["priority"], jobs.c.submit_order < job["submit_order"])))).scalar_one()


# ---- worker side ------------------------------------------------------------------------------

def _reap(c) -> int:
    """Settle running jobs whose lease expired and that must not be claimed again."""
    now = db_now()
    expired = and_(jobs.c.status == "running", jobs.c.lease_expires < now)
    n = 0
    for cond, values in (
        (jobs.c.cancel_requested == true(),
         dict(status="dismissed", message="cancelled (its worker stopped before acknowledging)")),
        (jobs.c.attempts >= jobs.c.max_attempts,
         dict(status="failed", failure_kind="system",
              error="the case's worker was lost on every allowed attempt (process killed, out of memory or "
                    "host down), so it was not started again",
              message="failed: worker lost")),
    ):
        ids = (select(jobs.c.id).where(expired, cond).with_for_update(skip_locked=True)).scalar_subquery()
        n += c.execute(update(jobs).where(jobs.c.id.in_(ids), expired, cond)
                       .values(finished=now, updated=now, seq=jobs.c.seq + 1, **_CLEAR_LEASE, **values)).rowcount
    return n


def claim(engine: Engine, worker: str, lease_s: float) -> Claim | None:
    """Take the next job (or one whose lease expired) with a fresh lease; None when there is none."""
    now = db_now()
    token = uuid.uuid4().hex
    claimable = or_(
        and_(jobs.c.status == "accepted", jobs.c.run_after <= now),
        and_(jobs.c.status == "running", jobs.c.lease_expires < now,
             jobs.c.attempts < jobs.c.max_attempts, jobs.c.cancel_requested == false()),
    )
    next_id = (select(jobs.c.id).where(claimable)
               .order_by(jobs.c.priority.desc(), jobs.c.submit_order, jobs.c.created, jobs.c.id)
               .limit(1).with_for_update(skip_locked=True).scalar_subquery())
    stmt = (update(jobs).where(jobs.c.id == next_id, claimable)
            .values(status="running", lease_token=token, lease_expires=now + lease_s, worker=worker,
                    heartbeat_at=now, attempts=jobs.c.attempts + 1,
                    started=func.coalesce(jobs.c.started, now), progress=0, progress_info=None,
                    message=f"running on {worker}", updated=now, seq=jobs.c.seq + 1)
            .returning(jobs.c.id, jobs.c.attempts, jobs.c.max_attempts, jobs.c.inputs, jobs.c.lease_expires))
    with engine.begin() as c:
        _reap(c)
        row = c.execute(stmt).first()
    if row is None:
        return None
    return Claim(job_id=row.id, token=token, attempts=row.attempts, max_attempts=row.max_attempts,
                 inputs=row.inputs, lease_expires=row.lease_expires)


def heartbeat(engine: Engine, job_id: str, token: str, lease_s: float, *, progress: int | None = None,
              info: dict | None = None, message: str | None = None) -> Heartbeat:
    """Renew the lease and optionally record progress; tells whether the lease is still held and
    whether cancellation was asked for."""
    now = db_now()
    values: dict[str, Any] = dict(lease_expires=now + lease_s, heartbeat_at=now)
    if progress is not None:
        values.update(progress=max(0, min(99, int(progress))), progress_info=info, updated=now,
                      seq=jobs.c.seq + 1)
        if message:
            values["message"] = message[:500]
    with engine.begin() as c:
        row = c.execute(update(jobs).where(_held(job_id, token)).values(**values)
                        .returning(jobs.c.cancel_requested)).first()
    if row is None:
        return Heartbeat(held=False, cancel_requested=False)
    return Heartbeat(held=True, cancel_requested=bool(row.cancel_requested))


def finish(engine: Engine, job_id: str, token: str, *, result_dir: str, summary: dict, files: list[dict]) -> bool:
    """Mark the job successful and store its result, only while the lease is held."""
    now = db_now()
    with engine.begin() as c:
        row = c.execute(update(jobs).where(_held(job_id, token))
                        .values(status="successful", progress=100, message="finished", finished=now,
                                updated=now, result_dir=result_dir, failure_kind=None, error=None,
                                seq=jobs.c.seq + 1, **_CLEAR_LEASE)
                        .returning(jobs.c.id)).first()
        if row is None:
            return False
        c.execute(insert(results).values(job_id=job_id, summary=summary, files=files, created=now))
    return True


def fail(engine: Engine, job_id: str, token: str, *, kind: str, error: str, retry_delay_s: float = 0.0) -> str | None:
    """Record a failure. A system failure with attempts left goes back to the queue (after
    retry_delay_s); otherwise the job fails. Returns the new status, or None if the lease was lost."""
    assert kind in ("case", "system")
    now = db_now()
    error = error[:4000]
    with engine.begin() as c:
        if kind == "system":
            row = c.execute(update(jobs).where(_held(job_id, token), jobs.c.attempts < jobs.c.max_attempts)
                            .values(status="accepted", run_after=now + retry_delay_s, progress=0,
                                    message=("retrying after a system failure: " + error)[:500],
                                    updated=now, seq=jobs.c.seq + 1, **_CLEAR_LEASE)
                            .returning(jobs.c.id)).first()
            if row is not None:
                return "accepted"
        row = c.execute(update(jobs).where(_held(job_id, token))
                        .values(status="failed", failure_kind=kind, error=error,
                                message="failed: " + ("the case could not be simulated" if kind == "case"
                                                      else "system failure"),
                                finished=now, updated=now, seq=jobs.c.seq + 1, **_CLEAR_LEASE)
                        .returning(jobs.c.id)).first()
    return None if row is None else "failed"


def dismiss(engine: Engine, job_id: str, token: str, message: str = "cancelled") -> bool:
    """The worker stopped the case on request."""
    now = db_now()
    with engine.begin() as c:
        row = c.execute(update(jobs).where(_held(job_id, token))
                        .values(status="dismissed", message=message, finished=now, updated=now,
                                seq=jobs.c.seq + 1, **_CLEAR_LEASE)
                        .returning(jobs.c.id)).first()
    return row is not None


def release(engine: Engine, job_id: str, token: str, message: str = "returned to the queue: worker shut down") -> bool:
    """Give a job back without counting the attempt (clean worker shutdown)."""
    now = db_now()
    with engine.begin() as c:
        row = c.execute(update(jobs).where(_held(job_id, token))
                        .values(status="accepted", run_after=now, progress=0, progress_info=None,
                                attempts=case((jobs.c.attempts > 0, jobs.c.attempts - 1), else_=0),
                                message=message, updated=now, seq=jobs.c.seq + 1, **_CLEAR_LEASE)
                        .returning(jobs.c.id)).first()
    return row is not None


# ---- worker registry (visibility only; correctness rests on the leases) ----------------------

def register_worker(engine: Engine, worker_id: str, host: str, pid: int, processes: int, version: str) -> None:
    now = db_now()
    with engine.begin() as c:
        c.execute(insert(workers).values(id=worker_id, host=host, pid=pid, processes=processes, version=version,
                                         started=now, heartbeat_at=now))


def worker_alive(engine: Engine, worker_id: str) -> None:
    with engine.begin() as c:
        c.execute(update(workers).where(workers.c.id == worker_id).values(heartbeat_at=db_now()))


def worker_stopped(engine: Engine, worker_id: str) -> None:
    with engine.begin() as c:
        c.execute(update(workers).where(workers.c.id == worker_id).values(stopped=db_now()))


def live_workers(engine: Engine, within_s: float) -> list[dict]:
    with readonly(engine) as c:
        rows = c.execute(select(workers).where(workers.c.stopped.is_(None),
                                               workers.c.heartbeat_at >= db_now() - within_s)
                         .order_by(workers.c.started)).all()
    return [_job_dict(r) for r in rows]


def is_terminal(status: str) -> bool:
    return status in TERMINAL_STATUSES
