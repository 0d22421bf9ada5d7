"""The watchdog (issue 22): a session whose loop stops is seen, said, logged and mended.

Every live session's 2 Hz loop notes when it last ticked. Every `CHECK_S` the watchdog looks at
each one: a loop that has not ticked for `STALL_S`, or whose task has ended while the session
is live (it crashed), is *stalled*. The tablet hears it at once (an `alert` message on the
session's channel), the log gets the task's stack or traceback, and `/readyz` answers 503 while
any session is stalled. A crashed loop is started again at once; a stuck one after
`RESTART_AFTER_S`, by cancelling it (which lets go of the session's lock) and starting it anew
from the session's log (`loop_restarted`). A session whose loop has been restarted
`MAX_RESTARTS` times and stalls again is ended, with the reason recorded.
"""

from __future__ import annotations

import asyncio
import io
import logging
import traceback
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any, Protocol

from app.db import group_commit
from app.sessions.engine import Engine
from app.sessions.leases import LeaseLost
from app.sessions.log import channel

log = logging.getLogger("insitu.watchdog")
CHECK_S = 0.5  # as often as the loops tick: a stall is seen within one tick of STALL_S
STALL_S = (
    3.0  # six missed 2 Hz ticks: no fsync or collection pause on a working server is that long
)
RESTART_AFTER_S = 6.0  # a stuck loop gets this long to come back by itself, then it is restarted
MAX_RESTARTS = 3  # a loop that keeps stopping has a fault that restarting will not mend
STEP_S = 5.0  # a restart or an ending that takes longer than this is tried again next round


class Watched(Protocol):
    """What the watchdog needs of a live session's runner (the coach's and the scenarios')."""

    id: int
    task: asyncio.Task[None] | None
    done: asyncio.Event
    last_tick_at: float
    restarts: int

    def launch(self, *, restarted: dict[str, Any] | None = None) -> None: ...

    async def abandon(self, reason: str) -> None: ...


@dataclass
class Stall:
    since: float  # when the loop last ticked
    reported: bool = False


def describe(task: asyncio.Task[None]) -> str:
    """The crashed task's traceback, or where the stuck one is waiting."""
    out = io.StringIO()
    if task.done() and not task.cancelled() and task.exception() is not None:
        error = task.exception()
        assert error is not None
        traceback.print_exception(error, file=out)
    else:
        task.print_stack(file=out)
    return out.getvalue()


class Watchdog:
    def __init__(self, engine: Engine, runners: Callable[[], Iterable[Watched]]) -> None:
        self.engine = engine
        self.runners = runners
        self.stalls: dict[int, Stall] = {}
        self.restarted = 0  # loops started again, since the process started
        self.ended = 0  # sessions ended because their loop could not be kept going

    def writer_age_s(self) -> float:
        return group_commit(self.engine.database).age_s()

    def stalled(self) -> list[int]:
        """The sessions whose loop is stalled now."""
        return sorted(self.stalls)

    async def run(self, stopping: asyncio.Event) -> None:
        """Check every CHECK_S until `stopping` is set; a failed round never ends the watch."""
        while not stopping.is_set():
            await self.engine.clock.sleep(CHECK_S)
            if stopping.is_set():
                return
            try:
                await self.check()
            except Exception:
                log.exception("a watchdog round failed")

    async def check(self) -> None:
        now = self.engine.clock.now()
        live = {r.id: r for r in self.runners() if not r.done.is_set()}
        for session_id in [s for s in self.stalls if s not in live]:
            del self.stalls[session_id]  # ended meanwhile
        age = self.writer_age_s()
        if age > STALL_S:
            log.error("the database writer has not answered for %.1f s", age)
        for runner in live.values():
            task = runner.task
            if task is None:
                continue
            crashed = task.done()
            lag = now - runner.last_tick_at
            stall = self.stalls.get(runner.id)
            if not crashed and lag < STALL_S:
                if stall is not None:
                    del self.stalls[runner.id]
                    log.warning("session %s ticks again", runner.id)
                    self._alert(runner.id, "session_recovered", lag_s=0.0)
                continue
            if stall is None:
                stall = self.stalls[runner.id] = Stall(since=runner.last_tick_at)
            if not stall.reported:
                stall.reported = True
                what = "crashed" if crashed else f"has not ticked for {lag:.1f} s"
                log.error("session %s: its loop %s\n%s", runner.id, what, describe(task))
                self._alert(runner.id, "session_stalled", lag_s=round(lag, 1))
            if crashed or lag >= RESTART_AFTER_S:
                await self._mend(runner, task, lag=lag, crashed=crashed)

    async def _mend(
        self, runner: Watched, task: asyncio.Task[None], *, lag: float, crashed: bool
    ) -> None:
        if not task.done():
            task.cancel()
            await asyncio.wait({task}, timeout=STEP_S)
            if not task.done():
                log.error("session %s: its stuck loop did not end when cancelled", runner.id)
                return
        cause = _cause(task) if crashed else "stuck"
        if runner.restarts >= MAX_RESTARTS:
            reason = (
                f"ended by the watchdog: its loop stopped {runner.restarts + 1} times ({cause})"
            )
            try:
                await asyncio.wait_for(runner.abandon(reason), STEP_S)
            except LeaseLost:  # taken over meanwhile: the new owner runs it, nothing to end here
                self.stalls.pop(runner.id, None)
                log.warning("session %s: taken over by another process while stalled", runner.id)
                return
            except Exception:
                log.exception("session %s could not be ended; trying again", runner.id)
                return
            self.ended += 1
            self.stalls.pop(runner.id, None)
            log.error("session %s ended: %s", runner.id, reason)
            return
        runner.restarts += 1
        self.restarted += 1
        runner.launch(
            restarted={"cause": cause, "stalled_s": round(lag, 1), "restarts": runner.restarts}
        )
        log.warning(
            "session %s: loop restarted (%s), restart %d", runner.id, cause, runner.restarts
        )

    def _alert(self, session_id: int, alert: str, *, lag_s: float) -> None:
        # Not a logged event: it must reach the tablet even when the log cannot be written.
        self.engine.hub.publish(
            channel(session_id),
            {"type": "alert", "alert": alert, "session_id": session_id, "lag_s": lag_s},
        )


def _cause(task: asyncio.Task[None]) -> str:
    """The crash's kind, without its message (which may carry anyone's data)."""
    if task.cancelled():
        return "cancelled"
    error = task.exception()
    return "ended" if error is None else type(error).__name__
