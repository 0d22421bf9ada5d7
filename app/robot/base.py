"""The robot interface, and calling it so that a failing robot never stops a session."""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

# Speech is started, not waited for; no command should take longer than this to be accepted.
DEFAULT_TIMEOUT_S = 3.0


class Robot(Protocol):
    name: str
    capabilities: frozenset[str]

    async def say(self, text: str) -> None: ...

    async def animate(self, name: str) -> None: ...

    async def lean(self, direction: str) -> None:
        """`forward` (get closer) or `back` (back off)."""

    async def eye_colour(self, colour: str) -> None: ...


@runtime_checkable
class Sensing(Protocol):
    """A robot that carries sensors (a ROS robot's topics): it feeds a session its readings."""

    def sense(self, submit: Callable[[Any], object]) -> None: ...


async def command(
    robot: Robot, name: str, argument: str, *, timeout_s: float = DEFAULT_TIMEOUT_S
) -> str | None:
    """Send one command; None if it went through or is not supported, else what went wrong."""
    if name not in robot.capabilities:
        return None
    try:
        await asyncio.wait_for(getattr(robot, name)(argument), timeout_s)
    except TimeoutError:
        return f"{robot.name}: {name} timed out after {timeout_s:g} s"
    except Exception as error:  # a robot may fail in any way; the session must go on
        return f"{robot.name}: {name} failed: {error}"
    return None
