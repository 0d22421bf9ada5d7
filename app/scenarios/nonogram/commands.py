"""Websocket commands of the nonogram tutor: the kiosk plays, staff start and stop and watch.

Events reach the kiosk through `session.subscribe` like any session's; the kiosk's view of a move
leaves out whether it was correct (that would give the solution away).
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field

from app.kit.ids import Id
from app.kit.roles import KIOSK, TEACHERS, DeviceRole, Role
from app.realtime.protocol import Command, Commands, Context, Registry
from app.scenarios.nonogram.live import TUTORS, TutorDesk, TutorRunner
from app.scenarios.nonogram.tutor import TutorCondition
from app.sessions import kiosks

PLAYERS = KIOSK | TEACHERS
commands = Commands()


def register(registry: Registry) -> None:
    """Add the tutor's commands to the app's registry, and show a kiosk the tutor's events
    it may see: the puzzle and the board, never the solution (whether a move was right)."""
    commands.register(registry)
    kiosks.view.show(
        {"session_started", "puzzle_started", "move", "puzzle_solved", "tutor_finished"},
        hiding={"move": ("correct",), "tutor_finished": ("probabilities",)},
    )


def _desk(context: Context) -> TutorDesk:
    return context.state[TUTORS]


def _runner(context: Context, session_id: int) -> TutorRunner:
    return _desk(context).get(session_id)  # a TutorError is the registry's to answer


def _private(view: dict[str, Any], role: str | None) -> dict[str, Any]:
    """The summary names the learner's probabilities: staff only."""
    if role == DeviceRole.KIOSK and "summary" in view:
        return {k: v for k, v in view.items() if k != "summary"}
    return view


class StartTutor(Command):
    participant_id: Id
    condition: TutorCondition = TutorCondition.PERSONALISED


@commands.command("nonogram.start", StartTutor, roles=PLAYERS)
async def start(context: Context, command: StartTutor) -> dict[str, Any]:
    runner = await _desk(context).start(
        participant_id=command.participant_id, condition=command.condition
    )
    kiosks.started(context, runner.id)
    return _private(runner.view(), context.connection.role) | {"last_seq": runner.log.seq}


class Move(Command):
    session_id: Id
    row: int = Field(ge=0, le=30)
    column: int = Field(ge=0, le=30)
    mark: Literal["fill", "empty", "clear"]


@commands.command("nonogram.move", Move, roles=PLAYERS)
async def move(context: Context, command: Move) -> dict[str, Any]:
    runner = kiosks.playing(context, _desk(context), command.session_id)
    result = await runner.move(row=command.row, column=command.column, mark=command.mark)
    if context.connection.role == DeviceRole.KIOSK:
        result.pop("correct", None)
    return result


class SessionOnly(Command):
    session_id: Id


@commands.command("nonogram.undo", SessionOnly, roles=PLAYERS)
async def undo(context: Context, command: SessionOnly) -> dict[str, Any]:
    runner = kiosks.playing(context, _desk(context), command.session_id)
    result = await runner.undo()
    if context.connection.role == DeviceRole.KIOSK:
        result.pop("correct", None)
    return result


@commands.command("nonogram.view", SessionOnly, roles=PLAYERS | {Role.RESEARCHER})
async def view(context: Context, command: SessionOnly) -> dict[str, Any]:
    runner = _runner(context, command.session_id)
    return _private(runner.view(), context.connection.role) | {"last_seq": runner.log.seq}


class StopTutor(Command):
    session_id: Id
    reason: str = Field(default="stopped by the instructor", max_length=200)


@commands.command("nonogram.stop", StopTutor, roles=TEACHERS)
async def stop(context: Context, command: StopTutor) -> None:
    runner = _runner(context, command.session_id)
    await runner.stop(command.reason)
