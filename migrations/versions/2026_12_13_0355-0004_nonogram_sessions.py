"""Sessions of the nonogram tutor: a scenario per session, no programme run for puzzles.

Revision ID: 0004
Revises: 0003
Create Date: 2026-12-13 03:55:00.000000
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0004"
down_revision: str | None = "0003"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

C25K = "condition IN ('supervised', 'autonomous', 'heuristic')"
ALL = "condition IN ('supervised', 'autonomous', 'heuristic', 'personalised', 'random')"


def upgrade() -> None:
    with op.batch_alter_table("session", schema=None) as batch_op:
        batch_op.add_column(
            sa.Column("scenario", sa.String(length=16), server_default="c25k", nullable=False)
        )
        batch_op.alter_column("programme_run_id", existing_type=sa.Integer(), nullable=True)
        batch_op.drop_constraint(op.f("ck_session_condition_known"), type_="check")
        batch_op.create_check_constraint(op.f("ck_session_condition_known"), ALL)
        batch_op.create_check_constraint(
            op.f("ck_session_scenario_known"), "scenario IN ('c25k', 'nonogram')"
        )


def downgrade() -> None:
    op.execute("DELETE FROM session WHERE scenario != 'c25k'")
    with op.batch_alter_table("session", schema=None) as batch_op:
        batch_op.drop_constraint(op.f("ck_session_scenario_known"), type_="check")
        batch_op.drop_constraint(op.f("ck_session_condition_known"), type_="check")
        batch_op.create_check_constraint(op.f("ck_session_condition_known"), C25K)
        batch_op.alter_column("programme_run_id", existing_type=sa.Integer(), nullable=False)
        batch_op.drop_column("scenario")
