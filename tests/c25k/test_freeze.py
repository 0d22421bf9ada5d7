"""Issue 22: a live session froze for good after an undo, and nobody was told.

The cause: undoing the only example of a label (the first `social` action the instructor ever
chose, say) left that label's instance block empty; the next decision of the engine-wide
learner took the maximum of an empty array, so the 2 Hz loop of *every* live session raised and
its task ended silently. Commands still ran (they take the lock the dead loop had let go).
"""

from __future__ import annotations

import numpy as np
from sqlalchemy import func, select

from app.auth.models import Role
from app.learning import service as learning
from app.learning.dual import DualLearner
from app.learning.knn import AdaptedKNN
from app.learning.models import TrainingInstance
from app.learning.rewards import Validation
from app.scenarios.c25k.actions import C25K_ACTIONS
from app.scenarios.c25k.state import C25K_SCHEMA
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant


def ticks(tablet, session_id: int) -> int:
    return sum(1 for e in tablet.of("state") if e["session_id"] == session_id)


class TestTakingBackALabelsOnlyInstance:
    def test_the_label_is_gone_and_decisions_still_work(self):
        knn = AdaptedKNN(2)
        knn.add([0.5, 0.5], "wait", 1.0)
        knn.add([0.2, 0.2], "social", 1.0)
        assert knn.forget_last("social")
        assert knn.labels == ["wait"]
        # Δ = 1 − ((0.5−0.5)² + (0.5−0.5)²)/2 = 1 for wait; social has no instance left.
        assert knn.expected_rewards([0.5, 0.5]) == {"wait": 1.0}
        assert knn.explain([0.5, 0.5]).suggestion is None

    def test_an_emptied_learner_decides_like_a_new_one(self):
        knn = AdaptedKNN(2)
        knn.add([0.2, 0.2], "social", 1.0)
        assert knn.forget_last("social")
        assert (knn.labels, len(knn), knn.threshold) == ([], 0, 0.8)
        assert knn.explain([0.1, 0.9]).best is None


class TestUndoOnASharedLearner:
    def test_undo_takes_back_its_own_examples_never_a_newer_one_of_the_same_label(self):
        learner = DualLearner(C25K_ACTIONS, C25K_SCHEMA)
        state_a = tuple(np.full(20, 0.2))
        state_b = tuple(np.full(20, 0.7))
        mine = learner.learn(
            action_type="social",
            style="positive",
            state=state_a,
            validation=Validation.EXPERT_INITIATED,
        )
        learner.learn(
            action_type="social",
            style="positive",
            state=state_b,
            validation=Validation.EXPERT_INITIATED,
        )
        # Session A's examples are no longer the newest: taking back "the newest social" would
        # forget session B's instead, so it must refuse and leave the learner as it was.
        assert not learner.forget(mine)
        assert (len(learner.style), len(learner.action_type)) == (2, 2)


async def test_undoing_a_labels_only_example_keeps_every_session_ticking(database_url: str):
    async with running_server(database_url) as server:
        token = await server.token(Role.INSTRUCTOR)
        alex = await make_participant(server, token)
        chris = await make_participant(server, token, code="T02", display_name="Chris")
        async with server.client(token=token) as tablet:
            a = (await tablet.call("session.start", participant_id=alex))["session_id"]
            await tablet.call("session.subscribe", session_id=a)
            await server.advance(3)
            await tablet.call(
                "action.initiate", session_id=a, action_type="social", style="positive"
            )
            undone = await tablet.call("decision.undo", session_id=a)
            assert undone == {"outcome": "initiated", "instances": 2}
            before = ticks(tablet, a)
            await server.advance(5)
            await tablet.wait(lambda: ticks(tablet, a) >= before + 10)

            c = (await tablet.call("session.start", participant_id=chris))["session_id"]
            await tablet.call("session.subscribe", session_id=c)
            await server.advance(5)
            await tablet.wait(lambda: ticks(tablet, c) >= 10)
            assert any(e["session_id"] == c for e in tablet.of("segment_started"))
            for runner in server.app.state.engine.live.values():
                assert runner.task is not None and not runner.task.done()


async def test_an_undo_that_needs_a_rebuild_leaves_the_learner_equal_to_storage(
    database_url: str,
):
    async with running_server(database_url) as server:
        token = await server.token(Role.INSTRUCTOR)
        alex = await make_participant(server, token)
        chris = await make_participant(server, token, code="T02", display_name="Chris")
        async with server.client(token=token) as tablet:
            a = (await tablet.call("session.start", participant_id=alex))["session_id"]
            c = (await tablet.call("session.start", participant_id=chris))["session_id"]
            for sid in (a, c):
                await tablet.call("session.subscribe", session_id=sid)
            await server.advance(3)
            for sid in (a, c):
                await tablet.call(
                    "action.initiate", session_id=sid, action_type="social", style="positive"
                )
            await tablet.call("decision.undo", session_id=a)  # not the newest: a rebuild
            event = await tablet.wait(lambda: tablet.of("decision_undone"))
            assert event[0]["rebuilt"] is True
            await server.advance(5)
            assert ticks(tablet, a) > 0 and ticks(tablet, c) > 0

        live = server.app.state.engine.learner
        async with server.app.state.sessionmaker() as db:
            rebuilt = await learning.rebuild(
                db, space=live.space, schema=live.schema, classifier=live.classifier
            )
            revoked = await db.scalar(
                select(func.count()).select_from(TrainingInstance).where(TrainingInstance.revoked)
            )
        assert revoked == 2
        assert (len(live.style), len(live.action_type)) == (
            len(rebuilt.style),
            len(rebuilt.action_type),
        )
        assert live.style.threshold == rebuilt.style.threshold
        assert live.action_type.labels == rebuilt.action_type.labels
