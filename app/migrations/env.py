"""Alembic environment: runs on the connection `app.db.migrate` hands over (never from alembic.ini)."""
from alembic import context
from sqlalchemy import text

from app.db import MIGRATION_LOCK_KEY
from app.models import metadata

conn = context.config.attributes.get("connection")
if conn is None:
    raise RuntimeError("run migrations through app.db.migrate(engine) (it passes the connection)")

context.configure(connection=conn, target_metadata=metadata, transactional_ddl=True,
                  render_as_batch=conn.dialect.name == "sqlite")
with context.begin_transaction():
    if conn.dialect.name == "postgresql":
        # one migrator at a time when several hosts start together; SQLite serialises through BEGIN IMMEDIATE
        conn.execute(text("SELECT pg_advisory_xact_lock(:k)"), {"k": MIGRATION_LOCK_KEY})
    context.run_migrations()
