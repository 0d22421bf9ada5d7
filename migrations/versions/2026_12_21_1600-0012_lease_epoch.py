"""A session lease counts its owners (`epoch`): the fencing token every write of the session checks.

Revision ID: 0012
Revises: 0011
Create Date: 2026-12-21 16:00:00.000000

Under load a process whose writer stalled past the lease lost its sessions to another process
and, waking, wrote on with the seqs the new owner was writing (issue 31: 71 `UniqueViolation`s
on (session_id, seq) in one two-process bench). A lease taken over gets the next epoch; a write
whose epoch is not the lease's is refused in its own transaction. Leases live while their
session runs: those there at the upgrade are each at their first epoch.
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0012"
down_revision: str | None = "0011"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("session_lease", schema=None) as batch_op:
        batch_op.add_column(
            sa.Column("epoch", sa.Integer(), server_default=sa.text("1"), nullable=False)
        )


def downgrade() -> None:
    with op.batch_alter_table("session_lease", schema=None) as batch_op:
        batch_op.drop_column("epoch")
