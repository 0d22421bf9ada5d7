"""A participant's questionnaire scores and resting heart rate may be "not known" (NULL).

Revision ID: 0011
Revises: 0010
Create Date: 2026-12-21 10:10:00.000000

Enrolment asked for eight 0-1 scores and a resting heart rate with no way to say "not known"
(issue 33, item 12); the state leaves a missing feature out as it does a sensor that has not
spoken, so NULL is what "not known" is. The range checks stay: NULL passes a CHECK.
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0011"
down_revision: str | None = "0010"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

# A copy of app/participants/models.py's: a migration must not change when the app does.
UNITS = (
    "extroversion", "agreeableness", "conscientiousness", "emotional_stability", "openness",
    "activity_level", "elaboration_self", "elaboration_expert",
)  # fmt: skip


def upgrade() -> None:
    with op.batch_alter_table("participant", schema=None) as batch_op:
        for name in UNITS:
            batch_op.alter_column(name, existing_type=sa.Float(), nullable=True)
        batch_op.alter_column("resting_heart_rate", existing_type=sa.Integer(), nullable=True)


def downgrade() -> None:
    # A record with a score not known cannot go back to a column that needs one: 0.5 (the
    # middle of the scale) and 70 bpm (a typical adult's resting rate) stand in.
    participant = sa.table(
        "participant",
        *(sa.column(name, sa.Float) for name in UNITS),
        sa.column("resting_heart_rate", sa.Integer),
    )
    for name in UNITS:
        op.execute(participant.update().where(participant.c[name].is_(None)).values({name: 0.5}))
    op.execute(
        participant.update()
        .where(participant.c.resting_heart_rate.is_(None))
        .values(resting_heart_rate=70)
    )
    with op.batch_alter_table("participant", schema=None) as batch_op:
        for name in UNITS:
            batch_op.alter_column(name, existing_type=sa.Float(), nullable=False)
        batch_op.alter_column("resting_heart_rate", existing_type=sa.Integer(), nullable=False)
