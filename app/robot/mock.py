"""A robot that records its commands, for tests and headless runs; it can be made to fail."""

from __future__ import annotations

import asyncio

from app.robot.vocabulary import ALL_CAPABILITIES


class MockRobot:
    name = "mock"
    capabilities = ALL_CAPABILITIES

    def __init__(self) -> None:
        self.commands: list[tuple[str, str]] = []
        self.broken = False  # raise on every command, as a robot whose process died
        self.hanging = False  # never answer, as a robot on a dead network link

    async def _record(self, name: str, argument: str) -> None:
        if self.hanging:
            await asyncio.Event().wait()
        if self.broken:
            raise ConnectionError("robot is not responding")
        self.commands.append((name, argument))

    async def say(self, text: str) -> None:
        await self._record("say", text)

    async def animate(self, name: str) -> None:
        await self._record("animate", name)

    async def lean(self, direction: str) -> None:
        await self._record("lean", direction)

    async def eye_colour(self, colour: str) -> None:
        await self._record("eye_colour", colour)
