"""One live C25K session: the 2 Hz loop around its pure state machine (`Coaching`).

Every change to the run (a tick, the instructor's answer, the participant's PRE answer, what the
robot did) happens under the session's lock: the machine's method returns a batch, the batch is
logged in one transaction, and only then is it published and the robot told (in a task of its
own, off the lock). The instructor's and kiosk's commands are in `control.py`, the end in
`ending.py`.

With several processes, a write refused because another process took the session over
(`LeaseLost`: this one stalled past its lease) makes the runner let go at once (`lose`): it
leaves the engine, its loop ends, it writes and publishes nothing more, and a command that was
under way is relayed to the new owner (the refusal is `not_found` here).
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from functools import partial
from typing import Any

from app.kit import logs
from app.kit.clock import RealClock
from app.moderation.moderator import ModerationError
from app.participants.models import Participant
from app.programme.plan import Segment
from app.robot import base as robot
from app.scenarios.c25k import ending
from app.scenarios.c25k.coaching import Coaching
from app.scenarios.c25k.records import Batch, user_record
from app.scenarios.c25k.state import C25K_SCHEMA
from app.sensors.readings import FaceIn, HeartRateIn, SpeedIn
from app.sensors.simulated import SensorSource, SimulatedSensors
from app.sessions.engine import Engine
from app.sessions.kinds import Condition, Status
from app.sessions.leases import LeaseLost
from app.sessions.log import EventLog
from app.sessions.models import Session

log = logging.getLogger("insitu.leases")
# Live sessions tick on a shared grid of 25 ms (20 slots a tick): the sessions of one slot wake
# in one turn of the loop, and their batches go in one group commit, where sessions ticking at
# random moments (200 a second at 100 sessions) each woke the loop and, on an idle machine,
# often made a group of their own: a transaction, a trip to the writer's thread and a wake-up
# of the loop each (issue 35). A slot's sessions wait for each other's ticks (~0.5 ms each)
# before the group goes: a few ms at most at 100 sessions.
GRID_S = 0.025


def until_next(now: float, *, began: float, tick_s: float, grid_s: float | None) -> float:
    """How long to sleep before the next tick. 2 Hz from one tick's start to the next: the
    tick's own time (and any wait for the lock or the writer) comes off the sleep, and a late
    tick does not make the rest late. With a grid, the tick falls on its nearest point."""
    wait = tick_s - min(tick_s, now - began)
    if grid_s is None:
        return wait
    return max(0.0, round((now + wait) / grid_s) * grid_s - now)


class SessionRunner:
    def __init__(
        self,
        engine: Engine,
        *,
        session: Session,
        participant: Participant,
        week: int,
        run: int,
        segments: list[Segment],
        heard: dict[tuple[str, str], int],
    ) -> None:
        self.engine = engine
        self.id = session.id
        self.participant_id = participant.id
        self.name = participant.display_name
        seed = engine.settings.seed * 1_000_003 + session.id
        sensors: SensorSource | None = None
        if engine.sensors_for is not None:
            sensors = engine.sensors_for(participant.id)
        elif engine.settings.simulated_sensors:
            # a resting rate not known: a typical adult's 70 bpm for the simulated heart
            resting = participant.resting_heart_rate or 70
            sensors = SimulatedSensors(resting_heart_rate=resting, seed=seed)
        self.coach = Coaching(
            engine,
            session_id=session.id,
            condition=Condition(session.condition),
            participant_id=participant.id,
            name=participant.display_name,
            record=user_record(participant),
            programme_before_s=participant.time_on_programme_s,
            week=week,
            run=run,
            segments=segments,
            heard=heard,
            sensors=sensors,
            seed=seed,
            started_at=engine.clock.now(),
        )
        self.robot = engine.robot_for(session.id)
        if isinstance(self.robot, robot.Sensing):  # its readings pass the same checks as a device's
            self.robot.sense(self.submit)
        self.log = EventLog(
            engine.database, engine.hub, session.id, seq=0, flush_every=engine.settings.flush_every
        )
        self.lock = asyncio.Lock()
        self.last_tick_at = engine.clock.now()  # the watchdog's measure of a loop that stopped
        self._tick_began = self.last_tick_at  # the 2 Hz schedule counts from each tick's start
        self.restarts = 0
        self.done = asyncio.Event()
        self.final_summary: dict[str, Any] | None = None  # as logged when the session ended
        self.resumed: dict[str, Any] | None = None  # set when this process took it over
        self.lost = False  # another process took it over: nothing more is done here
        self.task: asyncio.Task[None] | None = None
        self._performing: set[asyncio.Task[None]] = set()

    @property
    def elapsed(self) -> float:
        return self.coach.elapsed(self.engine.clock.now())

    @property
    def mode(self) -> str:
        return self.coach.mode

    def submit(self, reading: HeartRateIn | SpeedIn | FaceIn) -> dict[str, float]:
        """A device's reading (validated; raises ReadingRejected); it counts from the next tick."""
        clock = self.engine.clock
        return self.coach.submit(reading, now=clock.now(), wall=clock.wall())

    # -- the loop ----------------------------------------------------------------------------

    async def run_loop(self, *, restarted: dict[str, Any] | None = None) -> None:
        """Run the session to its end on the engine's clock (`restarted`: by the watchdog), or
        until another process takes it over."""
        logs.session_id.set(self.id)  # this task's log lines name the session
        try:
            await self._run(restarted)
        except LeaseLost:
            return  # `commit` let go of the session
        if self._performing:
            await asyncio.gather(*self._performing, return_exceptions=True)

    async def _run(self, restarted: dict[str, Any] | None) -> None:
        clock = self.engine.clock
        async with self.lock:
            intro = Batch()
            if restarted is not None:  # this process's loop stalled or crashed
                await self.log.resync()
                intro.add("loop_restarted", restarted)
            elif self.resumed is not None:  # another process ran it until it died
                intro.add("session_resumed", self.resumed)
            else:
                intro.add("session_started", self.coach.intro())
            self._tick_began = clock.now()
            await self.commit(intro)
            self.last_tick_at = clock.now()
        while not self.done.is_set():
            await clock.sleep(self._until_next(clock.now()))
            async with self.lock:
                if self.done.is_set():
                    break
                if self.coach.finished(clock.now()):
                    await self.finish(Status.COMPLETED, "programme run completed")
                    break
                self._tick_began = clock.now()
                await self.commit(self._tick())
                self.last_tick_at = clock.now()

    def _until_next(self, now: float) -> float:
        real = isinstance(self.engine.clock, RealClock)  # a simulated run keeps its own times
        return until_next(
            now,
            began=self._tick_began,
            tick_s=self.engine.settings.tick_s,
            grid_s=GRID_S if real else None,
        )

    def _tick(self) -> Batch:
        return self.coach.tick(self.engine.clock.now(), self.engine.clock.wall())

    def launch(self, *, restarted: dict[str, Any] | None = None) -> None:
        """Start (or, after a stall, start again) the 2 Hz loop as this session's task."""
        self.last_tick_at = self.engine.clock.now()
        self.task = asyncio.create_task(
            self.run_loop(restarted=restarted), name=f"session-{self.id}"
        )
        self.engine.clock.watch(self.task)

    # -- changes from outside the loop ---------------------------------------------------------

    @asynccontextmanager
    async def holding(self) -> AsyncIterator[None]:
        """The session's lock, for a command that changes it: refused once the session has ended
        (a command that waited for the lock while the session closed logs nothing after its end)."""
        async with self.lock:
            if self.lost:  # it waited for the lock while another process took the session
                raise LeaseLost(self.id)
            if self.done.is_set():
                raise ModerationError("ended", f"session {self.id} has ended")
            yield

    async def apply(self, step: Callable[[float], Batch]) -> Batch:
        """Run one of the machine's methods now, under the lock, and commit what it returns."""
        async with self.holding():
            batch = step(self.engine.clock.now())
            await self.commit(batch)
            return batch

    async def stop(self, reason: str) -> None:
        """End the session early, with the reason recorded."""
        async with self.lock:
            if self.lost:
                raise LeaseLost(self.id)
            if not self.done.is_set():
                await self.finish(Status.ABORTED, reason)

    async def abandon(self, reason: str) -> None:
        """End the session for good (its loop could not be kept going); one taken over by
        another process meanwhile is that process's to run, not to end."""
        if not self.lost:
            await self.stop(reason)

    def lose(self) -> None:
        """Another process runs the session now: let go of it here without a word (whatever
        this runner still wanted to write is refused). Its loop ends at its next wake; nothing
        is cancelled, so a step under way finishes (and is refused) rather than half-runs."""
        if self.lost or self.done.is_set():
            return
        self.lost = True
        self.done.set()
        if self.engine.live.get(self.id) is self:
            del self.engine.live[self.id]
        self.engine.hub.moved(self.id)
        log.warning("session %s: taken over by another process, let go here", self.id)

    # -- commit, then tell the robot -----------------------------------------------------------

    async def commit(self, batch: Batch) -> None:
        """Log the batch in one transaction; after it commits, publish it and tell the robot.
        `LeaseLost`: refused, and the session let go (`lose`)."""
        try:
            await self.log.commit(
                batch.events,
                at=self.engine.clock.wall(),
                feature_schema_version=C25K_SCHEMA.version,
                telling=bool(batch.commands),
            )
        except LeaseLost:
            self.lose()
            raise
        if batch.commands:
            task = asyncio.create_task(self._perform(list(batch.commands)))
            self.engine.clock.watch(task)
            self._performing.add(task)
            task.add_done_callback(self._performing.discard)

    async def _perform(self, commands: list[tuple[str, str]]) -> None:
        """Send one action's commands in turn: a failure is logged once as `robot_error` (the
        rest of that action would fail the same way), recovery as `robot_online`."""
        timeout = self.engine.settings.robot_timeout_s
        for name, argument in commands:
            error = await robot.command(self.robot, name, argument, timeout_s=timeout)
            if error is not None:
                await self._robot_did(partial(self.coach.robot_failed, error, name))
                return
        if not self.coach.robot_online:
            await self._robot_did(partial(self.coach.robot_back, self.robot.name))

    async def _robot_did(self, step: Callable[[], Batch]) -> None:
        async with self.lock:
            if self.done.is_set():
                return  # nothing is logged after session_ended (the chaos test's find)
            batch = step()
            if batch.events:
                with contextlib.suppress(LeaseLost):  # let go of: the new owner's robot now
                    await self.commit(batch)

    # -- the end -------------------------------------------------------------------------------

    async def finish(self, status: Status, reason: str) -> None:
        """Close the session, fold the run into the user record, log its summary (`LeaseLost`:
        another process runs it now, and this one lets go of it)."""
        try:
            await ending.finish(self, status, reason)
        except LeaseLost:
            self.lose()
            raise
