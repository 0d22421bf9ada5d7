"""The activity companion (paper 002): its scenario and conditions, and the initial survey.

Revision ID: 0005
Revises: 0004
Create Date: 2026-12-13 04:20:00.000000
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0005"
down_revision: str | None = "0004"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

BEFORE = "condition IN ('supervised', 'autonomous', 'heuristic', 'personalised', 'random')"
AFTER = (
    "condition IN ('supervised', 'autonomous', 'heuristic', 'personalised', 'random', "
    "'explicit', 'implicit', 'combined')"
)


def upgrade() -> None:
    op.create_table(
        "survey_rating",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("participant_id", sa.Integer(), nullable=False),
        sa.Column("activity", sa.String(length=32), nullable=False),
        sa.Column("rating", sa.Integer(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.CheckConstraint(
            "rating >= 0 AND rating <= 5", name=op.f("ck_survey_rating_rating_range")
        ),
        sa.ForeignKeyConstraint(
            ["participant_id"],
            ["participant.id"],
            name=op.f("fk_survey_rating_participant_id_participant"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_survey_rating")),
        sa.UniqueConstraint(
            "participant_id", "activity", name=op.f("uq_survey_rating_participant_id_activity")
        ),
    )
    with op.batch_alter_table("survey_rating", schema=None) as batch_op:
        batch_op.create_index(
            batch_op.f("ix_survey_rating_participant_id"), ["participant_id"], unique=False
        )
    with op.batch_alter_table("session", schema=None) as batch_op:
        batch_op.drop_constraint(op.f("ck_session_condition_known"), type_="check")
        batch_op.create_check_constraint(op.f("ck_session_condition_known"), AFTER)
        batch_op.drop_constraint(op.f("ck_session_scenario_known"), type_="check")
        batch_op.create_check_constraint(
            op.f("ck_session_scenario_known"), "scenario IN ('c25k', 'nonogram', 'companion')"
        )


def downgrade() -> None:
    op.execute("DELETE FROM session WHERE scenario = 'companion'")
    with op.batch_alter_table("session", schema=None) as batch_op:
        batch_op.drop_constraint(op.f("ck_session_scenario_known"), type_="check")
        batch_op.create_check_constraint(
            op.f("ck_session_scenario_known"), "scenario IN ('c25k', 'nonogram')"
        )
        batch_op.drop_constraint(op.f("ck_session_condition_known"), type_="check")
        batch_op.create_check_constraint(op.f("ck_session_condition_known"), BEFORE)
    with op.batch_alter_table("survey_rating", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_survey_rating_participant_id"))
    op.drop_table("survey_rating")
