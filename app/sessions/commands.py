"""What every scenario's sessions share on the websocket: subscribing to a session's events
(after replaying those logged since a `seq`), unsubscribing, the other scenarios' live
sessions to watch, and the live sessions a robot page may act out."""

from __future__ import annotations

from typing import Any

from pydantic import Field

from app.deps import SESSIONMAKER
from app.kit.ids import Id
from app.kit.roles import KIOSK, ROBOT, STAFF, DeviceRole
from app.realtime.keys import HUB
from app.realtime.protocol import Command, Commands, Context, Registry
from app.sessions import help, kiosks, service
from app.sessions.desk import ScenarioDesk
from app.sessions.keys import DESKS
from app.sessions.log import channel, wire

commands = Commands()


def register(registry: Registry) -> None:
    """Add these commands, and the kiosk's call for help, to the app's registry."""
    commands.register(registry)
    help.register(registry)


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


class RobotSessions(Command):
    pass


@commands.command("robot.sessions", RobotSessions, roles=ROBOT)
async def robot_sessions(context: Context, command: RobotSessions) -> list[dict[str, Any]]:
    """This process's live sessions, for the robot page's picker (issue 33, item 10): the
    session, its scenario and the participant's name (which the robot says anyway)."""
    return [
        {"session_id": session_id, "scenario": scenario, "display_name": name}
        for scenario, desk in context.state[DESKS]
        for session_id, name in sorted(desk.names().items())
    ]


class Subscribe(Command):
    session_id: Id
    after_seq: int = Field(default=0, ge=0)


@commands.command("session.subscribe", Subscribe, roles=STAFF | KIOSK)
async def subscribe(context: Context, command: Subscribe) -> dict[str, Any]:
    """Live events of a session, after replaying those logged since `after_seq`."""
    connection, state = context.connection, context.state
    name = channel(command.session_id)
    shape = kiosks.view if connection.role == DeviceRole.KIOSK else None
    kiosks.subscribed(context, command.session_id)
    async with state[SESSIONMAKER]() as db:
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
