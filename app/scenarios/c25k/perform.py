"""Telling the robot, after the events are committed: each command in turn, a failure logged
once as `robot_error` (the rest of that action would fail the same way), recovery as
`robot_online`; nothing is logged after the session has ended."""

from __future__ import annotations

from typing import TYPE_CHECKING

from app.robot import base as robot
from app.scenarios.c25k.records import Batch

if TYPE_CHECKING:
    from app.scenarios.c25k.runner import SessionRunner


async def perform(runner: SessionRunner, commands: list[tuple[str, str]]) -> None:
    """Send one action's commands to the runner's robot."""
    timeout = runner.engine.settings.robot_timeout_s
    for name, argument in commands:
        error = await robot.command(runner.robot, name, argument, timeout_s=timeout)
        if error is not None:
            async with runner.lock:
                if runner.done.is_set():
                    return  # nothing is logged after session_ended (the chaos test's find)
                runner.robot_online = False
                runner.stats.robot_errors += 1
                failed = Batch()
                failed.add("robot_error", {"message": error, "command": name})
                await runner.commit(failed)
            return  # the rest of this action would fail the same way
    if not runner.robot_online:
        async with runner.lock:
            if runner.done.is_set():
                return
            runner.robot_online = True
            back = Batch()
            back.add("robot_online", {"robot": runner.robot.name})
            await runner.commit(back)
