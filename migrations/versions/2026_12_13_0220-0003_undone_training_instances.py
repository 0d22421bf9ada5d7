"""Training instances the instructor undid: kept, left out of rebuilds.

Revision ID: 0003
Revises: 0002
Create Date: 2026-12-13 02:20:54.069542
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0003"
down_revision: str | None = "0002"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("training_instance", schema=None) as batch_op:
        batch_op.add_column(
            sa.Column("revoked", sa.Boolean(), server_default=sa.false(), nullable=False)
        )


def downgrade() -> None:
    with op.batch_alter_table("training_instance", schema=None) as batch_op:
        batch_op.drop_column("revoked")
