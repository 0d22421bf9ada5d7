"""What every scenario's sessions share on the websocket: subscribing to a session's events
(after replaying those logged since a `seq`), unsubscribing, and the other scenarios' live
sessions to watch."""

from __future__ import annotations

from typing import Any

from pydantic import Field
from sqlalchemy import select

from app.deps import SESSIONMAKER
from app.kit.ids import MAX_ID, Id
from app.kit.roles import KIOSK, STAFF, DeviceRole
from app.realtime.keys import HUB
from app.realtime.protocol import Command, CommandError, Commands, Context, Registry
from app.sessions import kiosks, service
from app.sessions.desk import ScenarioDesk
from app.sessions.keys import DESKS
from app.sessions.log import channel, wire
from app.sessions.models import Session

commands = Commands()


def register(registry: Registry) -> None:
    """Add these commands to the app's registry."""
    commands.register(registry)


class ListScenarioSessions(Command):
    pass


@commands.command("scenarios.list", ListScenarioSessions, roles=STAFF)
async def list_scenario_sessions(
    context: Context, command: ListScenarioSessions
) -> list[dict[str, Any]]:
    """Live sessions of the scenarios that run on `ScenarioRunner` (the tutor, the companion)."""
    desks = context.state[DESKS]
    return [
        {
            "session_id": r.id,
            "scenario": scenario,
            "participant_id": r.participant_id,
            "display_name": r.name,
            "last_seq": r.log.seq,
        }
        for scenario, desk in desks
        if isinstance(desk, ScenarioDesk)  # the coach's are sessions.list's
        for r in desk.live.values()
    ]


class Subscribe(Command):
    session_id: Id
    after_seq: int = Field(default=0, ge=0, le=MAX_ID)


@commands.command("session.subscribe", Subscribe, roles=STAFF | KIOSK)
async def subscribe(context: Context, command: Subscribe) -> dict[str, Any]:
    """Live events of a session, after replaying those logged since `after_seq`."""
    connection, state = context.connection, context.state
    name = channel(command.session_id)
    shape = kiosks.view if connection.role == DeviceRole.KIOSK else None
    async with state[SESSIONMAKER]() as db:
        # A session that never existed has no events to wait for: say so, rather than
        # `replayed: 0` and a client waiting for ever (issue 34). An ended one replays its log.
        if await db.scalar(select(Session.id).where(Session.id == command.session_id)) is None:
            raise CommandError("not_found", f"no session {command.session_id}")
        kiosks.subscribed(context, command.session_id)
        # Hold live events before reading the log: nothing falls between the two.
        connection.hold(name, after_seq=command.after_seq, shape=shape)
        state[HUB].subscribe(name, connection)
        events = await service.events_after(
            db, session_id=command.session_id, after_seq=command.after_seq
        )
    messages = [
        wire(session_id=e.session_id, seq=e.seq, at=e.at, type=e.type, payload=e.payload)
        for e in events
    ]
    await connection.replay(name, messages)
    return {"session_id": command.session_id, "replayed": len(messages)}


class Unsubscribe(Command):
    session_id: Id


@commands.command("session.unsubscribe", Unsubscribe, roles=STAFF | KIOSK)
async def unsubscribe(context: Context, command: Unsubscribe) -> None:
    name = channel(command.session_id)
    context.state[HUB].unsubscribe(name, context.connection)
    context.connection.forget(name)
