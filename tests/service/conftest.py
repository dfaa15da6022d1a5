"""Fixtures of the service tests: databases (SQLite file, real PostgreSQL schema), the estimator, workers."""
from __future__ import annotations

import os
import uuid

import pytest

from service_helpers import HERE, PG_URL, REPO, WorkerProcs, fake_estimate, make_settings



@pytest.fixture
def fake_estimator(monkeypatch):
    """solver.estimate may not exist yet: stand in with its documented contract."""
    from app import estimates
    monkeypatch.setattr(estimates, "estimate", fake_estimate)
    return fake_estimate


@pytest.fixture(scope="session")
def pg_base():
    """A schema of this session in the real PostgreSQL `test` database, dropped at the end."""
    from sqlalchemy import create_engine, text
    schema = f"ws_test_{uuid.uuid4().hex[:10]}"
    try:
        admin = create_engine(PG_URL, connect_args={"connect_timeout": 5})
        with admin.begin() as c:
            c.execute(text(f'CREATE SCHEMA "{schema}"'))
    except Exception as exc:  # noqa: BLE001
        pytest.skip(f"PostgreSQL not reachable at {PG_URL} ({exc.__class__.__name__}); start it with "
                    "`pg_ctlcluster --skip-systemctl-redirect 15 main start`")
    yield admin, schema
    with admin.begin() as c:
        c.execute(text(f'DROP SCHEMA "{schema}" CASCADE'))
    admin.dispose()


@pytest.fixture
def pg_url(pg_base):
    """A URL whose search_path is a fresh schema of this test."""
    from sqlalchemy import text
    admin, base = pg_base
    schema = f"{base}_{uuid.uuid4().hex[:6]}"
    with admin.begin() as c:
        c.execute(text(f'CREATE SCHEMA "{schema}"'))
    yield f"{PG_URL}?options=-csearch_path%3D{schema}"
    with admin.begin() as c:
        c.execute(text(f'DROP SCHEMA "{schema}" CASCADE'))


@pytest.fixture(params=["sqlite", "postgresql"])
def db_url(request, tmp_path):
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'data' / 'woundsim.db'}"
    return request.getfixturevalue("pg_url")


@pytest.fixture
def settings(tmp_path, db_url):
    return make_settings(tmp_path, db_url)


@pytest.fixture
def sqlite_settings(tmp_path):
    return make_settings(tmp_path)


@pytest.fixture(autouse=True)
def executor_path(monkeypatch):
    """Spawned solver processes and worker subprocesses find the test executor."""
    monkeypatch.syspath_prepend(str(HERE))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(p for p in (str(HERE), str(REPO), os.environ.get("PYTHONPATH"))
                                                     if p))


@pytest.fixture
def worker_procs():
    wp = WorkerProcs()
    yield wp
    wp.kill_all()
