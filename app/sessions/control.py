"""What the instructor and the kiosk can do to a live session: answer, initiate, PRE, mode, stop."""

from __future__ import annotations

from app.learning.actions import UnknownAction
from app.moderation.moderator import Answer, Candidate, ModerationError, Origin, Resolution
from app.sessions.models import Status
from app.sessions.records import Batch
from app.sessions.runner import PRE_ANSWERS, SessionRunner


def _supervised(runner: SessionRunner) -> None:
    if runner.mode != "supervised":
        raise ModerationError(
            "not_supervised", f"session {runner.id} runs {runner.mode}: there is nothing to answer"
        )


async def answer(
    runner: SessionRunner, pending_id: str, reply: Answer, *, style: str | None = None
) -> None:
    """Accept (optionally in another style), refuse or say "not now" to the pending item."""
    async with runner.lock:
        _supervised(runner)
        if style is not None:
            runner.engine.learner.space.check("run", style)
        resolution = runner.moderator.answer(
            pending_id, reply, runner.engine.clock.now(), style=style
        )
        batch = Batch()
        runner.resolve(resolution, batch)
        await runner.commit(batch)


async def initiate(runner: SessionRunner, action_type: str, style: str) -> None:
    """An expert exemplar: the instructor's own choice of social-support action, run at once."""
    async with runner.lock:
        _supervised(runner)
        space = runner.engine.learner.space
        if space.is_task(action_type):
            raise ModerationError("task_keeps_time", "runs and walks come from the programme")
        action = space.resolve(action_type, style, runner.rng)
        if action is None:
            raise UnknownAction(f"there is no {{{action_type}, {style}}} pairing")
        candidate = Candidate(
            action_type, style, action.name, Origin.INSTRUCTOR, runner.state, "instructor"
        )
        batch = Batch()
        runner.resolve(runner.moderator.initiate(candidate), batch)
        await runner.commit(batch)


async def answer_pre(runner: SessionRunner, reply: str) -> None:
    """The participant's PRE answer, from the kiosk: it reaches the state at the next tick."""
    if reply not in PRE_ANSWERS:
        raise ModerationError("bad_answer", f"a PRE answer is one of {', '.join(PRE_ANSWERS)}")
    async with runner.lock:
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
    async with runner.lock:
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


async def stop(runner: SessionRunner, reason: str) -> None:
    """End the session early, with the reason recorded."""
    async with runner.lock:
        if not runner.done.is_set():
            await runner.finish(Status.ABORTED, reason)
