"""What the instructor and the kiosk can do to a live session: answer, initiate, PRE, mode,
undo, stop. Each is one of the run's own methods (coaching.py), applied under the session's lock
and committed before anyone hears of it."""

from __future__ import annotations

from app.moderation.moderator import Answer
from app.scenarios.c25k.runner import SessionRunner
from app.sessions import relearn


async def answer(
    runner: SessionRunner, pending_id: str, reply: Answer, *, style: str | None = None
) -> None:
    """Accept (optionally in another style), refuse or say "not now" to the pending item."""
    await runner.apply(lambda now: runner.coach.answer(now, pending_id, reply, style=style))


async def initiate(runner: SessionRunner, action_type: str, style: str) -> None:
    """An expert exemplar: the instructor's own choice of social-support action, run at once."""
    await runner.apply(lambda now: runner.coach.initiate(now, action_type, style))


def showing(runner: SessionRunner, viewer: str, *, visible: bool) -> None:
    """A tablet shows this session (or stopped): whether its suggestions can be seen. Nothing
    is logged: only a timeout it decides is (`unseen`)."""
    runner.coach.screens.show(viewer, visible=visible, now=runner.engine.clock.now())


async def answer_pre(runner: SessionRunner, reply: str) -> None:
    """The participant's PRE answer, from the kiosk: it reaches the state at the next tick."""
    await runner.apply(lambda now: runner.coach.answer_pre(reply))


async def switch_mode(runner: SessionRunner, mode: str) -> None:
    """Supervised to autonomous (ML-A) and back; a pending suggestion is withdrawn."""
    await runner.apply(lambda now: runner.coach.switch_mode(now, mode))


async def undo(runner: SessionRunner) -> dict[str, object]:
    """Take back the newest decision that trained the learner, within UNDO_WINDOW_S.

    The log keeps both the decision and its undoing; the learner forgets the examples in place
    when they are its newest, else it is rebuilt from the instances still standing, after the
    session's lock is let go and off the event loop (the 2 Hz loop never waits for it).
    """
    engine = runner.engine
    async with runner.holding():
        outcome, examples = runner.coach.take_back(engine.clock.now())
        revoked = await relearn.revoke_newest(engine, session_id=runner.id)
        in_place = engine.learner.forget(examples)
        engine.taught()
        await runner.commit(runner.coach.undone(outcome, instances=revoked, rebuilt=not in_place))
    if not in_place:
        await relearn.rebuild_learner(engine)
    return {"outcome": outcome, "instances": revoked}


async def stop(runner: SessionRunner, reason: str) -> None:
    """End the session early, with the reason recorded."""
    await runner.stop(reason)
