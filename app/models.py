"""Tables of the job store (SQLAlchemy Core; Alembic migrations in app/migrations mirror them).

Times are seconds since the epoch (double precision) taken from the database clock
(`queue.db_now()`), so worker hosts with skewed clocks still agree on lease expiry.
"""
from __future__ import annotations

from sqlalchemy import (JSON, Boolean, Column, Double, ForeignKey, Index, Integer, MetaData, String, Table, Text,
                        text)

metadata = MetaData()

JOB_STATUSES = ("accepted", "running", "successful", "failed", "dismissed")
TERMINAL_STATUSES = ("successful", "failed", "dismissed")
FAILURE_KINDS = ("case", "system")

jobs = Table(
    "jobs", metadata,
    Column("id", String(36), primary_key=True),
    Column("process_id", String(64), nullable=False),
    Column("owner", String(200), nullable=False, server_default=""),   # "" = no authentication
    Column("status", String(16), nullable=False),
    Column("inputs", JSON, nullable=False),                             # the validated scene
    Column("estimate", JSON),                                           # estimate_scene() at submission
    Column("idempotency_key", String(200)),
    Column("request_hash", String(64)),
    Column("priority", Integer, nullable=False, server_default=text("0")),
    Column("attempts", Integer, nullable=False, server_default=text("0")),
    Column("max_attempts", Integer, nullable=False),
    Column("run_after", Double, nullable=False),
    # lease: held iff lease_token matches and lease_expires is in the future
    Column("lease_token", String(64)),
    Column("lease_expires", Double),
    Column("worker", String(200)),                                      # host:pid of the lease holder
    Column("heartbeat_at", Double),
    Column("cancel_requested", Boolean, nullable=False, server_default=text("false")),
    Column("progress", Integer, nullable=False, server_default=text("0")),   # 0–100
    Column("progress_info", JSON),                                      # last progress dict of the solver
    Column("message", Text),
    Column("failure_kind", String(16)),                                 # "case" | "system"
    Column("error", Text),                                              # message for the user
    Column("result_dir", Text),                                         # relative to the results folder
    Column("seq", Integer, nullable=False, server_default=text("0")),  # bumped on every visible change
    # submission order: 1 + the largest so far, set in the insert; the database clock ticks in
    # milliseconds on SQLite, so two quick submissions can share `created` and FIFO needs this
    Column("submit_order", Integer, nullable=False, server_default=text("0")),
    Column("created", Double, nullable=False),
    Column("started", Double),
    Column("finished", Double),
    Column("updated", Double, nullable=False),
    Index("ix_jobs_claim", "status", "priority", "run_after"),
    Index("ix_jobs_owner_created", "owner", "created"),
    Index("uq_jobs_owner_idempotency", "owner", "idempotency_key", unique=True),
)

results = Table(
    "results", metadata,
    Column("job_id", String(36), ForeignKey("jobs.id", ondelete="CASCADE"), primary_key=True),
    Column("summary", JSON, nullable=False),   # summary.json of the run
    Column("files", JSON, nullable=False),     # [{name, size, media_type}] relative to the job's result dir
    Column("created", Double, nullable=False),
)

workers = Table(
    "workers", metadata,
    Column("id", String(200), primary_key=True),       # host:pid:random
    Column("host", String(200), nullable=False),
    Column("pid", Integer, nullable=False),
    Column("processes", Integer, nullable=False),
    Column("version", String(40), nullable=False),
    Column("started", Double, nullable=False),
    Column("heartbeat_at", Double, nullable=False),
    Column("stopped", Double),
)
