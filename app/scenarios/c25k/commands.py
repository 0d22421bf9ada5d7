"""Websocket commands for live sessions: the tablet's, the kiosk's and the virtual robot's."""

from __future__ import annotations

from collections.abc import Awaitable
from typing import Any, Literal, TypeVar

from pydantic import Field
from sqlalchemy import select

from app.auth import principals, tokens
from app.kit.ids import Id
from app.learning.actions import UnknownAction
from app.moderation.moderator import Answer, ModerationError
from app.participants.models import Participant
from app.realtime.endpoints import registry
from app.realtime.protocol import Command, CommandError, Context
from app.robot import virtual
from app.scenarios.c25k import control, live
from app.scenarios.c25k.runner import SessionRunner
from app.sensors import binding
from app.sensors import service as sensors
from app.sensors.readings import ReadingIn, ReadingRejected
from app.sessions import kiosks, service
from app.sessions.engine import Engine
from app.sessions.log import channel, wire
from app.sessions.models import Condition

T = TypeVar("T")
# A device's token gives its connection the role the device was registered or paired for.
DEVICE_ROLES = {"sensor": "device", "kiosk": "kiosk", "robot": "robot"}

STAFF = {"instructor", "researcher", "admin"}
TEACHERS = {"instructor", "admin"}
KIOSK = {"kiosk"}
# What the kiosk may read: what the robot says and where the run is, nothing of anyone's data.
KIOSK_EVENTS = frozenset(
    {
        "session_started",
        "segment_started",
        "subtitle",
        "pre_prompt",
        "pre_answered",
        "session_ended",
        # the nonogram tutor's (paper 001): the puzzle and the board, never the solution
        "puzzle_started",
        "move",
        "puzzle_solved",
        "tutor_finished",
        # the activity companion's (paper 002): what runs and what is asked, not the Q-values
        "menu_opened",
        "activity_announced",
        "activity_started",
        "item_shown",
        "activity_paused",
        "activity_resumed",
        "activity_finished",
        "rating_requested",
        "companion_finished",
    }
)
# Fields the kiosk must not see: whether a move was right gives the solution away.
KIOSK_HIDDEN = {
    "move": ("correct",),
    "session_ended": ("summary",),
    "tutor_finished": ("probabilities",),
    "activity_announced": ("probability", "probabilities"),
    "companion_finished": ("q", "updates"),
}


def kiosk_view(message: dict[str, Any]) -> dict[str, Any] | None:
    """What the kiosk may show: the robot's words and where the run is; nobody's data."""
    event = message["event"]
    if event["type"] in KIOSK_EVENTS:
        hidden = KIOSK_HIDDEN.get(event["type"])
        if hidden:
            event = {k: v for k, v in event.items() if k not in hidden}
            return {**message, "event": event}
        return message
    if event["type"] == "state":
        keep = {k: event[k] for k in ("session_id", "type", "at", "segment", "elapsed_s")}
        return {**message, "event": keep}
    return None


def _engine(context: Context) -> Engine:
    engine: Engine = context.app.state.engine
    return engine


def _runner(context: Context, session_id: int) -> SessionRunner:
    runner = _engine(context).live.get(session_id)
    if runner is None:
        raise CommandError("not_found", f"no live session {session_id}")
    return runner


async def _domain(call: Awaitable[T]) -> T:
    """Run a domain call; its refusals become error envelopes with their codes."""
    try:
        return await call
    except (ModerationError, live.SessionError) as error:
        raise CommandError(error.code, str(error)) from error
    except UnknownAction as error:
        raise CommandError("unknown_action", str(error)) from error


class Auth(Command):
    token: str | None = None
    device_token: str | None = None
    kiosk: bool = False
    robot: bool = False


registry.guard = principals.recheck


@registry.command("auth", Auth, roles=None)
async def auth(context: Context, command: Auth) -> dict[str, Any]:
    connection = context.connection
    principals.forget(context.app, connection)  # a second auth starts from nothing
    if command.token is not None:
        claims = tokens.read(command.token, secret=context.app.state.settings.auth.secret_key)
        async with context.app.state.sessionmaker() as db:
            account = await principals.staff_for(db, claims)
        if account is None or claims is None:
            raise CommandError("unauthorized", "the token is invalid or expired: sign in again")
        principals.bind_staff(context.app, connection, account, claims)
    elif command.device_token is not None:
        async with context.app.state.sessionmaker() as db:
            device = await sensors.device_for(db, token=command.device_token)
        if device is None:
            raise CommandError("unauthorized", "unknown device token: pair this device again")
        principals.bind_device(context.app, connection, device, DEVICE_ROLES[device.role])
    elif command.kiosk or command.robot:
        if not context.app.state.settings.auth.open_kiosk:
            raise CommandError("unpaired", "pair this screen first: staff give a pairing code")
        connection.role = "kiosk" if command.kiosk else "robot"
    else:
        raise CommandError("invalid_format", "auth needs a staff 'token', or kiosk or robot: true")
    return {"role": connection.role}


class Ping(Command):
    pass


@registry.command("ping", Ping, roles=None)
async def ping(context: Context, command: Ping) -> dict[str, Any]:
    return {"pong": True}


class ListSessions(Command):
    pass


@registry.command("sessions.list", ListSessions, roles=STAFF | KIOSK)
async def list_sessions(context: Context, command: ListSessions) -> list[dict[str, Any]]:
    engine = _engine(context)
    elsewhere: list[dict[str, Any]] = []
    if engine.owner is not None:  # several processes: the others' sessions too
        async with engine.sessionmaker() as db:
            elsewhere = await service.running_elsewhere(
                db, here=list(engine.live), at=engine.clock.wall()
            )
    return [
        {
            "session_id": r.id,
            "participant_id": r.participant_id,
            "display_name": r.name,
            "week": r.week,
            "run": r.run,
            "condition": r.condition.value,
            "mode": r.mode,
            "elapsed_s": round(r.elapsed, 1),
            "last_seq": r.log.seq,
        }
        for r in engine.live.values()
    ] + elsewhere


class ListScenarioSessions(Command):
    pass


@registry.command("scenarios.list", ListScenarioSessions, roles=STAFF)
async def list_scenario_sessions(
    context: Context, command: ListScenarioSessions
) -> list[dict[str, Any]]:
    """Live sessions of the other scenarios (the nonogram tutor, the companion), to watch."""
    state = context.app.state
    return [
        {
            "session_id": r.id,
            "scenario": scenario,
            "participant_id": r.participant_id,
            "display_name": r.name,
            "last_seq": r.log.seq,
        }
        for scenario, desk in (("nonogram", state.tutors), ("companion", state.companions))
        for r in desk.live.values()
    ]


class ListParticipants(Command):
    pass


@registry.command("participants.list", ListParticipants, roles=STAFF | KIOSK)
async def list_participants(context: Context, command: ListParticipants) -> list[dict[str, Any]]:
    async with context.app.state.sessionmaker() as db:
        rows = await db.execute(
            select(Participant.id, Participant.display_name, Participant.icon).order_by(
                Participant.display_name
            )
        )
        return [{"id": i, "display_name": name, "icon": icon} for i, name, icon in rows]


class Subscribe(Command):
    session_id: Id
    after_seq: int = Field(default=0, ge=0)


@registry.command("session.subscribe", Subscribe, roles=STAFF | KIOSK)
async def subscribe(context: Context, command: Subscribe) -> dict[str, Any]:
    """Live events of a session, after replaying those logged since `after_seq`."""
    connection, app = context.connection, context.app
    name = channel(command.session_id)
    shape = kiosk_view if connection.role == "kiosk" else None
    kiosks.subscribed(context, command.session_id)
    async with app.state.sessionmaker() as db:
        # Hold live events before reading the log: nothing falls between the two.
        connection.hold(name, after_seq=command.after_seq, shape=shape)
        app.state.hub.subscribe(name, connection)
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


@registry.command("session.unsubscribe", Unsubscribe, roles=STAFF | KIOSK)
async def unsubscribe(context: Context, command: Unsubscribe) -> None:
    name = channel(command.session_id)
    context.app.state.hub.unsubscribe(name, context.connection)
    context.connection.forget(name)


class Start(Command):
    participant_id: Id
    condition: Condition | None = None  # None: the participant's study schedule, else ML-S
    week: int | None = Field(default=None, ge=1, le=9)
    run: int | None = Field(default=None, ge=1, le=3)


@registry.command("session.start", Start, roles=TEACHERS | KIOSK)
async def start(context: Context, command: Start) -> dict[str, Any]:
    kiosks.refuse_overrides(context, command.model_fields_set)
    state = context.app.state
    elsewhere = frozenset(
        r.participant_id for desk in (state.tutors, state.companions) for r in desk.live.values()
    )
    runner = await _domain(
        live.start(
            _engine(context),
            participant_id=command.participant_id,
            condition=command.condition,
            week=command.week,
            run=command.run,
            elsewhere=elsewhere,
        )
    )
    kiosks.started(context, runner.id)
    return {
        "session_id": runner.id,
        "week": runner.week,
        "run": runner.run,
        "condition": runner.condition.value,
    }


class AnswerSuggestion(Command):
    session_id: Id
    suggestion_id: str
    answer: Answer
    style: str | None = None  # for a run or walk: accept it in this style instead


@registry.command("suggestion.answer", AnswerSuggestion, roles=TEACHERS)
async def answer(context: Context, command: AnswerSuggestion) -> None:
    runner = _runner(context, command.session_id)
    await _domain(
        control.answer(runner, command.suggestion_id, command.answer, style=command.style)
    )


class Initiate(Command):
    session_id: Id
    action_type: str
    style: str


@registry.command("action.initiate", Initiate, roles=TEACHERS)
async def initiate(context: Context, command: Initiate) -> None:
    runner = _runner(context, command.session_id)
    await _domain(control.initiate(runner, command.action_type, command.style))


class Undo(Command):
    session_id: Id


@registry.command("decision.undo", Undo, roles=TEACHERS)
async def undo(context: Context, command: Undo) -> dict[str, Any]:
    return await _domain(control.undo(_runner(context, command.session_id)))


class Mode(Command):
    session_id: Id
    mode: Literal["supervised", "autonomous"]


@registry.command("session.mode", Mode, roles=TEACHERS)
async def mode(context: Context, command: Mode) -> None:
    await _domain(control.switch_mode(_runner(context, command.session_id), command.mode))


class Stop(Command):
    session_id: Id
    reason: str = Field(default="stopped by the instructor", max_length=200)


@registry.command("session.stop", Stop, roles=TEACHERS)
async def stop(context: Context, command: Stop) -> None:
    await _domain(control.stop(_runner(context, command.session_id), command.reason))


class PreAnswer(Command):
    session_id: Id
    answer: Literal["good", "ok", "not_great"]


@registry.command("pre.answer", PreAnswer, roles=KIOSK | TEACHERS)
async def pre_answer(context: Context, command: PreAnswer) -> None:
    runner = _runner(context, command.session_id)
    kiosks.own(context, command.session_id)  # after: an unknown session is not_found
    await _domain(control.answer_pre(runner, command.answer))


class RobotSubscribe(Command):
    session_id: Id | None = None  # None: act out every session's commands


@registry.command("robot.subscribe", RobotSubscribe, roles={"robot"})
async def robot_subscribe(context: Context, command: RobotSubscribe) -> dict[str, Any]:
    name = virtual.ALL if command.session_id is None else virtual.channel(command.session_id)
    context.app.state.hub.subscribe(name, context.connection)
    return {"channel": name}


class SubmitReading(Command):
    session_id: Id
    reading: ReadingIn


@registry.command("reading.submit", SubmitReading, roles={"device"} | TEACHERS)
async def submit_reading(context: Context, command: SubmitReading) -> dict[str, Any]:
    """A device's reading, or one the instructor types in from the treadmill's display."""
    runner = _runner(context, command.session_id)
    connection = context.connection
    if connection.role == "device" and connection.device_id is not None:
        refused = binding.refusal(
            context.app,
            device_id=connection.device_id,
            role="sensor",
            session_id=command.session_id,
        )
        if refused is not None:
            raise CommandError("forbidden", refused)
    try:
        values = runner.submit(command.reading)
    except ReadingRejected as error:
        raise CommandError(error.code, str(error)) from error
    return {"accepted": command.reading.kind, "values": values}
