"""What every scenario's sessions share on the websocket: subscribing to a session's events
(after replaying those logged since a `seq`), unsubscribing, the other scenarios' live
sessions to watch, and the live sessions a robot page may act out."""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from functools import partial
from typing import Any

from pydantic import Field
from sqlalchemy import select

from app.deps import SESSIONMAKER
from app.kit import workers
from app.kit.gates import Busy, Gate
from app.kit.ids import MAX_ID, Id
from app.kit.roles import KIOSK, ROBOT, STAFF, DeviceRole
from app.kit.state import AppState, Key
from app.realtime.connection import Connection, Encoded
from app.realtime.keys import HUB
from app.realtime.protocol import Command, CommandError, Commands, Context, Registry
from app.sessions import help, kiosks, service
from app.sessions.desk import ScenarioDesk
from app.sessions.keys import DESKS
from app.sessions.log import channel, wire, wire_logged
from app.sessions.models import Session
from app.web.turns import Turns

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
    after_seq: int = Field(default=0, ge=0, le=MAX_ID)


# A replay (a tablet that reconnects with after_seq=0 to a 30-minute session: ~4,000 events)
# is read and sent a page at a time: each page is one short query without ORM objects, its
# payloads left as their stored JSON text; staff get each text spliced into its message on the
# loop (no decoding, no worker: `wire_logged`), a kiosk its view of each event shaped and
# encoded in a worker thread. At most 4 pages are read at once (each holds one of
# the pool's connections, which the live sessions write with), 256 more may wait; a socket
# beyond that is told `busy`. Issue 31: 40 sockets replaying a 4,064-event log, each loaded
# and encoded whole on the loop, gave a live session a 3.9 s gap.
REPLAY_PAGE = 500
REPLAYS: Key[Gate] = Key("replays")
REPLAYS_AT_ONCE = 4
REPLAYS_WAITING = 256
# A page goes to its socket's queue REPLAY_CHUNK messages at a time, and all the replays of the
# process together queue at most CHUNKS_PER_TURN chunks per turn of the loop (app/web/turns.py):
# 20 replays each queueing its 500 at once left 20 writers with full queues, whose sends filled
# every turn while a live session's tick, its write and its publish each waited for one
# (issue 31, row 5: 0.83-1.31 s between two states). At 2 x 16 a turn a replay still runs at
# the loop's pace when nothing else does (an idle turn is microseconds).
REPLAY_CHUNK = 16
CHUNKS_PER_TURN = 2
REPLAY_TURNS: Key[Turns] = Key("replay turns")


def _encoded(
    session_id: int,
    rows: Sequence[Any],
    shape: Callable[[dict[str, Any]], dict[str, Any] | None],
) -> list[dict[str, Any]]:
    """A page of the log as a kiosk may see it, each encoded once (in a worker thread)."""
    messages: list[dict[str, Any]] = []
    for seq, at, kind, text in rows:
        message = wire(session_id=session_id, seq=seq, at=at, type=kind, payload=json.loads(text))
        shaped = shape(message)
        if shaped is None:
            continue
        encoded = shaped if isinstance(shaped, Encoded) else Encoded(shaped)
        encoded.text  # noqa: B018 (encoded here, off the loop; the writer sends the text)
        messages.append(encoded)
    return messages


def _spliced(session_id: int, rows: Sequence[Any]) -> list[dict[str, Any]]:
    """A page of the log as staff see it: each payload's stored text spliced, on the loop."""
    return [
        wire_logged(session_id=session_id, seq=seq, at=at, type=kind, payload=text)
        for seq, at, kind, text in rows
    ]


@commands.command("session.subscribe", Subscribe, roles=STAFF | KIOSK)
async def subscribe(context: Context, command: Subscribe) -> dict[str, Any]:
    """Live events of a session, after replaying those logged since `after_seq`."""
    connection, state = context.connection, context.state
    name = channel(command.session_id)
    shape = kiosks.view if connection.role == DeviceRole.KIOSK else None
    # A session that never existed has no events to wait for: say so, rather than
    # `replayed: 0` and a client waiting for ever (issue 34). An ended one replays its log. One
    # live here exists: no read (issue 35: each read session is trips to aiosqlite's thread).
    desks = state.get(DESKS)
    if desks is None or not desks.runs(command.session_id):
        async with state[SESSIONMAKER]() as db:
            if await db.scalar(select(Session.id).where(Session.id == command.session_id)) is None:
                raise CommandError("not_found", f"no session {command.session_id}")
    kiosks.subscribed(context, command.session_id)
    # Hold live events before reading the log: nothing falls between the two.
    connection.hold(name, after_seq=command.after_seq, shape=shape)
    state[HUB].subscribe(name, connection)
    pages = state.setdefault(REPLAYS, lambda: Gate(REPLAYS_AT_ONCE, REPLAYS_WAITING))
    replayed, after = 0, command.after_seq
    while True:
        try:
            async with pages.enter():
                async with state[SESSIONMAKER]() as db:
                    rows = await service.event_page(
                        db, session_id=command.session_id, after_seq=after, limit=REPLAY_PAGE
                    )
                shape_now = connection.shape_of(name)
                if shape_now is None:  # spliced a chunk at a time, as each is queued
                    chunks = [
                        partial(_spliced, command.session_id, rows[first : first + REPLAY_CHUNK])
                        for first in range(0, len(rows), REPLAY_CHUNK)
                    ]
                else:
                    encoded = await workers.run(_encoded, command.session_id, rows, shape_now)
                    chunks = [
                        partial(list, encoded[first : first + REPLAY_CHUNK])
                        for first in range(0, len(encoded), REPLAY_CHUNK)
                    ]
        except Busy:
            state[HUB].unsubscribe(name, connection)
            connection.forget(name)
            raise CommandError(
                "busy", "too many replays at once: subscribe again shortly"
            ) from None
        more = len(rows) == REPLAY_PAGE
        await _queued(state, connection, name, chunks, more=more)
        replayed += len(rows)
        if not more:
            return {"session_id": command.session_id, "replayed": replayed}
        after = rows[-1][0]


async def _queued(
    state: AppState,
    connection: Connection,
    name: str,
    chunks: Sequence[Callable[[], list[dict[str, Any]]]],
    *,
    more: bool,
) -> None:
    """A page to the socket's queue, each chunk made and queued in a place of its own among
    the replays' (`CHUNKS_PER_TURN` a turn); the live events held meanwhile follow the last
    chunk of the last page (`more`: pages follow)."""
    turns = state.setdefault(REPLAY_TURNS, lambda: Turns(CHUNKS_PER_TURN))
    if not chunks:
        await connection.replay(name, [], more=more, shaped=True)
    for number, chunk in enumerate(chunks, start=1):
        await turns.take()
        await connection.replay(name, chunk(), more=more or number < len(chunks), shaped=True)


class Unsubscribe(Command):
    session_id: Id


@commands.command("session.unsubscribe", Unsubscribe, roles=STAFF | KIOSK)
async def unsubscribe(context: Context, command: Unsubscribe) -> None:
    name = channel(command.session_id)
    context.state[HUB].unsubscribe(name, context.connection)
    context.connection.forget(name)
