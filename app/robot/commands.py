"""`robot.subscribe`: the virtual robot page (or an adapter) acts out one session's commands,
or every session's (`robot.sessions`, which lists what it may pick, is the sessions' own)."""

from __future__ import annotations

from typing import Any

from app.kit.ids import Id
from app.kit.roles import ROBOT
from app.realtime.keys import HUB
from app.realtime.protocol import Command, Commands, Context, Registry
from app.robot import virtual

commands = Commands()


def register(registry: Registry) -> None:
    """Add these commands to the app's registry."""
    commands.register(registry)


class RobotSubscribe(Command):
    session_id: Id | None = None  # None: act out every session's commands


@commands.command("robot.subscribe", RobotSubscribe, roles=ROBOT)
async def robot_subscribe(context: Context, command: RobotSubscribe) -> dict[str, Any]:
    name = virtual.ALL if command.session_id is None else virtual.channel(command.session_id)
    context.state[HUB].subscribe(name, context.connection)
    return {"channel": name}
