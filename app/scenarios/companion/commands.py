"""Websocket commands of the activity companion: the kiosk picks, stops, confirms and rates.

`robot.touch` is the robot's shoulder touch (paper 002 stops an activity that way): a robot
adapter that reports touches sends it, and it does what the kiosk's stop button does.
"""

from __future__ import annotations

from collections.abc import Awaitable
from typing import Any, TypeVar

from pydantic import Field

from app.kit.ids import Id
from app.realtime.endpoints import registry
from app.realtime.protocol import Command, CommandError, Context
from app.scenarios.companion.live import CompanionDesk, CompanionRunner
from app.scenarios.companion.session import CompanionError, FeedbackCondition
from app.sessions import kiosks

T = TypeVar("T")

TEACHERS = {"instructor", "admin"}
PLAYERS = {"kiosk"} | TEACHERS


def _desk(context: Context) -> CompanionDesk:
    desk: CompanionDesk = context.app.state.companions
    return desk


def _runner(context: Context, session_id: int) -> CompanionRunner:
    try:
        return _desk(context).get(session_id)
    except CompanionError as error:
        raise CommandError(error.code, str(error)) from error


async def _domain(call: Awaitable[T]) -> T:
    try:
        return await call
    except CompanionError as error:
        raise CommandError(error.code, str(error)) from error


class StartCompanion(Command):
    participant_id: Id
    condition: FeedbackCondition = FeedbackCondition.COMBINED


@registry.command("companion.start", StartCompanion, roles=PLAYERS)
async def start(context: Context, command: StartCompanion) -> dict[str, Any]:
    state = context.app.state
    others = {r.participant_id for r in state.engine.live.values()}
    others |= {r.participant_id for r in state.tutors.live.values()}
    runner = await _domain(
        _desk(context).start(
            participant_id=command.participant_id, condition=command.condition, others=others
        )
    )
    kiosks.started(context, runner.id)
    return runner.view()


class Pick(Command):
    session_id: Id
    activity: str = Field(max_length=32)


@registry.command("companion.pick", Pick, roles=PLAYERS)
async def pick(context: Context, command: Pick) -> dict[str, Any]:
    runner = _runner(context, command.session_id)
    kiosks.own(context, command.session_id)  # after: an unknown session is not_found
    return await _domain(runner.act(lambda now: runner.companion.pick(now, command.activity)))


class SessionOnly(Command):
    session_id: Id


@registry.command("companion.stop_activity", SessionOnly, roles=PLAYERS)
async def stop_activity(context: Context, command: SessionOnly) -> dict[str, Any]:
    runner = _runner(context, command.session_id)
    kiosks.own(context, command.session_id)  # after: an unknown session is not_found
    return await _domain(runner.act(lambda now: runner.companion.request_stop(now, source="kiosk")))


@registry.command("robot.touch", SessionOnly, roles={"robot"})
async def touch(context: Context, command: SessionOnly) -> dict[str, Any]:
    runner = _runner(context, command.session_id)
    return await _domain(
        runner.act(lambda now: runner.companion.request_stop(now, source="robot_touch"))
    )


class Confirm(Command):
    session_id: Id
    stop: bool


@registry.command("companion.confirm", Confirm, roles=PLAYERS)
async def confirm(context: Context, command: Confirm) -> dict[str, Any]:
    runner = _runner(context, command.session_id)
    kiosks.own(context, command.session_id)  # after: an unknown session is not_found
    return await _domain(
        runner.act(lambda now: runner.companion.confirm_stop(now, stop=command.stop))
    )


class Rate(Command):
    session_id: Id
    rating: int = Field(ge=0, le=5)


@registry.command("companion.rate", Rate, roles=PLAYERS)
async def rate(context: Context, command: Rate) -> dict[str, Any]:
    runner = _runner(context, command.session_id)
    kiosks.own(context, command.session_id)  # after: an unknown session is not_found
    return await _domain(runner.act(lambda now: runner.companion.rate(now, command.rating)))


@registry.command("companion.view", SessionOnly, roles=PLAYERS | {"researcher"})
async def view(context: Context, command: SessionOnly) -> dict[str, Any]:
    return _runner(context, command.session_id).view()


class End(Command):
    session_id: Id
    reason: str = Field(default="stopped by the instructor", max_length=200)


@registry.command("companion.end", End, roles=TEACHERS)
async def end(context: Context, command: End) -> None:
    await _runner(context, command.session_id).stop(command.reason)
