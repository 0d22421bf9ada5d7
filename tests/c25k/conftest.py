"""The coach's run as a pure state machine, for the tests that drive it by hand: no loop,
database or robot, only the time given and the batch returned."""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import UTC, datetime, timedelta

from app.behaviour.dialogues import Dialogues
from app.behaviour.manager import BehaviourManager
from app.learning.dual import DualLearner
from app.programme.plan import Segment
from app.scenarios.c25k.actions import C25K_ACTIONS
from app.scenarios.c25k.coaching import Coaching
from app.scenarios.c25k.records import Batch
from app.scenarios.c25k.state import C25K_SCHEMA, UserRecord
from app.sensors.simulated import SimulatedSensors
from app.sessions.engine import EngineSettings
from app.sessions.kinds import Condition

START = 100.0  # the machine's clock is whatever it is given: not zero, to show it is used
WALL = datetime(2026, 12, 15, 9, 0, tzinfo=UTC)
RECORD = UserRecord(
    resting_heart_rate=70.0,
    average_speed_kmh=None,
    best_speed_kmh=None,
    elaboration_self=0.5,
    elaboration_expert=0.5,
    activity_level=0.5,
    extroversion=0.5,
    agreeableness=0.5,
    conscientiousness=0.5,
    emotional_stability=0.5,
    openness=0.5,
)
# A warm-up, a run and a walk of a minute each.
SEGMENTS = (Segment("warmup", 60), Segment("run", 60), Segment("walk", 60))


@dataclass
class Shared:
    """What the engine shares, without the engine: the machine needs no more."""

    learner: DualLearner = field(default_factory=lambda: DualLearner(C25K_ACTIONS, C25K_SCHEMA))
    behaviour: BehaviourManager = field(
        default_factory=lambda: BehaviourManager(C25K_ACTIONS, Dialogues())
    )
    settings: EngineSettings = field(default_factory=EngineSettings)
    programme_duration_s: float = 3600.0

    def taught(self) -> None:
        pass

    def needs_examples(self) -> bool:
        return self.learner.needs_examples


def coaching(
    condition: Condition = Condition.SUPERVISED,
    *,
    shared: Shared | None = None,
    segments: tuple[Segment, ...] = SEGMENTS,
) -> Coaching:
    """Jo's first run of week 1, session 7, started at `START`, seed 1."""
    return Coaching(
        Shared() if shared is None else shared,
        session_id=7,
        condition=condition,
        participant_id=3,
        name="Jo",
        record=RECORD,
        programme_before_s=0.0,
        week=1,
        run=1,
        segments=list(segments),
        heard={},
        sensors=SimulatedSensors(resting_heart_rate=70.0, seed=1),
        seed=1,
        started_at=START,
    )


def tick(run: Coaching, at: float) -> Batch:
    return run.tick(at, WALL + timedelta(seconds=at - START))


def kinds(batch: Batch) -> list[str]:
    return [kind for kind, _, _ in batch.events]
