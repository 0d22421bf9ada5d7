"""Training instances in SQL, and a learner rebuilt from them alone, on both databases."""

from __future__ import annotations

import random

import numpy as np
from fastapi import FastAPI

from app.learning import service as learning
from app.learning.dual import DualLearner
from app.learning.rewards import Validation
from app.scenarios.c25k.actions import C25K_ACTIONS
from app.scenarios.c25k.state import C25K_SCHEMA, FACIAL_FEATURES


async def test_a_learner_rebuilt_from_the_database_is_identical(app: FastAPI):
    live = DualLearner(C25K_ACTIONS, C25K_SCHEMA)
    rng = np.random.default_rng(11)
    pairs = [p for p in C25K_ACTIONS.pairings]
    answers = list(Validation)
    async with app.state.sessionmaker() as db, db.begin():
        for _ in range(150):
            state: list[float | None] = rng.random(20).tolist()
            if rng.random() < 0.2:
                state[8] = None  # heart rate not in yet: stored as null, not 0
            action_type, style = pairs[rng.integers(len(pairs))]
            validation = answers[rng.integers(len(answers))]
            if validation is Validation.NOT_NOW and C25K_ACTIONS.is_task(action_type):
                validation = Validation.ACCEPTED
            examples = live.learn(
                action_type=action_type, style=style, state=state, validation=validation
            )
            await learning.store_examples(
                db, examples=examples, feature_schema_version=C25K_SCHEMA.version
            )

    async with app.state.sessionmaker() as db:
        rebuilt = await learning.rebuild(db, space=C25K_ACTIONS, schema=C25K_SCHEMA)
        stored = await learning.load_instances(db, feature_schema_version=1)
        trimmed = await learning.rebuild(
            db, space=C25K_ACTIONS, schema=C25K_SCHEMA.without(FACIAL_FEATURES)
        )

    assert len(stored) == len(live.style) + len(live.action_type)
    assert any(instance.state[8] is None for instance in stored)
    assert rebuilt.style.threshold == live.style.threshold
    assert rebuilt.action_type.threshold == live.action_type.threshold
    for query in rng.random((30, 20)).tolist():
        a = live.decide(query, rng=random.Random(1))
        b = rebuilt.decide(query, rng=random.Random(1))
        assert (a.style, a.action_type, a.action, a.reason) == (
            b.style,
            b.action_type,
            b.action,
            b.reason,
        )
    assert trimmed.style.n_features == 18
    assert len(trimmed.style) == len(live.style)
