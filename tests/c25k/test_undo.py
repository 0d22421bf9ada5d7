"""Undo of the last decision: the learner forgets it, the log keeps both, storage agrees."""

from __future__ import annotations

import pytest
from sqlalchemy import func, select

from app.auth.models import Role
from app.learning import service as learning
from app.learning.models import TrainingInstance
from tests.sessions.live import CommandFailed, running_server
from tests.sessions.test_session_protocol import make_participant


async def test_undo_forgets_the_last_decision_and_only_within_the_window(database_url: str):
    # No learner suggestion for a minute after an action, so nothing newer trains while the
    # undo window runs out (before issue 22's fix, a dead loop was why nothing did). Pinned to
    # `knn` (Algorithm 3 offers an exemplar straight back: the first suggestion is awaited).
    async with running_server(
        database_url, session={"min_interval_s": 60.0, "classifier": "knn"}
    ) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        async with server.client(token=token) as tablet:
            sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
            await tablet.call("session.subscribe", session_id=sid)
            await server.advance(8)  # the warm-up walk times out: passive, style learner +0
            learner = server.app.state.engine.learner
            await tablet.call(
                "action.initiate", session_id=sid, action_type="time", style="positive"
            )
            before = (len(learner.style), len(learner.action_type), learner.style.threshold)
            await tablet.call(
                "action.initiate", session_id=sid, action_type="social", style="positive"
            )
            assert (len(learner.style), len(learner.action_type)) == (before[0] + 1, before[1] + 1)

            undone = await tablet.call("decision.undo", session_id=sid)
            assert undone == {"outcome": "initiated", "instances": 2}
            learner = server.app.state.engine.learner
            assert (len(learner.style), len(learner.action_type), learner.style.threshold) == before
            event = await tablet.wait(lambda: tablet.of("decision_undone"))
            assert event[0]["rebuilt"] is False  # they were the newest: forgotten in place

            with pytest.raises(CommandFailed) as again:
                await tablet.call("decision.undo", session_id=sid)
            assert again.value.code == "nothing_to_undo"

            # The learner's first suggestion (not held back by the interval) times out and
            # trains; the next may come only a minute later.
            for _ in range(60):
                if any(d["origin"] == "learner" for d in tablet.of("decision")):
                    break
                await server.advance(0.5)
            await tablet.call(
                "action.initiate", session_id=sid, action_type="reward", style="positive"
            )
            await server.advance(16)
            with pytest.raises(CommandFailed) as late:
                await tablet.call("decision.undo", session_id=sid)
            assert late.value.code == "too_late"

        async with server.app.state.sessionmaker() as db:
            revoked = await db.scalar(
                select(func.count()).select_from(TrainingInstance).where(TrainingInstance.revoked)
            )
            rebuilt = await learning.rebuild(
                db, space=learner.space, schema=learner.schema, classifier=learner.classifier
            )
        assert revoked == 2  # kept in storage, marked undone
        live = server.app.state.engine.learner
        assert (len(rebuilt.style), len(rebuilt.action_type)) == (
            len(live.style),
            len(live.action_type),
        )
        assert rebuilt.style.threshold == live.style.threshold
        assert rebuilt.action_type.threshold == live.action_type.threshold
