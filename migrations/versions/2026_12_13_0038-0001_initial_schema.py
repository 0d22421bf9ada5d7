"""Initial schema: participants, staff, programme, sessions, event log, training instances.

Revision ID: 0001
Revises: (none)
Create Date: 2026-12-13 00:38:39.318428
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0001"
down_revision: str | None = None
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    op.create_table(
        "participant",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("code", sa.String(length=32), nullable=False),
        sa.Column("display_name", sa.String(length=64), nullable=False),
        sa.Column("icon", sa.String(length=32), nullable=False),
        sa.Column("extroversion", sa.Float(), nullable=False),
        sa.Column("agreeableness", sa.Float(), nullable=False),
        sa.Column("conscientiousness", sa.Float(), nullable=False),
        sa.Column("emotional_stability", sa.Float(), nullable=False),
        sa.Column("openness", sa.Float(), nullable=False),
        sa.Column("activity_level", sa.Float(), nullable=False),
        sa.Column("elaboration_self", sa.Float(), nullable=False),
        sa.Column("elaboration_expert", sa.Float(), nullable=False),
        sa.Column("resting_heart_rate", sa.Integer(), nullable=False),
        sa.Column("time_on_programme_s", sa.Float(), nullable=False),
        sa.Column("average_speed_kmh", sa.Float(), nullable=True),
        sa.Column("best_speed_kmh", sa.Float(), nullable=True),
        sa.Column("runs_completed", sa.Integer(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("updated_at", sa.DateTime(timezone=True), nullable=False),
        sa.CheckConstraint(
            "activity_level >= 0 AND activity_level <= 1",
            name=op.f("ck_participant_activity_level_unit"),
        ),
        sa.CheckConstraint(
            "agreeableness >= 0 AND agreeableness <= 1",
            name=op.f("ck_participant_agreeableness_unit"),
        ),
        sa.CheckConstraint(
            "conscientiousness >= 0 AND conscientiousness <= 1",
            name=op.f("ck_participant_conscientiousness_unit"),
        ),
        sa.CheckConstraint(
            "elaboration_expert >= 0 AND elaboration_expert <= 1",
            name=op.f("ck_participant_elaboration_expert_unit"),
        ),
        sa.CheckConstraint(
            "elaboration_self >= 0 AND elaboration_self <= 1",
            name=op.f("ck_participant_elaboration_self_unit"),
        ),
        sa.CheckConstraint(
            "emotional_stability >= 0 AND emotional_stability <= 1",
            name=op.f("ck_participant_emotional_stability_unit"),
        ),
        sa.CheckConstraint(
            "extroversion >= 0 AND extroversion <= 1", name=op.f("ck_participant_extroversion_unit")
        ),
        sa.CheckConstraint(
            "openness >= 0 AND openness <= 1", name=op.f("ck_participant_openness_unit")
        ),
        sa.CheckConstraint(
            "resting_heart_rate >= 25 AND resting_heart_rate <= 150",
            name=op.f("ck_participant_resting_hr"),
        ),
        sa.CheckConstraint("runs_completed >= 0", name=op.f("ck_participant_runs_completed")),
        sa.CheckConstraint(
            "time_on_programme_s >= 0", name=op.f("ck_participant_time_on_programme")
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_participant")),
        sa.UniqueConstraint("code", name=op.f("uq_participant_code")),
    )
    op.create_table(
        "programme_run",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("week", sa.Integer(), nullable=False),
        sa.Column("run", sa.Integer(), nullable=False),
        sa.Column("position", sa.Integer(), nullable=False),
        sa.CheckConstraint("run >= 1", name=op.f("ck_programme_run_run_positive")),
        sa.CheckConstraint("week >= 1", name=op.f("ck_programme_run_week_positive")),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_programme_run")),
        sa.UniqueConstraint("position", name=op.f("uq_programme_run_position")),
        sa.UniqueConstraint("week", "run", name=op.f("uq_programme_run_week_run")),
    )
    op.create_table(
        "staff_account",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("email", sa.String(length=254), nullable=False),
        sa.Column("password_hash", sa.String(length=255), nullable=False),
        sa.Column("role", sa.String(length=16), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.CheckConstraint(
            "role IN ('instructor', 'researcher', 'admin')",
            name=op.f("ck_staff_account_role_known"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_staff_account")),
        sa.UniqueConstraint("email", name=op.f("uq_staff_account_email")),
    )
    op.create_table(
        "programme_segment",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("programme_run_id", sa.Integer(), nullable=False),
        sa.Column("position", sa.Integer(), nullable=False),
        sa.Column("kind", sa.String(length=16), nullable=False),
        sa.Column("seconds", sa.Integer(), nullable=False),
        sa.CheckConstraint(
            "kind IN ('warmup', 'walk', 'run', 'cooldown')",
            name=op.f("ck_programme_segment_kind_known"),
        ),
        sa.CheckConstraint("seconds > 0", name=op.f("ck_programme_segment_seconds_positive")),
        sa.ForeignKeyConstraint(
            ["programme_run_id"],
            ["programme_run.id"],
            name=op.f("fk_programme_segment_programme_run_id_programme_run"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_programme_segment")),
        sa.UniqueConstraint(
            "programme_run_id",
            "position",
            name=op.f("uq_programme_segment_programme_run_id_position"),
        ),
    )
    op.create_table(
        "session",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("participant_id", sa.Integer(), nullable=False),
        sa.Column("programme_run_id", sa.Integer(), nullable=False),
        sa.Column("condition", sa.String(length=16), nullable=False),
        sa.Column("status", sa.String(length=16), nullable=False),
        sa.Column("started_at", sa.DateTime(timezone=True), nullable=True),
        sa.Column("ended_at", sa.DateTime(timezone=True), nullable=True),
        sa.Column("end_reason", sa.Text(), nullable=True),
        sa.Column("summary", sa.JSON(), nullable=True),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.CheckConstraint(
            "condition IN ('supervised', 'autonomous', 'heuristic')",
            name=op.f("ck_session_condition_known"),
        ),
        sa.CheckConstraint(
            "status IN ('pending', 'running', 'completed', 'aborted')",
            name=op.f("ck_session_status_known"),
        ),
        sa.ForeignKeyConstraint(
            ["participant_id"],
            ["participant.id"],
            name=op.f("fk_session_participant_id_participant"),
            ondelete="RESTRICT",
        ),
        sa.ForeignKeyConstraint(
            ["programme_run_id"],
            ["programme_run.id"],
            name=op.f("fk_session_programme_run_id_programme_run"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_session")),
    )
    with op.batch_alter_table("session", schema=None) as batch_op:
        batch_op.create_index(
            batch_op.f("ix_session_participant_id"), ["participant_id"], unique=False
        )

    op.create_table(
        "session_event",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("session_id", sa.Integer(), nullable=False),
        sa.Column("seq", sa.Integer(), nullable=False),
        sa.Column("at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("type", sa.String(length=64), nullable=False),
        sa.Column("payload", sa.JSON(), nullable=False),
        sa.CheckConstraint("seq >= 1", name=op.f("ck_session_event_seq_positive")),
        sa.ForeignKeyConstraint(
            ["session_id"],
            ["session.id"],
            name=op.f("fk_session_event_session_id_session"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_session_event")),
        sa.UniqueConstraint("session_id", "seq", name=op.f("uq_session_event_session_id_seq")),
    )
    op.create_table(
        "training_instance",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("session_id", sa.Integer(), nullable=True),
        sa.Column("event_id", sa.Integer(), nullable=True),
        sa.Column("learner", sa.String(length=32), nullable=False),
        sa.Column("label", sa.String(length=32), nullable=False),
        sa.Column("reward", sa.Integer(), nullable=False),
        sa.Column("state", sa.JSON(), nullable=False),
        sa.Column("feature_schema_version", sa.Integer(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.CheckConstraint("reward IN (-1, 0, 1)", name=op.f("ck_training_instance_reward_known")),
        sa.ForeignKeyConstraint(
            ["event_id"],
            ["session_event.id"],
            name=op.f("fk_training_instance_event_id_session_event"),
            ondelete="SET NULL",
        ),
        sa.ForeignKeyConstraint(
            ["session_id"],
            ["session.id"],
            name=op.f("fk_training_instance_session_id_session"),
            ondelete="SET NULL",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_training_instance")),
    )
    with op.batch_alter_table("training_instance", schema=None) as batch_op:
        batch_op.create_index(
            batch_op.f("ix_training_instance_session_id"), ["session_id"], unique=False
        )


def downgrade() -> None:
    with op.batch_alter_table("training_instance", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_training_instance_session_id"))

    op.drop_table("training_instance")
    op.drop_table("session_event")
    with op.batch_alter_table("session", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_session_participant_id"))

    op.drop_table("session")
    op.drop_table("programme_segment")
    op.drop_table("staff_account")
    op.drop_table("programme_run")
    op.drop_table("participant")
