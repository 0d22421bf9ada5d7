"""`participants.list`: the names and icons the tablet's picker and the kiosk's icons show."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from sqlalchemy import select

from app.deps import SESSIONMAKER
from app.kit.roles import KIOSK, STAFF
from app.kit.state import Key
from app.participants.models import Participant
from app.programme.models import ProgrammeRun
from app.realtime.protocol import Command, Commands, Context, Registry

commands = Commands()
# Who is in a live session now, in any scenario (the sessions' desks, floors up from here).
BUSY: Key[Callable[[], set[int]]] = Key("busy")


def register(registry: Registry) -> None:
    """Add these commands to the app's registry."""
    commands.register(registry)


class ListParticipants(Command):
    pass


@commands.command("participants.list", ListParticipants, roles=STAFF | KIOSK)
async def list_participants(context: Context, command: ListParticipants) -> list[dict[str, Any]]:
    async with context.state[SESSIONMAKER]() as db:
        query = select(
            Participant.id, Participant.display_name, Participant.icon, Participant.runs_completed
        )
        rows = (await db.execute(query.order_by(Participant.display_name))).all()
        # The run each would start, for the kiosk's "Week 2, run 1" (issue 23, item 12).
        positions = {r.position: (r.week, r.run) for r in await db.scalars(select(ProgrammeRun))}
    # Who is in a session now, in any scenario: the kiosk does not offer them (issue 23, item 11).
    busy = context.state[BUSY]()
    last = max(positions, default=1)
    listed = []
    for i, name, icon, done in rows:
        week, run = positions.get(min(done + 1, last), (None, None))
        listed.append(
            {
                "id": i,
                "display_name": name,
                "icon": icon,
                "busy": i in busy,
                "week": week,
                "run": run,
            }
        )
    return listed
