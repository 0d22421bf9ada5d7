"""Live tutoring sessions: the tutor's events logged, then shown on the kiosk and said by the robot.

A session's tutor runs under a lock: a move, an undo and the 2 Hz check each take it, change the
tutor, commit what happened, and only then tell anyone (DESIGN.md: the log is the source of
truth). Exp3 carries over between a participant's sessions: it is rebuilt from their logged
rewards, in order, so nothing but the log holds its state.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from sqlalchemy import select
from sqlalchemy.ext.asyncio import AsyncSession

from app.behaviour.dialogues import Dialogues
from app.learning.exp3 import Exp3
from app.participants.models import Participant
from app.robot.base import SAY, command
from app.scenarios.nonogram import support
from app.scenarios.nonogram.tutor import Event, Tutor, TutorCondition, TutorError, TutorSettings
from app.scenarios.nonogram.user_model import Rules
from app.sessions.engine import Engine
from app.sessions.log import EventLog
from app.sessions.models import Scenario, Session, SessionEvent, Status
from app.settings import NonogramSettings

SPEECH = "support"  # dialogues/<category>.support.txt


def tutor_settings(s: NonogramSettings) -> TutorSettings:
    return TutorSettings(
        pre_level=s.pre_level,
        interaction=tuple(s.interaction),
        post_level=s.post_level,
        gamma=s.gamma,
        horizon=s.horizon,
        rules=Rules(move_s=s.move_s, set_n=s.set_n, set_s=s.set_s, calm_s=s.calm_s),
    )


class TutorRunner:
    def __init__(
        self, desk: TutorDesk, *, session: Session, participant: Participant, tutor: Tutor
    ) -> None:
        engine = desk.engine
        self.desk = desk
        self.engine = engine
        self.id = session.id
        self.participant_id = participant.id
        self.name = participant.display_name
        self.tutor = tutor
        self.log = EventLog(engine.database, engine.hub, session.id, seq=0)
        self.robot = engine.robot_for(session.id)
        self.lock = asyncio.Lock()
        self.heard: dict[str, int] = {}
        self.task: asyncio.Task[None] | None = None
        self.done = asyncio.Event()

    @property
    def now(self) -> float:
        return self.engine.clock.now()

    async def _commit(self, events: list[Event]) -> None:
        spoken: list[str] = []
        batch: list[tuple[str, dict[str, Any], tuple[()]]] = []
        for kind, payload in events:
            batch.append((kind, payload, ()))
            if kind == "support_given":
                text = self._utterance(payload["category"], payload["values"])
                batch.append(("subtitle", {"text": text, "category": payload["category"]}, ()))
                spoken.append(text)
        await self.log.commit(batch, at=self.engine.clock.wall(), feature_schema_version=0)
        for text in spoken:
            await command(self.robot, SAY, text, timeout_s=self.engine.settings.robot_timeout_s)
        if self.tutor.done and not self.done.is_set():
            await self._close(Status.COMPLETED, "the protocol finished")

    def _utterance(self, category: str, values: dict[str, str]) -> str:
        last = self.heard.get(category)
        said = self.desk.dialogues.next(category, SPEECH, last_index=last, **values)
        self.heard[category] = said.index
        return said.text

    async def begin(self) -> None:
        async with self.lock:
            opening = ("session_started", {"scenario": Scenario.NONOGRAM.value, "name": self.name})
            await self._commit([opening, *self.tutor.start(self.now)])

    async def move(self, *, row: int, column: int, mark: str) -> dict[str, Any]:
        async with self.lock:
            events = self.tutor.move(self.now, row=row, column=column, mark=mark)
            await self._commit(events)
            return self._result(events)

    async def undo(self) -> dict[str, Any]:
        async with self.lock:
            events = self.tutor.undo(self.now)
            await self._commit(events)
            return self._result(events)

    def _result(self, events: list[Event]) -> dict[str, Any]:
        move = next(p for k, p in events if k == "move")
        return {
            "correct": move["correct"],
            "solved": any(k == "puzzle_solved" for k, _ in events),
            "finished": self.tutor.done,
        }

    def view(self) -> dict[str, Any]:
        if self.tutor.done:
            return {"session_id": self.id, "finished": True, "summary": self.tutor.summary()}
        return {"session_id": self.id, "finished": False, **self.tutor.view()}

    async def run_loop(self) -> None:
        tick = self.engine.settings.tick_s
        while not self.done.is_set():
            await self.engine.clock.sleep(tick)
            async with self.lock:
                if self.done.is_set():
                    break
                events = self.tutor.tick(self.now)
                if events:
                    await self._commit(events)

    async def stop(self, reason: str) -> None:
        async with self.lock:
            if not self.done.is_set():
                await self._close(Status.ABORTED, reason)

    async def _close(self, status: Status, reason: str) -> None:
        summary = self.tutor.summary()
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
class TutorDesk:
    """Every live tutoring session of this server."""

    engine: Engine
    settings: NonogramSettings = field(default_factory=NonogramSettings)
    dialogues: Dialogues = field(default_factory=Dialogues)
    live: dict[int, TutorRunner] = field(default_factory=dict)

    async def start(self, *, participant_id: int, condition: TutorCondition) -> TutorRunner:
        busy = {r.participant_id for r in self.engine.live.values()}
        busy |= {r.participant_id for r in self.live.values()}
        busy |= set(self.companions_busy())
        if participant_id in busy:
            raise TutorError("already_running", f"participant {participant_id} is in a session now")
        settings = tutor_settings(self.settings)
        async with self.engine.sessionmaker() as db, db.begin():
            participant = await db.get(Participant, participant_id)
            if participant is None:
                raise TutorError("unknown_participant", f"no participant {participant_id}")
            session = Session(
                participant_id=participant_id,
                scenario=Scenario.NONOGRAM.value,
                condition=condition.value,
                status=Status.RUNNING.value,
                started_at=self.engine.clock.wall(),
            )
            db.add(session)
            await db.flush()
            seed = self.engine.settings.seed * 1_000_003 + session.id
            learner = await _exp3_for(
                db, participant_id=participant_id, settings=settings, seed=seed
            )
        tutor = Tutor(condition=condition, settings=settings, seed=seed, learner=learner)
        runner = TutorRunner(self, session=session, participant=participant, tutor=tutor)
        self.live[session.id] = runner
        await runner.begin()
        runner.task = asyncio.create_task(runner.run_loop(), name=f"tutor-{session.id}")
        self.engine.clock.watch(runner.task)
        return runner

    companions_busy: Callable[[], set[int]] = set  # participants in a companion session

    def get(self, session_id: int) -> TutorRunner:
        runner = self.live.get(session_id)
        if runner is None:
            raise TutorError("not_found", f"no live nonogram session {session_id}")
        return runner

    async def stop_all(self, *, reason: str) -> None:
        for runner in list(self.live.values()):
            await runner.stop(reason)
            if runner.task is not None:
                runner.task.cancel()


async def _exp3_for(
    db: AsyncSession, *, participant_id: int, settings: TutorSettings, seed: int
) -> Exp3:
    """The participant's Exp3, rebuilt from the rewards it learned from in earlier sessions."""
    learner = Exp3(k=len(support.CATEGORIES), gamma=settings.gamma, seed=seed)
    rows = await db.execute(
        select(SessionEvent.payload)
        .join(Session, Session.id == SessionEvent.session_id)
        .where(
            Session.participant_id == participant_id,
            Session.scenario == Scenario.NONOGRAM.value,
            SessionEvent.type == "support_rewarded",
        )
        .order_by(SessionEvent.session_id, SessionEvent.seq)
    )
    for (payload,) in rows:
        if payload.get("learned"):
            learner.update(int(payload["arm"]), float(payload["reward"]), p=payload["probability"])
    return learner
