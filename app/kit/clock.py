"""The injected clock (docs/architecture.md): every timer reads one, real for live use,
simulated in tests.

A simulated clock moves only when told (`advance`); each sleeper it wakes runs until it sleeps
again or ends before time moves on, so a 30-minute session runs headless in about a second and
the same seed gives the same run.
"""

from __future__ import annotations

import asyncio
import heapq
import itertools
import time
from datetime import UTC, datetime, timedelta
from typing import Protocol

SIMULATION_EPOCH = datetime(2026, 1, 5, 9, 0, tzinfo=UTC)


class Clock(Protocol):
    def now(self) -> float:
        """Seconds on a monotonic scale."""

    def wall(self) -> datetime:
        """The time of day, for timestamps people read."""

    async def sleep(self, seconds: float) -> None: ...

    def watch(self, task: asyncio.Task[object]) -> None:
        """A task whose timing matters: the clock waits for it to sleep or end."""


class RealClock:
    def now(self) -> float:
        return time.monotonic()

    def wall(self) -> datetime:
        return datetime.now(UTC)

    async def sleep(self, seconds: float) -> None:
        await asyncio.sleep(seconds)

    def watch(self, task: asyncio.Task[object]) -> None:
        return None  # real time waits for nobody


class SimulatedClock:
    def __init__(self, *, start: datetime = SIMULATION_EPOCH) -> None:
        self._now = 0.0
        self._start = start
        self._sleepers: list[tuple[float, int, asyncio.Future[None]]] = []
        self._order = itertools.count()
        self._awake: set[asyncio.Task[object]] = set()
        self._watched: set[asyncio.Task[object]] = set()
        self._settled: asyncio.Event | None = None
        # The time of day is read several times a tick (the tick, its commit, the driver): made
        # once per move of the clock (issue 32 item 6); a datetime cannot change.
        self._wall = (self._now, start)

    def now(self) -> float:
        return self._now

    def wall(self) -> datetime:
        at, wall = self._wall
        if at != self._now:
            wall = self._start + timedelta(seconds=self._now)
            self._wall = (self._now, wall)
        return wall

    async def sleep(self, seconds: float) -> None:
        task = asyncio.current_task()
        future: asyncio.Future[None] = asyncio.get_running_loop().create_future()
        heapq.heappush(self._sleepers, (self._now + max(seconds, 0.0), next(self._order), future))
        if task is not None:
            self._rest(task)
        await future
        if task is not None:
            self._track(task)

    def watch(self, task: asyncio.Task[object]) -> None:
        """Count `task` as running until it first sleeps on this clock or ends."""
        if not task.done():
            self._track(task)

    def _track(self, task: asyncio.Task[object]) -> None:
        self._awake.add(task)
        if task not in self._watched:
            self._watched.add(task)
            task.add_done_callback(self._finished)

    def _rest(self, task: asyncio.Task[object]) -> None:
        self._awake.discard(task)
        if not self._awake and self._settled is not None:
            self._settled.set()

    def _finished(self, task: asyncio.Task[object]) -> None:
        self._watched.discard(task)
        self._rest(task)

    async def advance(self, seconds: float) -> None:
        """Move time on by `seconds`, letting every sleeper due on the way run in order."""
        target = self._now + seconds
        await self._settle()
        while self._sleepers and self._sleepers[0][0] <= target:
            at, _, future = heapq.heappop(self._sleepers)
            if future.done():
                continue
            self._now = at
            future.set_result(None)
            await self._settle()
        self._now = target

    async def _settle(self) -> None:
        # Let the woken task start, then wait until every awake task sleeps again or ends.
        await asyncio.sleep(0)
        while self._awake:
            self._settled = asyncio.Event()
            await self._settled.wait()
        self._settled = None


async def sleep_unless(clock: Clock, seconds: float, stopping: asyncio.Event) -> bool:
    """`clock.sleep(seconds)` in this task, cut short when `stopping` is set; whether it is.

    For a loop that checks `stopping` between rounds: it ends as soon as the event is set, not
    after the sleep it is in (a simulated clock no longer moves at shutdown: the lease keeper and
    the learner's follower each held a test server's shutdown for its 10 s limit). Only the
    sleep is cut, never a round: once the sleep is over, the event no longer cancels anything.
    """
    if stopping.is_set():
        return True
    task = asyncio.current_task()
    assert task is not None, "sleep_unless runs in a task"
    sleeping, cut = True, False

    def wake(_: object) -> None:
        nonlocal cut
        if sleeping and stopping.is_set():
            cut = True
            task.cancel()

    waiter = asyncio.ensure_future(stopping.wait())
    waiter.add_done_callback(wake)
    try:
        await clock.sleep(seconds)
    except asyncio.CancelledError:
        if not cut or task.uncancel() > 0:  # cancelled by someone else too: theirs goes on
            raise
    finally:
        sleeping = False
        waiter.cancel()
    return stopping.is_set()
