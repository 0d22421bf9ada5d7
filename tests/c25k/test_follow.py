"""Issue 18: a process's learner takes in the training instances other processes commit, so
every replica decides from what all of them have been taught, in storage's order."""

from __future__ import annotations

import pytest

from app.db import create_engine, create_sessionmaker
from app.kit.clock import RealClock
from app.learning import service as learning
from app.learning.dual import DualLearner
from app.learning.rewards import Validation
from app.realtime.hub import Hub
from app.robot.mock import MockRobot
from app.scenarios.c25k.actions import C25K_ACTIONS
from app.scenarios.c25k.live import build_engine
from app.scenarios.c25k.state import C25K_SCHEMA
from app.sessions import relearn

STATE = tuple([0.5] * 20)


@pytest.mark.parametrize("backend", ["sqlite", "postgres"], indirect=True)
async def test_instances_another_process_stored_reach_this_learner(database_url: str) -> None:
    database = create_engine(database_url)
    sessionmaker = create_sessionmaker(database)
    try:
        # Algorithm 3's learner, whose numbers the comments below work out.
        here = await build_engine(
            sessionmaker,
            hub=Hub(),
            clock=RealClock(),
            robot_for=lambda _: MockRobot(),
            classifier="knn",
        )
        assert here.learner.decide(STATE).action is None  # nothing taught yet
        assert await relearn.follow_once(here) is False
        # Another process's session: an expert-initiated {time, positive}, stored.
        elsewhere = DualLearner(C25K_ACTIONS, C25K_SCHEMA, classifier="knn")
        examples = elsewhere.learn(
            action_type="time",
            style="positive",
            state=STATE,
            validation=Validation.EXPERT_INITIATED,
        )
        async with sessionmaker() as db, db.begin():
            await learning.store_examples(
                db, examples=examples, feature_schema_version=C25K_SCHEMA.version
            )
        assert await relearn.follow_once(here) is True
        # Δ = 1 at the very state, reward +1 > 0.8: it now suggests what the other was taught
        decided = here.learner.decide(STATE)
        assert (decided.action_type, decided.style) == ("time", "positive")
        assert here.learner.style.threshold == elsewhere.style.threshold
        assert await relearn.follow_once(here) is False  # once, not at every tick
    finally:
        await database.dispose()
