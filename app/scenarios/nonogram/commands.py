"""Websocket commands of the nonogram tutor: the kiosk plays, staff start and stop and watch.

Events reach the kiosk through `session.subscribe` like any session's; the kiosk's view of a move
leaves out whether it was correct (that would give the solution away).
"""

from __future__ import annotations

from collections.abc import Awaitable
from typing import Any, Literal, TypeVar

from pydantic import Field

from app.kit.ids import Id
from app.realtime.endpoints import registry
from app.realtime.protocol import Command, CommandError, Context
from app.scenarios.nonogram.live import TutorDesk, TutorRunner
from app.scenarios.nonogram.tutor import TutorCondition, TutorError
from app.sessions import kiosks

T = TypeVar("T")

TEACHERS = {"instructor", "admin"}
PLAYERS = {"kiosk"} | TEACHERS


def _desk(context: Context) -> TutorDesk:
    desk: TutorDesk = context.app.state.tutors
    return desk


def _runner(context: Context, session_id: int) -> TutorRunner:
    try:
        return _desk(context).get(session_id)
    except TutorError as error:
        raise CommandError(error.code, str(error)) from error


async def _domain(call: Awaitable[T]) -> T:
    try:
        return await call
    except TutorError as error:
        raise CommandError(error.code, str(error)) from error


def _private(view: dict[str, Any], role: str | None) -> dict[str, Any]:
    """The summary names the learner's probabilities: staff only."""
    if role == "kiosk" and "summary" in view:
        return {k: v for k, v in view.items() if k != "summary"}
    return view


class StartTutor(Command):
    participant_id: Id
    condition: TutorCondition = TutorCondition.PERSONALISED


@registry.command("nonogram.start", StartTutor, roles=PLAYERS)
async def start(context: Context, command: StartTutor) -> dict[str, Any]:
    runner = await _domain(
        _desk(context).start(participant_id=command.participant_id, condition=command.condition)
    )
    kiosks.started(context, runner.id)
    return _private(runner.view(), context.connection.role) | {"last_seq": runner.log.seq}


class Move(Command):
    session_id: Id
    row: int = Field(ge=0, le=30)
    column: int = Field(ge=0, le=30)
    mark: Literal["fill", "empty", "clear"]


@registry.command("nonogram.move", Move, roles=PLAYERS)
async def move(context: Context, command: Move) -> dict[str, Any]:
    runner = _runner(context, command.session_id)
    kiosks.own(context, command.session_id)  # after: an unknown session is not_found
    result = await _domain(runner.move(row=command.row, column=command.column, mark=command.mark))
    if context.connection.role == "kiosk":
        result.pop("correct", None)
    return result


class SessionOnly(Command):
    session_id: Id


@registry.command("nonogram.undo", SessionOnly, roles=PLAYERS)
async def undo(context: Context, command: SessionOnly) -> dict[str, Any]:
    runner = _runner(context, command.session_id)
    kiosks.own(context, command.session_id)  # after: an unknown session is not_found
    result = await _domain(runner.undo())
    if context.connection.role == "kiosk":
        result.pop("correct", None)
    return result


@registry.command("nonogram.view", SessionOnly, roles=PLAYERS | {"researcher"})
async def view(context: Context, command: SessionOnly) -> dict[str, Any]:
    runner = _runner(context, command.session_id)
    return _private(runner.view(), context.connection.role) | {"last_seq": runner.log.seq}


class StopTutor(Command):
    session_id: Id
    reason: str = Field(default="stopped by the instructor", max_length=200)


@registry.command("nonogram.stop", StopTutor, roles=TEACHERS)
async def stop(context: Context, command: StopTutor) -> None:
    runner = _runner(context, command.session_id)
    await runner.stop(command.reason)
