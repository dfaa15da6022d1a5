"""jobs.submit_order: strict submission order for FIFO claims (SQLite's clock ticks in milliseconds)

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-16
"""
import sqlalchemy as sa
from alembic import op

revision = "0002"
down_revision = "0001"
branch_labels = None
depends_on = None


def upgrade() -> None:
    with op.batch_alter_table("jobs") as batch:
        batch.add_column(sa.Column("submit_order", sa.Integer, nullable=False, server_default=sa.text("0")))
    # jobs queued before this revision keep their order by creation time
    op.execute("UPDATE jobs SET submit_order = (SELECT COUNT(*) FROM jobs AS earlier "
               "WHERE earlier.created < jobs.created OR (earlier.created = jobs.created AND earlier.id <= jobs.id))")


def downgrade() -> None:
    with op.batch_alter_table("jobs") as batch:
        batch.drop_column("submit_order")
