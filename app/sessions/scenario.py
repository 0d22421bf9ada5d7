"""What a scenario's live session shares, whatever its task: the log, the lock, the loop, speech
and the end.

A scenario keeps its task in a pure state machine whose methods return events (the coach's too,
`app/scenarios/c25k/coaching.py`, whose runner keeps its own 2 Hz loop); the nonogram tutor's and
the activity companion's runners subclass `ScenarioRunner` and say which events the
robot speaks (`speech`), how its machine ticks (`tick`), whether it is over (`finished`) and what
its summary is. Every change goes through `apply` under the session's lock: the events are
committed to the log, then the kiosk hears them (the hub publishes after commit), then the robot
says what they say. Nothing is told before it is stored.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Sequence
from typing import Any

from app.kit import logs
from app.robot.base import command
from app.robot.vocabulary import SAY
from app.sessions.close import close
from app.sessions.engine import Engine
from app.sessions.kinds import Status
from app.sessions.log import EventLog
from app.sessions.models import Session

Event = tuple[str, dict[str, Any]]


class ScenarioRunner:
    completed_reason = "the session's task is done"

    def __init__(
        self,
        engine: Engine,
        *,
        session: Session,
        participant_id: int,
        name: str,
        on_close: Callable[[int], object],
    ) -> None:
        self.engine = engine
        self.id = session.id
        self.participant_id = participant_id
        self.name = name
        self.log = EventLog(engine.database, engine.hub, session.id, seq=0)
        self.robot = engine.robot_for(session.id)
        self.lock = asyncio.Lock()
        self.task: asyncio.Task[None] | None = None
        self.done = asyncio.Event()
        self.last_tick_at = engine.clock.now()  # the watchdog's measure of a loop that stopped
        self.restarts = 0
        self._on_close = on_close
        self._speaking: asyncio.Task[None] | None = None

    # -- what a scenario says about itself ------------------------------------------------

    def speech(self, kind: str, payload: dict[str, Any]) -> dict[str, Any] | None:
        """The subtitle an event gives (`{"text": ..., ...}`), spoken by the robot too."""
        return None

    def tick(self, now: float) -> list[Event]:
        return []

    @property
    def finished(self) -> bool:
        return False

    def summary(self) -> dict[str, Any]:
        return {}

    # -- shared ---------------------------------------------------------------------------

    @property
    def now(self) -> float:
        return self.engine.clock.now()

    async def commit(self, events: list[Event]) -> None:
        """Log the events and their subtitles, then have the robot say them; call under lock."""
        batch: list[tuple[str, dict[str, Any], tuple[()]]] = []
        spoken: list[str] = []
        for kind, payload in events:
            batch.append((kind, payload, ()))
            subtitle = self.speech(kind, payload)
            if subtitle is not None:
                batch.append(("subtitle", subtitle, ()))
                spoken.append(subtitle["text"])
        await self.log.commit(batch, at=self.engine.clock.wall(), feature_schema_version=0)
        if spoken:
            self._say(spoken)
        if self.finished and not self.done.is_set():
            await self._close(Status.COMPLETED, self.completed_reason)

    def _say(self, texts: list[str]) -> None:
        # After the commit, off the lock: a robot that is slow to answer must hold up neither
        # the 2 Hz loop nor the kiosk's next move. Utterances keep their order.
        before = self._speaking

        async def speak() -> None:
            if before is not None:
                await asyncio.gather(before, return_exceptions=True)
            timeout = self.engine.settings.robot_timeout_s
            for text in texts:
                await command(self.robot, SAY, text, timeout_s=timeout)

        self._speaking = asyncio.create_task(speak())
        self.engine.clock.watch(self._speaking)

    async def apply(self, step: Callable[[float], list[Event]]) -> list[Event]:
        """Run one of the state machine's methods now, under the lock, and commit its events."""
        async with self.lock:
            if self.done.is_set():
                raise self.closed_error()
            events = step(self.now)
            await self.commit(events)
            return events

    def closed_error(self) -> Exception:
        return RuntimeError("the session has ended")

    async def run_loop(self, *, restarted: dict[str, Any] | None = None) -> None:
        """The 2 Hz check: timers of the task (pauses, activity ends, timeouts)."""
        logs.session_id.set(self.id)  # this task's log lines name the session
        if restarted is not None:
            async with self.lock:
                await self.log.resync()
                await self.commit([("loop_restarted", restarted)])
        while not self.done.is_set():
            await self.engine.clock.sleep(self.engine.settings.tick_s)
            async with self.lock:
                if self.done.is_set():
                    break
                events = self.tick(self.now)
                if events:
                    await self.commit(events)
                self.last_tick_at = self.now
        if self._speaking is not None:
            await asyncio.gather(self._speaking, return_exceptions=True)

    def launch(self, *, restarted: dict[str, Any] | None = None) -> None:
        self.last_tick_at = self.now
        self.task = asyncio.create_task(
            self.run_loop(restarted=restarted), name=f"session-{self.id}"
        )
        self.engine.clock.watch(self.task)

    async def abandon(self, reason: str) -> None:
        """End the session for good (its loop could not be kept going)."""
        await self.stop(reason)

    async def stop(self, reason: str) -> None:
        async with self.lock:
            if not self.done.is_set():
                await self._close(Status.ABORTED, reason)

    async def _close(self, status: Status, reason: str) -> None:
        def closed(summary: dict[str, Any]) -> None:
            self.done.set()
            self._on_close(self.id)

        await close(
            self.engine,
            self.log,
            status=status,
            reason=reason,
            summary=self.summary,
            feature_schema_version=0,
            closed=closed,
        )


async def stop_every(runners: Sequence[ScenarioRunner], *, reason: str) -> None:
    """Close each session with the reason (the server is going down) and end its loop."""
    for runner in runners:
        await runner.stop(reason)
        if runner.task is not None:
            runner.task.cancel()
