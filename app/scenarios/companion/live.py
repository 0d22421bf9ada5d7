"""Live companion sessions: events logged, then shown on the kiosk and said by the robot.

As with the nonogram tutor, each command and each 2 Hz check runs under the session's lock and
commits before anyone is told. A participant's Q-values, the items they saw lately and every
user's execution times are rebuilt from the log when a session starts: nothing but the log holds
them.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from sqlalchemy import select
from sqlalchemy.ext.asyncio import AsyncSession

from app.learning.preferences import PreferenceQ
from app.participants.models import Participant
from app.robot.base import SAY, command
from app.scenarios.companion.catalogue import ACTIVITIES
from app.scenarios.companion.session import (
    Companion,
    CompanionError,
    CompanionSettings,
    Event,
    FeedbackCondition,
)
from app.sessions.engine import Engine
from app.sessions.log import EventLog
from app.sessions.models import Scenario, Session, SessionEvent, Status
from app.settings import CompanionSettings as CompanionConfig

SPOKEN = {"activity_announced", "activity_paused", "rating_requested"}


def companion_settings(s: CompanionConfig) -> CompanionSettings:
    return CompanionSettings(**s.model_dump())


class CompanionRunner:
    def __init__(
        self,
        desk: CompanionDesk,
        *,
        session: Session,
        participant: Participant,
        companion: Companion,
    ) -> None:
        self.desk = desk
        self.engine = desk.engine
        self.id = session.id
        self.participant_id = participant.id
        self.name = participant.display_name
        self.companion = companion
        self.log = EventLog(self.engine.database, self.engine.hub, session.id, seq=0)
        self.robot = self.engine.robot_for(session.id)
        self.lock = asyncio.Lock()
        self.task: asyncio.Task[None] | None = None
        self.done = asyncio.Event()

    @property
    def now(self) -> float:
        return self.engine.clock.now()

    async def _commit(self, events: list[Event]) -> None:
        batch: list[tuple[str, dict[str, Any], tuple[()]]] = []
        spoken: list[str] = []
        for kind, payload in events:
            batch.append((kind, payload, ()))
            if kind in SPOKEN:
                batch.append(
                    (
                        "subtitle",
                        {"text": payload["text"] if "text" in payload else payload["question"]},
                        (),
                    )
                )
                spoken.append(batch[-1][1]["text"])
        await self.log.commit(batch, at=self.engine.clock.wall(), feature_schema_version=0)
        for text in spoken:
            await command(self.robot, SAY, text, timeout_s=self.engine.settings.robot_timeout_s)
        if self.companion.done and not self.done.is_set():
            await self._close(Status.COMPLETED, "the session time was reached")

    async def act(self, step: Callable[[float], list[Event]]) -> dict[str, Any]:
        """Apply one of the companion's methods now, log what it gives, and answer the view."""
        async with self.lock:
            if self.done.is_set():
                raise CompanionError("not_running", "the session has ended")
            events = step(self.now)
            await self._commit(events)
            return self.view()

    async def begin(self) -> None:
        async with self.lock:
            opening = ("session_started", {"scenario": Scenario.COMPANION.value, "name": self.name})
            await self._commit([opening, *self.companion.start(self.now)])

    def view(self) -> dict[str, Any]:
        return {"session_id": self.id, "last_seq": self.log.seq, **self.companion.view(self.now)}

    async def run_loop(self) -> None:
        while not self.done.is_set():
            await self.engine.clock.sleep(self.engine.settings.tick_s)
            async with self.lock:
                if self.done.is_set():
                    break
                events = self.companion.tick(self.now)
                if events:
                    await self._commit(events)

    async def stop(self, reason: str) -> None:
        async with self.lock:
            if not self.done.is_set():
                await self._close(Status.ABORTED, reason)

    async def _close(self, status: Status, reason: str) -> None:
        summary = self.companion.summary(self.now)
        await self.log.commit(
            [("session_ended", {"status": status.value, "reason": reason, "summary": summary}, ())],
            at=self.engine.clock.wall(),
            feature_schema_version=0,
        )
        async with self.engine.sessionmaker() as db, db.begin():
            session = await db.get(Session, self.id)
            assert session is not None
            session.status, session.end_reason = status.value, reason
            session.ended_at, session.summary = self.engine.clock.wall(), summary
        self.done.set()
        self.desk.live.pop(self.id, None)


@dataclass
class CompanionDesk:
    """Every live companion session of this server."""

    engine: Engine
    settings: CompanionConfig = field(default_factory=CompanionConfig)
    live: dict[int, CompanionRunner] = field(default_factory=dict)
    history_s: dict[str, list[float]] | None = None  # execution times over all users

    def busy(self) -> set[int]:
        return {r.participant_id for r in self.live.values()}

    async def start(
        self, *, participant_id: int, condition: FeedbackCondition, others: set[int]
    ) -> CompanionRunner:
        if participant_id in others | self.busy():
            raise CompanionError(
                "already_running", f"participant {participant_id} is in a session now"
            )
        async with self.engine.sessionmaker() as db, db.begin():
            participant = await db.get(Participant, participant_id)
            if participant is None:
                raise CompanionError("unknown_participant", f"no participant {participant_id}")
            if self.history_s is None:
                self.history_s = await _execution_times(db)
            learner, recent = await _learned(
                db, participant_id=participant_id, alpha=self.settings.alpha
            )
            session = Session(
                participant_id=participant_id,
                scenario=Scenario.COMPANION.value,
                condition=condition.value,
                status=Status.RUNNING.value,
                started_at=self.engine.clock.wall(),
            )
            db.add(session)
            await db.flush()
        companion = Companion(
            condition=condition,
            learner=learner,
            history_s=self.history_s,
            recent=recent,
            settings=companion_settings(self.settings),
            seed=self.engine.settings.seed * 1_000_003 + session.id,
        )
        runner = CompanionRunner(
            self, session=session, participant=participant, companion=companion
        )
        self.live[session.id] = runner
        await runner.begin()
        runner.task = asyncio.create_task(runner.run_loop(), name=f"companion-{session.id}")
        self.engine.clock.watch(runner.task)
        return runner

    def get(self, session_id: int) -> CompanionRunner:
        runner = self.live.get(session_id)
        if runner is None:
            raise CompanionError("not_found", f"no live companion session {session_id}")
        return runner

    async def stop_all(self, *, reason: str) -> None:
        for runner in list(self.live.values()):
            await runner.stop(reason)
            if runner.task is not None:
                runner.task.cancel()


def _companion_events(kind: str) -> Any:
    return (
        select(SessionEvent.payload)
        .join(Session, Session.id == SessionEvent.session_id)
        .where(Session.scenario == Scenario.COMPANION.value, SessionEvent.type == kind)
        .order_by(SessionEvent.session_id, SessionEvent.seq)
    )


async def _execution_times(db: AsyncSession) -> dict[str, list[float]]:
    times: dict[str, list[float]] = {}
    for (payload,) in await db.execute(_companion_events("activity_finished")):
        times.setdefault(payload["activity"], []).append(float(payload["execution_s"]))
    return times


async def _learned(
    db: AsyncSession, *, participant_id: int, alpha: float
) -> tuple[PreferenceQ, dict[str, list[int]]]:
    """The participant's Q-values and recent items, replayed from their earlier sessions."""
    learner = PreferenceQ([a.name for a in ACTIVITIES], alpha=alpha)
    mine = Session.participant_id == participant_id
    for (payload,) in await db.execute(_companion_events("q_updated").where(mine)):
        if payload.get("reward") is not None:
            learner.update(payload["activity"], float(payload["reward"]))
    recent: dict[str, list[int]] = {}
    for (payload,) in await db.execute(_companion_events("activity_started").where(mine)):
        recent.setdefault(payload["activity"], []).extend(i["number"] for i in payload["items"])
    return learner, recent
