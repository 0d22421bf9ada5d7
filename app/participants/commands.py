"""`participants.list`: the names and icons the tablet's picker and the kiosk's icons show."""

from __future__ import annotations

from typing import Any

from sqlalchemy import select

from app.kit.roles import KIOSK, STAFF
from app.participants.models import Participant
from app.realtime.protocol import Command, Commands, Context, Registry

commands = Commands()


def register(registry: Registry) -> None:
    """Add these commands to the app's registry."""
    commands.register(registry)


class ListParticipants(Command):
    pass


@commands.command("participants.list", ListParticipants, roles=STAFF | KIOSK)
async def list_participants(context: Context, command: ListParticipants) -> list[dict[str, Any]]:
    async with context.app.state.sessionmaker() as db:
        rows = await db.execute(
            select(Participant.id, Participant.display_name, Participant.icon).order_by(
                Participant.display_name
            )
        )
        return [{"id": i, "display_name": name, "icon": icon} for i, name, icon in rows]
