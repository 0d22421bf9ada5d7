"""Replay: another learner configuration over the logged decisions of a study, in their order.

Every decision that trained the live learner is fed again: first the replayed learner is asked
what it would suggest in that decision's stored state, then it learns the expert's answer there
(Algorithm 1, as the live learner did). The report says how often each learner would have
suggested exactly what the expert chose itself (an action it initiated or accepted):

- the live learner agreed where the expert accepted its suggestion, and not where the expert
  initiated something (the live learner had not suggested it);
- the replayed learner agreed where, asked in that state before learning it, it suggests the
  expert's {action type, style}.

The two are close but not the same protocol: the live learner was asked when it suggested,
before decisions that were learned while its suggestion waited; the replay asks at each
decision in storage order (predict, then learn).

Quiet ticks a learner that learns *when* stored (label `quiet`) are fed again in their place in
storage order, to the learners that learn from them.

It also says how often the replayed learner keeps quiet where the expert said "not now", and how
often it would have suggested an action the expert refused. Run and walk decisions train the
style learner but are left out of the agreement: their timing is the programme's.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from sqlalchemy import select
from sqlalchemy.ext.asyncio import AsyncSession

from app.learning.dual import DualLearner
from app.learning.models import TrainingInstance
from app.learning.rewards import QUIET, Validation
from app.participants.models import Participant
from app.scenarios.c25k.actions import C25K_ACTIONS
from app.scenarios.c25k.state import C25K_SCHEMA
from app.sessions.kinds import Scenario
from app.sessions.models import Session, SessionEvent

OWN = {Validation.EXPERT_INITIATED.value, Validation.ACCEPTED.value}


@dataclass(frozen=True)
class Logged:
    action_type: str
    style: str
    validation: str
    state: Sequence[float | None]


async def logged_decisions(db: AsyncSession, *, participant: str | None = None) -> list[Logged]:
    """The decisions that trained the live learner, in the order their instances were stored."""
    query = (
        select(SessionEvent.id, SessionEvent.payload)
        .join(Session, Session.id == SessionEvent.session_id)
        .where(SessionEvent.type == "decision", Session.scenario == Scenario.C25K.value)
    )
    if participant is not None:
        query = query.join(Participant, Participant.id == Session.participant_id).where(
            Participant.code == participant
        )
    decisions = {
        event_id: payload
        for event_id, payload in await db.execute(query)
        if payload.get("trained") and payload.get("validation")
    }
    first: dict[int, tuple[int, Sequence[float | None]]] = {}
    quiet: list[tuple[int, Sequence[float | None]]] = []
    rows = await db.execute(
        select(
            TrainingInstance.event_id,
            TrainingInstance.id,
            TrainingInstance.state,
            TrainingInstance.label,
            TrainingInstance.session_id,
        )
        .where(
            TrainingInstance.feature_schema_version == C25K_SCHEMA.version,
            TrainingInstance.revoked.is_(False),
        )
        .order_by(TrainingInstance.id)
    )
    chosen = select(Session.id).where(Session.scenario == Scenario.C25K.value)
    if participant is not None:
        chosen = chosen.join(Participant, Participant.id == Session.participant_id).where(
            Participant.code == participant
        )
    sessions = {int(sid) for sid in await db.scalars(chosen)}
    for event_id, instance_id, state, label, session_id in rows:
        if label == QUIET and session_id in sessions:
            quiet.append((instance_id, state))
        elif event_id is not None and event_id in decisions:
            first.setdefault(event_id, (instance_id, state))
    ordered = sorted(
        [
            (
                instance_id,
                Logged(
                    decisions[event_id]["action_type"],
                    decisions[event_id]["style"],
                    decisions[event_id]["validation"],
                    state,
                ),
            )
            for event_id, (instance_id, state) in first.items()
        ]
        + [(instance_id, Logged(QUIET, "", QUIET, state)) for instance_id, state in quiet],
        key=lambda item: item[0],
    )
    return [logged for _, logged in ordered]


def replay(
    decisions: Sequence[Logged],
    *,
    classifier: str = "knn",
    without: Sequence[str] = (),
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    schema = C25K_SCHEMA.without(without)
    learner = DualLearner(C25K_ACTIONS, schema, classifier=classifier, seed=seed)
    own = live_agreed = replay_agreed = 0
    not_now = quiet = refused = repeated_refusal = 0
    for n, d in enumerate(decisions):
        if progress is not None and n % 100 == 0:
            progress(n, len(decisions))
        if d.validation == QUIET:
            learner.learn_quiet(d.state)
            continue
        if not C25K_ACTIONS.is_task(d.action_type):
            decision = learner.decide(d.state)
            suggested = (
                None
                if decision.action is None
                else (decision.action.action_type, decision.action.style)
            )
            if d.validation in OWN:
                own += 1
                live_agreed += d.validation == Validation.ACCEPTED.value
                replay_agreed += suggested == (d.action_type, d.style)
            elif d.validation == Validation.NOT_NOW.value:
                not_now += 1
                quiet += suggested is None
            elif d.validation == Validation.REFUSED.value:
                refused += 1
                repeated_refusal += suggested == (d.action_type, d.style)
        learner.learn(
            action_type=d.action_type,
            style=d.style,
            state=d.state,
            validation=Validation(d.validation),
        )
    if progress is not None:
        progress(len(decisions), len(decisions))

    def share(part: int, whole: int) -> float | None:
        return round(part / whole, 4) if whole else None

    return {
        "learner": classifier,
        "features_removed": sorted(without),
        "features_used": list(schema.active),
        "decisions": len(decisions),
        "expert_choices": own,
        "live_agreement": share(live_agreed, own),
        "replay_agreement": share(replay_agreed, own),
        "replay_quiet_when_not_now": share(quiet, not_now),
        "replay_repeats_refused": share(repeated_refusal, refused),
        "not_now": not_now,
        "refused": refused,
        "thresholds": {
            "style": learner.style.threshold,
            "action_type": learner.action_type.threshold,
        },
        "instances": {"style": len(learner.style), "action_type": len(learner.action_type)},
    }
