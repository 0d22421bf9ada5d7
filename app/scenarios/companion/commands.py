"""Websocket commands of the activity companion: the kiosk picks, stops, confirms and rates.

`robot.touch` is the robot's shoulder touch (paper 002 stops an activity that way): a robot
adapter that reports touches sends it, and it does what the kiosk's stop button does; only the
robot that speaks for the session may (app/robot/seats.py).
"""

from __future__ import annotations

from typing import Any

from pydantic import Field

from app.kit.ids import Id
from app.kit.roles import KIOSK, ROBOT, TEACHERS, Role
from app.realtime.protocol import Command, Commands, Context, Registry
from app.robot import seats as robot_seats
from app.scenarios.companion.live import COMPANIONS, CompanionDesk, CompanionRunner
from app.scenarios.companion.session import FeedbackCondition
from app.sessions import kiosks

PLAYERS = KIOSK | TEACHERS
commands = Commands()


def register(registry: Registry) -> None:
    """Add the companion's commands to the app's registry, and show a kiosk the companion's
    events it may see: what runs and what is asked, not the Q-values."""
    commands.register(registry)
    kiosks.view.show(
        {
            *("session_started", "menu_opened", "activity_announced", "activity_started"),
            *("item_shown", "activity_paused", "activity_resumed", "activity_finished"),
            *("rating_requested", "companion_finished"),
        },
        hiding={
            "activity_announced": ("probability", "probabilities"),
            "companion_finished": ("q", "updates"),
        },
    )


def _desk(context: Context) -> CompanionDesk:
    return context.state[COMPANIONS]


def _runner(context: Context, session_id: int) -> CompanionRunner:
    return _desk(context).get(session_id)  # a CompanionError is the registry's to answer


class StartCompanion(Command):
    participant_id: Id
    condition: FeedbackCondition = FeedbackCondition.COMBINED


@commands.command("companion.start", StartCompanion, roles=PLAYERS)
async def start(context: Context, command: StartCompanion) -> dict[str, Any]:
    runner = await _desk(context).start(
        participant_id=command.participant_id, condition=command.condition
    )
    kiosks.started(context, runner.id)
    return runner.view()


class Pick(Command):
    session_id: Id
    activity: str = Field(max_length=32)


@commands.command("companion.pick", Pick, roles=PLAYERS)
async def pick(context: Context, command: Pick) -> dict[str, Any]:
    runner = kiosks.playing(context, _desk(context), command.session_id)
    return await runner.act(lambda now: runner.companion.pick(now, command.activity))


class SessionOnly(Command):
    session_id: Id


@commands.command("companion.stop_activity", SessionOnly, roles=PLAYERS)
async def stop_activity(context: Context, command: SessionOnly) -> dict[str, Any]:
    runner = kiosks.playing(context, _desk(context), command.session_id)
    return await runner.act(lambda now: runner.companion.request_stop(now, source="kiosk"))


@commands.command("robot.touch", SessionOnly, roles=ROBOT)
async def touch(context: Context, command: SessionOnly) -> dict[str, Any]:
    runner = _runner(context, command.session_id)
    robot_seats.own(context, command.session_id)  # only the session's own robot touches it
    return await runner.act(lambda now: runner.companion.request_stop(now, source="robot_touch"))


class Confirm(Command):
    session_id: Id
    stop: bool


@commands.command("companion.confirm", Confirm, roles=PLAYERS)
async def confirm(context: Context, command: Confirm) -> dict[str, Any]:
    runner = kiosks.playing(context, _desk(context), command.session_id)
    return await runner.act(lambda now: runner.companion.confirm_stop(now, stop=command.stop))


class Rate(Command):
    session_id: Id
    rating: int = Field(ge=0, le=5)


@commands.command("companion.rate", Rate, roles=PLAYERS)
async def rate(context: Context, command: Rate) -> dict[str, Any]:
    runner = kiosks.playing(context, _desk(context), command.session_id)
    return await runner.act(lambda now: runner.companion.rate(now, command.rating))


@commands.command("companion.view", SessionOnly, roles=PLAYERS | {Role.RESEARCHER})
async def view(context: Context, command: SessionOnly) -> dict[str, Any]:
    return _runner(context, command.session_id).view()


class End(Command):
    session_id: Id
    reason: str = Field(default="stopped by the instructor", max_length=200)


@commands.command("companion.end", End, roles=TEACHERS)
async def end(context: Context, command: End) -> None:
    await _runner(context, command.session_id).stop(command.reason)
