"""A participant's icon is one of the vendored pictures (app/participants/icons.py).

Revision ID: 0010
Revises: 0009
Create Date: 2026-12-15 03:00:00.000000

The column was free text; the kiosk now draws `frontend/vendor/twemoji/<icon>.svg`, so a value
with no picture is given one: "heron" (the demo seed's, which Twemoji lacks) becomes "swan", and
any other unknown value the first picture, "fox", for staff to change at the next enrolment check.
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0010"
down_revision: str | None = "0009"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

# A copy of app/participants/icons.py: a migration must not change when the app's list does.
PICTURES = (
    "fox", "owl", "hare", "tortoise", "swan", "cat", "dog", "panda", "koala", "tiger", "lion",
    "hedgehog", "parrot", "octopus", "bee", "butterfly", "dolphin", "whale", "snail", "frog",
    "penguin", "flamingo", "bear", "chipmunk", "otter",
)  # fmt: skip


def upgrade() -> None:
    participant = sa.table("participant", sa.column("icon", sa.String))
    op.execute(participant.update().where(participant.c.icon == "heron").values(icon="swan"))
    op.execute(participant.update().where(participant.c.icon.not_in(PICTURES)).values(icon="fox"))


def downgrade() -> None:
    # The old column took any short name: every picture's name is still a valid value there.
    pass
