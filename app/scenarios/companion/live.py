"""Live companion sessions: events logged, then shown on the kiosk and said by the robot.

As with the nonogram tutor, each command and each 2 Hz check runs under the session's lock and
commits before anyone is told. A participant's Q-values, the items they saw lately and every
user's execution times are rebuilt from the log when a session starts: nothing but the log holds
them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar

from sqlalchemy import select
from sqlalchemy.ext.asyncio import AsyncSession

from app.db import writing
from app.kit.errors import DomainError
from app.kit.state import Key
from app.learning.preferences import PreferenceQ
from app.participants.models import Participant
from app.scenarios.companion.catalogue import ACTIVITIES
from app.scenarios.companion.session import (
    Companion,
    CompanionError,
    CompanionSettings,
    Event,
    FeedbackCondition,
)
from app.sessions.desk import DeskRunner, ScenarioDesk
from app.sessions.kinds import Scenario
from app.sessions.models import Session, SessionEvent
from app.settings import CompanionSettings as CompanionConfig

SPOKEN = {"activity_announced", "activity_paused", "rating_requested"}


def companion_settings(s: CompanionConfig) -> CompanionSettings:
    return CompanionSettings(**s.model_dump())


class CompanionRunner(DeskRunner[Companion]):
    completed_reason = "the session time was reached"

    def __init__(
        self,
        desk: CompanionDesk,
        *,
        session: Session,
        participant: Participant,
        companion: Companion,
    ) -> None:
        super().__init__(desk, session=session, participant=participant, machine=companion)

    def speech(self, kind: str, payload: dict[str, Any]) -> dict[str, Any] | None:
        return {"text": payload["text"]} if kind in SPOKEN else None

    @property
    def companion(self) -> Companion:
        return self.machine

    def summary(self) -> dict[str, Any]:
        return self.companion.summary(self.now)

    async def act(self, step: Callable[[float], list[Event]]) -> dict[str, Any]:
        """Apply one of the companion's methods now, log what it gives, and answer the view."""
        await self.apply(step)
        return self.view()

    def view(self) -> dict[str, Any]:
        return {"session_id": self.id, "last_seq": self.log.seq, **self.companion.view(self.now)}


@dataclass
class CompanionDesk(ScenarioDesk[CompanionRunner]):
    """Every live companion session of this server."""

    scenario: ClassVar[Scenario] = Scenario.COMPANION
    refusal: ClassVar[type[DomainError]] = CompanionError
    settings: CompanionConfig = field(default_factory=CompanionConfig)
    history_s: dict[str, list[float]] | None = None  # execution times over all users

    async def start(self, *, participant_id: int, condition: FeedbackCondition) -> CompanionRunner:
        self.refuse_if_busy(participant_id)
        async with writing(self.engine.sessionmaker) as db:
            participant = await self.participant(db, participant_id)
            if self.history_s is None:
                self.history_s = await _execution_times(db)
            learner, recent = await _learned(
                db, participant_id=participant_id, alpha=self.settings.alpha
            )
            session = await self.open(db, participant_id=participant_id, condition=condition.value)
        companion = Companion(
            condition=condition,
            learner=learner,
            history_s=self.history_s,
            recent=recent,
            settings=companion_settings(self.settings),
            seed=self.engine.settings.seed * 1_000_003 + session.id,
        )
        return await self.run(
            CompanionRunner(self, session=session, participant=participant, companion=companion)
        )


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


COMPANIONS: Key[CompanionDesk] = Key("companions")  # the app's companion desk, set at start
