"""Bounds on work that would otherwise pile up: how many at once, how many may wait, per whom.

Issue 31: the live sessions share the event loop with every request, so each kind of costly
request (a sign-in's argon2, an analysis, an export, a replay) goes through a `Gate`: at most
`at_once` run, at most `waiting` more wait their turn, and the next is refused at once (`Busy`:
503 on REST, `busy` on a socket) rather than queued without end. `PerKey` bounds how many one
principal (a staff account, an address) holds at once: one researcher's ten tabs are refused
(429) before they take every export slot from the others.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator, Hashable
from contextlib import asynccontextmanager
from dataclasses import dataclass, field


class Busy(Exception):
    """No room: the gate is full and its waiting line too, or this principal holds its share."""


@dataclass
class Gate:
    at_once: int
    waiting: int
    _free: asyncio.Semaphore | None = field(default=None, repr=False)
    _queued: int = 0

    @asynccontextmanager
    async def enter(self) -> AsyncIterator[None]:
        """Hold a place for the body; `Busy` at once if nobody may wait any more."""
        if self._free is None:  # made on first use, inside the running loop
            self._free = asyncio.Semaphore(self.at_once)
        if self._free.locked() and self._queued >= self.waiting:
            raise Busy
        self._queued += 1
        try:
            await self._free.acquire()
        finally:
            self._queued -= 1
        try:
            yield
        finally:
            self._free.release()


@dataclass
class PerKey:
    limit: int
    _held: dict[Hashable, int] = field(default_factory=dict, repr=False)

    @asynccontextmanager
    async def enter(self, key: Hashable) -> AsyncIterator[None]:
        """Hold one of `key`'s `limit` places (checked and taken with no await between)."""
        if self._held.get(key, 0) >= self.limit:
            raise Busy
        self._held[key] = self._held.get(key, 0) + 1
        try:
            yield
        finally:
            self._held[key] -= 1
            if not self._held[key]:
                del self._held[key]
