"""Issue 35: the engine keeps the learner's `needs_examples` until the learner may have changed,
since every session's state asks it at 2 Hz and the answer is the shared learner's."""

from __future__ import annotations

from typing import Any

from app.learning.dual import DualLearner
from app.learning.rewards import Validation
from app.scenarios.c25k.actions import C25K_ACTIONS
from app.scenarios.c25k.state import C25K_SCHEMA
from app.sessions.engine import Engine


class Counting(DualLearner):
    """The real learner, counting how often `needs_examples` is worked out."""

    asked = 0

    @property
    def needs_examples(self) -> bool:
        self.asked += 1
        return super().needs_examples


def engine(learner: DualLearner) -> Engine:
    nothing: Any = None  # the parts `needs_examples` never touches
    return Engine(nothing, nothing, nothing, nothing, learner, nothing, nothing)


STATE = tuple([0.5] * len(C25K_SCHEMA.names))


def test_worked_out_again_only_when_the_learner_may_have_changed() -> None:
    learner = Counting(C25K_ACTIONS, C25K_SCHEMA)
    shared = engine(learner)
    assert [shared.needs_examples() for _ in range(5)] == [True] * 5
    assert learner.asked == 1  # five states, one reduction
    shared.taught()  # a session says it taught (nothing changed here): worked out again
    assert shared.needs_examples() is True and learner.asked == 2
    # Two initiated actions alike are what the tree needs to act (issue 32). Taught without a
    # word to the engine, the instance count still tells it.
    for _ in range(2):
        learner.learn(
            action_type="reward",
            style="positive",
            state=STATE,
            validation=Validation.EXPERT_INITIATED,
        )
        shared.needs_examples()
    assert learner.asked == 4 and shared.needs_examples() is False and learner.asked == 4
    # A rebuild replaces the learner: the new one is asked
    fresh = Counting(C25K_ACTIONS, C25K_SCHEMA)
    shared.learner = fresh
    assert shared.needs_examples() is True and fresh.asked == 1 and learner.asked == 4
