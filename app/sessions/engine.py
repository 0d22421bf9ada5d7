"""What every live session shares: database, hub, clock, learner, robots, settings."""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

from sqlalchemy.ext.asyncio import AsyncEngine, AsyncSession, async_sessionmaker

from app.behaviour.manager import BehaviourManager
from app.kit.clock import Clock
from app.learning.dual import DualLearner
from app.learning.registry import DEFAULT as DEFAULT_CLASSIFIER
from app.programme.plan import PlannedRun
from app.realtime.hub import Hub
from app.robot.base import Robot
from app.sensors.simulated import SensorSource


class LiveSession(Protocol):
    """What the shared parts (leases, relearn, the watchdog, the busy check) need of a live
    session, whichever scenario runs it."""

    id: int
    participant_id: int
    last_tick_at: float


@dataclass(frozen=True)
class EngineSettings:
    tick_s: float = 0.5  # 2 Hz: the paper's state analyser rate
    min_interval_s: float = 10.0  # the paper's safety limit between suggestions (later 30 s)
    timeout_s: float = 6.0  # an unanswered suggestion is passively accepted after this
    lead_s: float = 15.0  # a run or walk is announced this long before it starts
    heuristic_interval_s: float = 30.0
    # Off here, as in the paper's moderator; live sessions turn them on (SessionSettings).
    check_in_rest_s: float = 0.0  # no learner check-in this soon after one ran
    timeout_backoff: bool = False  # timed-out suggestions in a row lengthen the gap
    # Live: a learner suggestion no tablet showed does not run by timeout (issue 33); the
    # paper's simulated instructor always sees.
    unseen_never_runs: bool = False
    learn_when_autonomous: bool = False  # ML-A freezes the learner, as in the paper
    robot_timeout_s: float = 3.0
    simulated_sensors: bool = True
    seed: int = 0
    # Ticks a state-only batch may wait when nobody watches (1: commit every tick, as live).
    flush_every: int = 1


@dataclass
class Engine:
    database: AsyncEngine
    sessionmaker: async_sessionmaker[AsyncSession]
    hub: Hub
    clock: Clock
    learner: DualLearner
    behaviour: BehaviourManager
    robot_for: Callable[[int], Robot]
    settings: EngineSettings = field(default_factory=EngineSettings)
    include_cooldown: bool = True
    programme_duration_s: float = 0.0  # the whole programme, for Table III's programme progress
    # The programme's runs by id, each with the segments a session goes through (cool-down as
    # set), read once with the learner: the programme is seed data, and a session's start read
    # it again in three statements (issue 35). A run not here is read from the database.
    programme: dict[int, PlannedRun] = field(default_factory=dict)
    live: dict[int, LiveSession] = field(default_factory=dict)  # the coach's sessions
    # Headless runs: a simulated person per participant id, in place of the simulated sensors.
    sensors_for: Callable[[int], SensorSource] | None = None
    # Several server processes: this process's id, under which it holds session leases.
    owner: str | None = None
    classifier: str = DEFAULT_CLASSIFIER
    # Rebuilds of the shared learner (app/sessions/relearn.py): one at a time, asks coalesced.
    rebuilding: asyncio.Lock = field(default_factory=asyncio.Lock)
    rebuilds_asked: int = 0
    rebuilds_served: int = 0
    instances_seen: int = 0  # the newest training instance this learner is known to include
    draining: bool = False  # shutting down: no new sessions, the live ones are handed over
    takeovers: int = 0  # sessions this process took over from a dead one (the metrics)
    # Changes the sessions made to the learner (`taught`): `needs_examples` is asked by every
    # session's state at 2 Hz and reduces over the tree's leaves; it changes only with these.
    changes: int = 0
    _needs: tuple[DualLearner, object, tuple[int, int], bool] | None = field(
        default=None, repr=False
    )

    def taught(self) -> None:
        """The learner was taught or made to forget (its answers may change)."""
        self.changes += 1

    def needs_examples(self) -> bool:
        """The learner's `needs_examples`, worked out again only when it may have changed: a
        session taught it or made it forget, a rebuild replaced it, or it holds another number
        of instances (issue 35: the same reduction for every session's state, 200 a second at
        100 sessions, was 5% of the loop)."""
        learner, held = self.learner, self._needs
        counts = (self.changes, len(learner.action_type))
        if (
            held is None
            or held[0] is not learner
            or held[1] is not learner.action_type
            or held[2] != counts
        ):
            held = self._needs = (learner, learner.action_type, counts, learner.needs_examples)
        return held[3]
