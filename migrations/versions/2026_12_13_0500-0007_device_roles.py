"""Devices have a role: sensor (as before), a paired kiosk, or a robot adapter.

Revision ID: 0007
Revises: 0006
Create Date: 2026-12-13 05:00:00.000000
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0007"
down_revision: str | None = "0006"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("device", schema=None) as batch_op:
        batch_op.add_column(
            sa.Column("role", sa.String(length=16), server_default="sensor", nullable=False)
        )
        batch_op.create_check_constraint(
            op.f("ck_device_role_known"), "role IN ('sensor', 'kiosk', 'robot')"
        )


def downgrade() -> None:
    with op.batch_alter_table("device", schema=None) as batch_op:
        batch_op.drop_constraint(op.f("ck_device_role_known"), type_="check")
        batch_op.drop_column("role")
