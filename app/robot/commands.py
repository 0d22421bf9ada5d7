"""`robot.subscribe`: the virtual robot page (or an adapter) acts out one session's commands,
or every session's (`robot.sessions`, which lists what it may pick, is the sessions' own)."""

from __future__ import annotations

from typing import Any

from app.kit.ids import Id
from app.kit.roles import ROBOT
from app.realtime.keys import HUB
from app.realtime.protocol import Command, Commands, Context, Registry
from app.robot import seats, virtual

commands = Commands()


def register(registry: Registry) -> None:
    """Add these commands to the app's registry."""
    commands.register(registry)


class RobotSubscribe(Command):
    session_id: Id | None = None  # None: act out every session's commands


@commands.command("robot.subscribe", RobotSubscribe, roles=ROBOT)
async def robot_subscribe(context: Context, command: RobotSubscribe) -> dict[str, Any]:
    """Act out one session's commands (and speak for it, if no other robot does), or every
    session's (speaking for none)."""
    if command.session_id is None:
        context.state[HUB].subscribe(virtual.ALL, context.connection)
        return {"channel": virtual.ALL, "speaks_for": None}
    name = virtual.channel(command.session_id)
    context.state[HUB].subscribe(name, context.connection)
    speaks = seats.subscribed(context, command.session_id)
    return {"channel": name, "speaks_for": command.session_id if speaks else None}
