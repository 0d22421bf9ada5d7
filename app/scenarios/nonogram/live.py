"""Live tutoring sessions: the tutor's events logged, then shown on the kiosk and said by the robot.

A session's tutor runs under a lock: a move, an undo and the 2 Hz check each take it, change the
tutor, commit what happened, and only then tell anyone (docs/architecture.md: the log is the
source of truth). The policy carries over between a participant's sessions: it is rebuilt from their
logged rewards, in order, so nothing but the log holds its state; a Thompson tutor's prior is
estimated afresh from everyone else's logged rewards under that policy (empirical Bayes).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

from sqlalchemy import select
from sqlalchemy.ext.asyncio import AsyncSession

from app.behaviour.dialogues import Dialogues
from app.db import writing
from app.kit.errors import DomainError
from app.kit.state import Key
from app.learning.exp3 import Exp3
from app.learning.thompson import Thompson, population_prior
from app.participants.models import Participant
from app.scenarios.nonogram import support
from app.scenarios.nonogram.policies import Policy, make_learner
from app.scenarios.nonogram.tutor import Event, Tutor, TutorCondition, TutorError, TutorSettings
from app.scenarios.nonogram.user_model import Rules
from app.sessions.desk import DeskRunner, ScenarioDesk
from app.sessions.kinds import Scenario
from app.sessions.models import Session, SessionEvent
from app.settings import NonogramSettings

SPEECH = "support"  # dialogues/<category>.support.txt


def tutor_settings(s: NonogramSettings) -> TutorSettings:
    return TutorSettings(
        pre_level=s.pre_level,
        interaction=tuple(s.interaction),
        post_level=s.post_level,
        policy=Policy(s.policy),
        gamma=s.gamma,
        horizon=s.horizon,
        rules=Rules(move_s=s.move_s, set_n=s.set_n, set_s=s.set_s, calm_s=s.calm_s),
    )


class TutorRunner(DeskRunner[Tutor]):
    completed_reason = "the protocol finished"

    def __init__(
        self, desk: TutorDesk, *, session: Session, participant: Participant, tutor: Tutor
    ) -> None:
        super().__init__(desk, session=session, participant=participant, machine=tutor)
        self.desk = desk
        self.heard: dict[str, int] = {}

    def speech(self, kind: str, payload: dict[str, Any]) -> dict[str, Any] | None:
        if kind != "support_given":
            return None
        category = payload["category"]
        said = self.desk.dialogues.next(
            category, SPEECH, last_index=self.heard.get(category), **payload["values"]
        )
        self.heard[category] = said.index
        return {"text": said.text, "category": category}

    @property
    def tutor(self) -> Tutor:
        return self.machine

    def summary(self) -> dict[str, Any]:
        return self.tutor.summary()

    async def move(self, *, row: int, column: int, mark: str) -> dict[str, Any]:
        return self._result(
            await self.apply(lambda now: self.tutor.move(now, row=row, column=column, mark=mark))
        )

    async def undo(self) -> dict[str, Any]:
        return self._result(await self.apply(self.tutor.undo))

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


@dataclass
class TutorDesk(ScenarioDesk[TutorRunner]):
    """Every live tutoring session of this server."""

    scenario: ClassVar[Scenario] = Scenario.NONOGRAM
    refusal: ClassVar[type[DomainError]] = TutorError
    settings: NonogramSettings = field(default_factory=NonogramSettings)
    dialogues: Dialogues = field(default_factory=Dialogues)

    async def start(self, *, participant_id: int, condition: TutorCondition) -> TutorRunner:
        self.refuse_if_busy(participant_id)
        settings = tutor_settings(self.settings)
        async with writing(self.engine.sessionmaker) as db:
            participant = await self.participant(db, participant_id)
            session = await self.open(db, participant_id=participant_id, condition=condition.value)
            seed = self.engine.settings.seed * 1_000_003 + session.id
            learner = await _learner_for(
                db, participant_id=participant_id, settings=settings, seed=seed
            )
        tutor = Tutor(condition=condition, settings=settings, seed=seed, learner=learner)
        return await self.run(
            TutorRunner(self, session=session, participant=participant, tutor=tutor)
        )


async def _learner_for(
    db: AsyncSession, *, participant_id: int, settings: TutorSettings, seed: int
) -> Exp3 | Thompson:
    """The participant's policy, rebuilt from the rewards it learned from in earlier sessions
    (and, for Thompson, its prior from the people who came before)."""
    rows = await db.execute(
        select(Session.participant_id, SessionEvent.payload)
        .join(Session, Session.id == SessionEvent.session_id)
        .where(Session.scenario == Scenario.NONOGRAM.value, SessionEvent.type == "support_rewarded")
        .order_by(SessionEvent.session_id, SessionEvent.seq)
    )
    own: list[dict[str, Any]] = []
    others: dict[int, list[tuple[int, float]]] = {}
    for person, payload in rows:
        # Events logged before issue 25 name no policy: they were Exp3's.
        if not payload.get("learned") or payload.get("policy", "exp3") != settings.policy.value:
            continue
        if person == participant_id:
            own.append(payload)
        else:
            others.setdefault(person, []).append((int(payload["arm"]), float(payload["reward"])))
    k = len(support.CATEGORIES)
    learner = make_learner(
        settings.policy,
        k=k,
        gamma=settings.gamma,
        seed=seed,
        prior=population_prior(k, others.values()),
    )
    for payload in own:
        learner.update(int(payload["arm"]), float(payload["reward"]), p=payload["probability"])
    return learner


TUTORS: Key[TutorDesk] = Key("tutors")  # the app's tutor desk, set when it starts
