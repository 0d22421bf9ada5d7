"""What the instructor and the kiosk can do to a live session: answer, initiate, PRE, mode, stop."""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from app.learning.actions import UnknownAction
from app.moderation.moderator import Answer, Candidate, ModerationError, Origin, Resolution
from app.scenarios.c25k.records import Batch
from app.scenarios.c25k.runner import PRE_ANSWERS, SessionRunner
from app.sessions import relearn
from app.sessions.models import Status

UNDO_WINDOW_S = 15.0  # long enough to notice a mis-tap, short enough to mean "that one"


@asynccontextmanager
async def _holding(runner: SessionRunner) -> AsyncIterator[None]:
    """The session's lock, for a command that changes it: refused once the session has ended
    (a command that waited for the lock while the session closed logs nothing after its end)."""
    async with runner.lock:
        if runner.done.is_set():
            raise ModerationError("ended", f"session {runner.id} has ended")
        yield


def _supervised(runner: SessionRunner) -> None:
    if runner.mode != "supervised":
        raise ModerationError(
            "not_supervised", f"session {runner.id} runs {runner.mode}: there is nothing to answer"
        )


async def answer(
    runner: SessionRunner, pending_id: str, reply: Answer, *, style: str | None = None
) -> None:
    """Accept (optionally in another style), refuse or say "not now" to the pending item."""
    async with _holding(runner):
        _supervised(runner)
        if style is not None:
            runner.engine.learner.space.check_style(style)
        resolution = runner.moderator.answer(
            pending_id, reply, runner.engine.clock.now(), style=style
        )
        batch = Batch()
        runner.resolve(resolution, batch)
        await runner.commit(batch)


async def initiate(runner: SessionRunner, action_type: str, style: str) -> None:
    """An expert exemplar: the instructor's own choice of social-support action, run at once."""
    async with _holding(runner):
        _supervised(runner)
        space = runner.engine.learner.space
        if space.is_task(action_type):
            raise ModerationError("task_keeps_time", "runs and walks come from the programme")
        action = space.resolve(action_type, style, runner.rng)
        if action is None:
            raise UnknownAction(f"there is no {{{action_type}, {style}}} pairing")
        if not runner.state:
            # Found by the role tests: nothing to learn from before the first 2 Hz tick.
            raise ModerationError("starting", "the session is starting: try again in a moment")
        candidate = Candidate(
            action_type, style, action.name, Origin.INSTRUCTOR, runner.state, "instructor"
        )
        batch = Batch()
        runner.resolve(runner.moderator.initiate(candidate, runner.engine.clock.now()), batch)
        await runner.commit(batch)


async def answer_pre(runner: SessionRunner, reply: str) -> None:
    """The participant's PRE answer, from the kiosk: it reaches the state at the next tick."""
    if reply not in PRE_ANSWERS:
        raise ModerationError("bad_answer", f"a PRE answer is one of {', '.join(PRE_ANSWERS)}")
    async with _holding(runner):
        runner.pre = reply
        batch = Batch()
        batch.add("pre_answered", {"answer": reply})
        await runner.commit(batch)


async def switch_mode(runner: SessionRunner, mode: str) -> None:
    """Supervised to autonomous (ML-A) and back; a pending suggestion is withdrawn."""
    if runner.mode == "heuristic":
        raise ModerationError("heuristic", "a heuristic session has no learner to switch")
    if mode not in ("supervised", "autonomous"):
        raise ModerationError("bad_mode", "mode is supervised or autonomous")
    async with _holding(runner):
        batch = Batch()
        pending = runner.moderator.pending
        if (
            mode == "autonomous"
            and pending is not None
            and pending.candidate.origin is Origin.LEARNER
        ):
            runner.moderator.pending = None
            runner.resolve(
                Resolution(pending.candidate, None, False, pending.id, "withdrawn"), batch
            )
        runner.moderator.autonomous = mode == "autonomous"
        batch.add("mode_changed", {"mode": mode})
        await runner.commit(batch)


async def undo(runner: SessionRunner) -> dict[str, object]:
    """Take back the newest decision that trained the learner, within UNDO_WINDOW_S.

    The log keeps both the decision and its undoing; the learner forgets the examples in place
    when they are its newest, else it is rebuilt from the instances still standing, after the
    session's lock is let go and off the event loop (the 2 Hz loop never waits for it).
    """
    async with _holding(runner):
        _supervised(runner)
        engine = runner.engine
        last = runner.last_trained
        if last is None:
            raise ModerationError("nothing_to_undo", "there is no decision to undo")
        outcome, examples, at = last
        if engine.clock.now() - at > UNDO_WINDOW_S:
            raise ModerationError(
                "too_late", f"a decision can be undone for {UNDO_WINDOW_S:g} s after it"
            )
        runner.last_trained = None
        revoked = await relearn.revoke_newest(engine, session_id=runner.id)
        in_place = engine.learner.forget(examples)
        batch = Batch()
        batch.add(
            "decision_undone", {"outcome": outcome, "instances": revoked, "rebuilt": not in_place}
        )
        await runner.commit(batch)
    if not in_place:
        await relearn.rebuild_learner(engine)
    return {"outcome": outcome, "instances": revoked}


async def stop(runner: SessionRunner, reason: str) -> None:
    """End the session early, with the reason recorded."""
    async with runner.lock:
        if not runner.done.is_set():
            await runner.finish(Status.ABORTED, reason)
