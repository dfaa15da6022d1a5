"""Engines for SQLite (default, one host) and PostgreSQL (many hosts), and start-up migrations.

SQLite: WAL journal, bounded busy timeout, and write transactions opened with `BEGIN IMMEDIATE`
so two writers never deadlock on a lock upgrade. Read-only work uses `readonly(engine)`, which opens
a deferred transaction (WAL readers never block). PostgreSQL: psycopg 3 with connect, statement
and lock timeouts, so no request waits on the database without bound.
"""
from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Iterator

from sqlalchemy import Connection, Engine, create_engine, event
from sqlalchemy.engine import make_url

SQLITE_BUSY_TIMEOUT_S = 15.0
PG_CONNECT_TIMEOUT_S = 10
PG_STATEMENT_TIMEOUT_MS = 30_000
PG_LOCK_TIMEOUT_MS = 15_000
MIGRATION_LOCK_KEY = 0x776F756E64   # pg advisory lock held while migrating ("wound")


def make_engine(url: str) -> Engine:
    u = make_url(url)
    if u.get_backend_name() == "sqlite":
        if u.database and u.database != ":memory:":
            Path(u.database).parent.mkdir(parents=True, exist_ok=True)
        # pool_size: a connection for every worker thread that reads at once; past the default 5, each
        # extra one was opened (four PRAGMAs) and closed again per request under load
        engine = create_engine(url, connect_args={"timeout": SQLITE_BUSY_TIMEOUT_S, "check_same_thread": False},
                               pool_pre_ping=False, pool_size=16, max_overflow=16)

        @event.listens_for(engine, "connect")
        def _on_connect(dbapi_conn, _record):
            dbapi_conn.isolation_level = None      # we emit BEGIN ourselves (pysqlite's own is DEFERRED)
            cur = dbapi_conn.cursor()
            cur.execute("PRAGMA journal_mode=WAL")
            cur.execute(f"PRAGMA busy_timeout={int(SQLITE_BUSY_TIMEOUT_S * 1000)}")
            cur.execute("PRAGMA foreign_keys=ON")
            cur.execute("PRAGMA synchronous=NORMAL")  # safe with WAL; a power cut loses at most the last commits
            cur.close()

        @event.listens_for(engine, "begin")
        def _on_begin(conn: Connection):
            if conn.get_execution_options().get("woundsim_readonly"):
                conn.exec_driver_sql("BEGIN")
            else:
                conn.exec_driver_sql("BEGIN IMMEDIATE")
        return engine

    if u.get_backend_name() == "postgresql":
        if u.drivername == "postgresql":
            u = u.set(drivername="postgresql+psycopg")
        options = f"-c statement_timeout={PG_STATEMENT_TIMEOUT_MS} -c lock_timeout={PG_LOCK_TIMEOUT_MS}"
        existing = u.query.get("options")
        if existing:
            options = f"{existing} {options}"
        u = u.update_query_dict({"options": options, "connect_timeout": str(PG_CONNECT_TIMEOUT_S)})
        return create_engine(u, pool_size=5, max_overflow=10, pool_timeout=10, pool_pre_ping=True)
    raise ValueError(f"unsupported database URL {url!r}: use sqlite:/// or postgresql+psycopg://")


@contextlib.contextmanager
def readonly(engine: Engine) -> Iterator[Connection]:
    """A read transaction; on SQLite it takes no write lock."""
    with engine.connect() as conn:
        conn = conn.execution_options(woundsim_readonly=True)
        with conn.begin():
            yield conn


def migrate(engine: Engine) -> None:
    """`alembic upgrade head`, safe to run from many processes at once."""
    from alembic import command
    from alembic.config import Config

    cfg = Config()
    cfg.set_main_option("script_location", str(Path(__file__).with_name("migrations")))
    with engine.connect() as conn:
        cfg.attributes["connection"] = conn
        command.upgrade(cfg, "head")
        conn.commit()
