"""The coach's websocket commands: its live sessions listed, started, answered, steered and
stopped, from the tablet and the kiosk."""

from __future__ import annotations

from collections.abc import Awaitable
from typing import Annotated, Any, Literal, TypeVar

from pydantic import ConfigDict, Field, JsonValue

from app.kit.ids import Id
from app.kit.roles import KIOSK, STAFF, TEACHERS
from app.learning.actions import UnknownAction
from app.moderation.moderator import Answer
from app.realtime.protocol import Command, CommandError, Commands, Context, Registry
from app.scenarios.c25k import control, desk, payloads
from app.scenarios.c25k.actions import C25K_ACTIONS, PAIRINGS, STYLES
from app.scenarios.c25k.coach import COACH, CoachDesk
from app.scenarios.c25k.runner import SessionRunner
from app.sessions import kiosks, service
from app.sessions.engine import Engine
from app.sessions.keys import ENGINE
from app.sessions.kinds import Condition

T = TypeVar("T")
commands = Commands()


def register(registry: Registry) -> None:
    """Add the coach's commands to the app's registry, and show a kiosk the coach's events it
    may see: what the robot says and where the run is, nothing of anyone's data."""
    commands.register(registry)
    kiosks.view.show(
        {"session_started", "segment_started", "pre_prompt", "pre_answered"},
        keeping={"state": ("session_id", "type", "at", "segment", "elapsed_s")},
        showing={"state": payloads.on_kiosk},
    )


def _engine(context: Context) -> Engine:
    return context.state[ENGINE]


def _runner(context: Context, session_id: int) -> SessionRunner:
    return context.state[COACH].get(
        session_id
    )  # not_found, relayed to another process if it runs it


async def _domain(call: Awaitable[T]) -> T:
    """Run a domain call; the learner's unknown action becomes an error envelope (the other
    refusals are DomainErrors, which the registry answers itself)."""
    try:
        return await call
    except UnknownAction as error:
        raise CommandError("unknown_action", str(error)) from error


class ListSessions(Command):
    pass


@commands.command("sessions.list", ListSessions, roles=STAFF | KIOSK)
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
            "week": r.coach.week,
            "run": r.coach.run,
            "condition": r.coach.condition.value,
            "mode": r.mode,
            "elapsed_s": round(r.elapsed, 1),
            "last_seq": r.log.seq,
        }
        for r in desk.runners(engine)
    ] + elsewhere


class Start(Command):
    participant_id: Id
    condition: Condition | None = None  # None: the participant's study schedule, else ML-S
    week: int | None = Field(default=None, ge=1, le=9)
    run: int | None = Field(default=None, ge=1, le=3)


@commands.command("session.start", Start, roles=TEACHERS | KIOSK)
async def start(context: Context, command: Start) -> dict[str, Any]:
    kiosks.refuse_overrides(context, command.model_fields_set)
    coach = context.state[COACH]
    runner = await _domain(
        coach.start(
            participant_id=command.participant_id,
            condition=command.condition,
            week=command.week,
            run=command.run,
        )
    )
    kiosks.started(context, runner.id)
    return {
        "session_id": runner.id,
        "week": runner.coach.week,
        "run": runner.coach.run,
        "condition": runner.coach.condition.value,
    }


# Table II in /api/protocol.json: a style or action type outside it is refused there as here,
# where the server answers `unknown_action` (a str, not a Literal, keeps that code).
Style = Annotated[str, Field(json_schema_extra={"enum": list(STYLES)})]
ActionType = Annotated[str, Field(json_schema_extra={"enum": list(C25K_ACTIONS.action_types)})]
PAIRS: dict[str, list[JsonValue]] = {
    t: [s for s in STYLES if (t, s) in PAIRINGS] for t in C25K_ACTIONS.action_types
}


class AnswerSuggestion(Command):
    session_id: Id
    suggestion_id: str = Field(max_length=64)  # e.g. "4-17": the session and a count
    answer: Answer
    style: Style | None = None  # for a run or walk: accept it in this style instead


@commands.command("suggestion.answer", AnswerSuggestion, roles=TEACHERS)
async def answer(context: Context, command: AnswerSuggestion) -> None:
    runner = _runner(context, command.session_id)
    await _domain(
        control.answer(runner, command.suggestion_id, command.answer, style=command.style)
    )


class Initiate(Command):
    # Only the pairings Table II has (social+N has none: `unknown_action`); runs and walks
    # are in the table but keep the programme's time (`task_keeps_time`).
    model_config = ConfigDict(
        json_schema_extra={
            "anyOf": [
                {"properties": {"action_type": {"const": t}, "style": {"enum": styles}}}
                for t, styles in PAIRS.items()
            ]
        }
    )

    session_id: Id
    action_type: ActionType
    style: Style


@commands.command("action.initiate", Initiate, roles=TEACHERS)
async def initiate(context: Context, command: Initiate) -> None:
    runner = _runner(context, command.session_id)
    await _domain(control.initiate(runner, command.action_type, command.style))


class Showing(Command):
    session_id: Id
    # The tablet's own id for itself, made once per page (frontend/teach/screen.js).
    viewer: str = Field(min_length=8, max_length=40, pattern=r"^[A-Za-z0-9_-]+$")
    visible: bool


@commands.command("tablet.showing", Showing, roles=TEACHERS)
async def showing(context: Context, command: Showing) -> None:
    control.showing(_runner(context, command.session_id), command.viewer, visible=command.visible)


class Undo(Command):
    session_id: Id


@commands.command("decision.undo", Undo, roles=TEACHERS)
async def undo(context: Context, command: Undo) -> dict[str, Any]:
    return await _domain(control.undo(_runner(context, command.session_id)))


class Mode(Command):
    session_id: Id
    mode: Literal["supervised", "autonomous"]


@commands.command("session.mode", Mode, roles=TEACHERS)
async def mode(context: Context, command: Mode) -> None:
    await _domain(control.switch_mode(_runner(context, command.session_id), command.mode))


class Stop(Command):
    session_id: Id
    reason: str = Field(default="stopped by the instructor", max_length=200)


@commands.command("session.stop", Stop, roles=TEACHERS)
async def stop(context: Context, command: Stop) -> None:
    await _domain(control.stop(_runner(context, command.session_id), command.reason))


class PreAnswer(Command):
    session_id: Id
    answer: Literal["good", "ok", "not_great"]


@commands.command("pre.answer", PreAnswer, roles=KIOSK | TEACHERS)
async def pre_answer(context: Context, command: PreAnswer) -> None:
    coach: CoachDesk = context.state[COACH]
    runner = kiosks.playing(context, coach, command.session_id)
    await _domain(control.answer_pre(runner, command.answer))
