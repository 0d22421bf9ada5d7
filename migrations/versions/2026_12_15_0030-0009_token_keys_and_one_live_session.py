"""Staff token keys (tokens end with their account or its role); one live session per participant.

Revision ID: 0009
Revises: 0008
Create Date: 2026-12-15 00:30:00.000000
"""

import secrets
from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0009"
down_revision: str | None = "0008"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

LIVE = sa.text("status IN ('pending', 'running')")


def upgrade() -> None:
    op.add_column(
        "staff_account",
        sa.Column("token_key", sa.String(length=32), server_default="", nullable=False),
    )
    bind = op.get_bind()
    staff = sa.table("staff_account", sa.column("id", sa.Integer), sa.column("token_key"))
    for (staff_id,) in bind.execute(sa.select(staff.c.id)).all():
        # Tokens issued before carry no key: everyone signs in once more.
        bind.execute(
            staff.update().where(staff.c.id == staff_id).values(token_key=secrets.token_hex(16))
        )
    # Duplicates the race left behind: all but the newest live session of a participant are
    # closed as aborted, or the index could not be built.
    session = sa.table(
        "session",
        sa.column("id", sa.Integer),
        sa.column("participant_id", sa.Integer),
        sa.column("status", sa.String),
        sa.column("end_reason", sa.Text),
    )
    live = sa.select(session.c.id, session.c.participant_id).where(LIVE).order_by(session.c.id)
    newest: dict[int, int] = {}
    for session_id, participant_id in bind.execute(live).all():
        newest[participant_id] = session_id
    keep = set(newest.values())
    for session_id, _ in bind.execute(live).all():
        if session_id not in keep:
            bind.execute(
                session.update()
                .where(session.c.id == session_id)
                .values(
                    status="aborted",
                    end_reason="closed: another live session of the same participant",
                )
            )
    op.create_index(
        "uq_session_one_live_per_participant",
        "session",
        ["participant_id"],
        unique=True,
        sqlite_where=LIVE,
        postgresql_where=LIVE,
    )


def downgrade() -> None:
    op.drop_index("uq_session_one_live_per_participant", table_name="session")
    with op.batch_alter_table("staff_account") as batch:
        batch.drop_column("token_key")
