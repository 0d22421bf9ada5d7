"""`robot.subscribe`: the virtual robot page (or an adapter) acts out one session's commands,
or every session's; `robot.sessions`: the live sessions it may pick from."""

from __future__ import annotations

from typing import Any

from app.kit.ids import Id
from app.kit.roles import ROBOT
from app.realtime.keys import HUB
from app.realtime.protocol import Command, Commands, Context, Registry
from app.robot import virtual
from app.sessions.keys import DESKS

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


class RobotSessions(Command):
    pass


@commands.command("robot.sessions", RobotSessions, roles=ROBOT)
async def robot_sessions(context: Context, command: RobotSessions) -> list[dict[str, Any]]:
    """The live sessions of this process, for the robot page's picker: the session, its
    scenario and the participant's name (which the robot says anyway), nothing else."""
    return [
        {"session_id": session_id, "scenario": scenario, "display_name": name}
        for scenario, desk in context.state[DESKS]
        for session_id, name in sorted(desk.names().items())
    ]
