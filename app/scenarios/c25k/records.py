"""The small records a live session keeps: its counts, a batch of events, the user record."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from app.learning.rewards import TrainingExample
from app.scenarios.c25k.state import UserRecord

if TYPE_CHECKING:
    from app.participants.models import Participant


@dataclass
class Stats:
    suggestions: int = 0
    outcomes: dict[str, int] = field(default_factory=dict)
    executed: int = 0
    robot_errors: int = 0
    instances: int = 0


@dataclass
class Batch:
    """Events to log together, and the robot commands to send once they are committed."""

    events: list[tuple[str, dict[str, Any], Sequence[TrainingExample]]] = field(
        default_factory=list
    )
    commands: list[tuple[str, str]] = field(default_factory=list)

    def add(
        self, kind: str, payload: dict[str, Any], examples: Sequence[TrainingExample] = ()
    ) -> None:
        self.events.append((kind, payload, examples))


def user_record(p: Participant) -> UserRecord:
    return UserRecord(
        resting_heart_rate=p.resting_heart_rate,
        average_speed_kmh=p.average_speed_kmh,
        best_speed_kmh=p.best_speed_kmh,
        elaboration_self=p.elaboration_self,
        elaboration_expert=p.elaboration_expert,
        activity_level=p.activity_level,
        extroversion=p.extroversion,
        agreeableness=p.agreeableness,
        conscientiousness=p.conscientiousness,
        emotional_stability=p.emotional_stability,
        openness=p.openness,
    )


@dataclass
class RunningSpeed:
    """Speed on this session's runs, one sample a tick: kept as sums, not a growing list."""

    count: int = 0
    total: float = 0.0
    top: float = 0.0

    def add(self, kmh: float) -> None:
        self.count += 1
        self.total += kmh
        self.top = max(self.top, kmh)

    @property
    def mean(self) -> float:
        return self.total / self.count
