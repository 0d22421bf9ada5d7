"""What a coached run does with a suggestion and a decision (paper 000, Algorithm 1): a
suggestion is shown with the line the robot would say; a decision is logged, trained on, and,
if it runs, executed (eye colour, speech, lean or animation) into the same batch. Functions of
the run's state (coaching.py), pure like it."""

from __future__ import annotations

from typing import TYPE_CHECKING

from app.behaviour.manager import Performance
from app.learning.rewards import TrainingExample, Validation
from app.moderation.moderator import Candidate, Origin, Pending, Resolution
from app.scenarios.c25k import payloads
from app.scenarios.c25k.records import Batch

if TYPE_CHECKING:
    from app.scenarios.c25k.coaching import Coaching

PRE_ANSWERS = ("good", "ok", "not_great")
OWN = ("initiated", "accepted", "restyled")  # the instructor's own choices of action
TURNED_DOWN = ("refused", "not_now")  # the line shown was not said, and is not offered again


def suggest(run: Coaching, pending: Pending, batch: Batch, now: float) -> None:
    """The pending item on the tablet, with what the robot would say."""
    if pending.candidate.origin is Origin.LEARNER:
        run.stats.suggestions += 1
    plan = _plan(run, pending.candidate, now)
    text = None if plan.utterance is None else plan.utterance.text
    batch.add("suggestion", payloads.suggestion(pending, utterance=text, started_at=run.started_at))


def resolve(run: Coaching, resolution: Resolution, batch: Batch, now: float) -> None:
    """Log a decision, train on it (Algorithm 1) and execute it if it runs."""
    c = resolution.candidate
    outcomes = run.stats.outcomes
    outcomes[resolution.outcome] = outcomes.get(resolution.outcome, 0) + 1
    validation = resolution.validation
    if validation is None and run.mode == "autonomous" and resolution.execute:
        # ML-A: the learner's own choice runs; learning from it, if at all, as passive.
        validation = Validation.PASSIVE_ACCEPTED if _learning(run) else None
    examples: list[TrainingExample] = []
    if validation is not None and _learning(run):
        examples = run.shared.learner.learn(
            action_type=c.action_type, style=c.style, state=c.state, validation=validation
        )
        run.shared.taught()
    run.stats.instances += len(examples)
    _note(run, resolution, now)
    if examples:
        run.last_trained = (resolution.outcome, examples, now)
    if resolution.outcome in TURNED_DOWN:
        _offered(run, c, now)
        if c.origin is Origin.LEARNER:  # teaches at once, for this person (issue 32)
            run.moderator.drop_offers()
            run.answers.turned_down(
                now,
                action_type=c.action_type,
                style=c.style,
                state=c.state,
                not_now=resolution.outcome == "not_now",
            )
    batch.add(
        "decision", payloads.decision(resolution, validation, trained=bool(examples)), examples
    )
    if resolution.execute:
        _execute(run, c, validation, batch, now)
        own = c.origin in (Origin.LEARNER, Origin.INSTRUCTOR)
        if own and c.action_type not in run.shared.learner.space.task_types:
            chosen = resolution.outcome in OWN  # else let run, or the robot's own alone
            run.answers.done(now, action_type=c.action_type, style=c.style, chosen=chosen)


def _learning(run: Coaching) -> bool:
    if run.mode == "supervised":
        return True
    return run.mode == "autonomous" and run.shared.settings.learn_when_autonomous


def _note(run: Coaching, resolution: Resolution, now: float) -> None:
    """Readiness and quiet ticks: what this decision says about the instructor's timing."""
    c = resolution.candidate
    if run.mode != "supervised" or c.origin is Origin.PROGRAMME:
        return
    if resolution.outcome != "not_now":
        run.quiet.acted()  # the ticks just before a choice were not quiet
    if c.origin is Origin.LEARNER and resolution.validation is not None:
        run.readiness.answered(resolution.outcome)
    if resolution.outcome in OWN:
        run.readiness.own(now)


def _dialogue(run: Coaching, c: Candidate) -> str:
    """Whose lines the robot says: the first cue names the warm-up and the last the
    cool-down (issue 23, item 3), so they are their own dialogues, remembered as such."""
    segment = None if c.segment is None else run.programme.segments[c.segment]
    return segment.kind if segment and segment.kind in ("warmup", "cooldown") else c.action


def _offered(run: Coaching, c: Candidate, now: float) -> None:
    """A suggestion turned down: its line counts as this person's last of its dialogue and the
    last they were offered, so the next suggestion says another (issue 32: a refused "Great
    job, you really went for it!" came back word for word 21 s later)."""
    plan = _plan(run, c, now)
    if plan.utterance is not None:
        run.heard[(_dialogue(run, c), c.style)] = plan.utterance.index
        run.last_line = plan.utterance.text


def _plan(run: Coaching, c: Candidate, now: float) -> Performance:
    position = run.programme.position(run.elapsed(now))
    segment = None if c.segment is None else run.programme.segments[c.segment]
    dialogue = _dialogue(run, c)
    return run.shared.behaviour.plan(
        action=dialogue,
        style=c.style,
        last_index=run.heard.get((dialogue, c.style)),
        name=run.name,
        avoid=run.last_line,
        duration_s=None if segment is None else segment.seconds,
        remaining_s=position.segment.seconds - position.elapsed_in_segment,
        segment_kind=position.segment.kind,
    )


def _execute(
    run: Coaching, c: Candidate, validation: Validation | None, batch: Batch, now: float
) -> None:
    plan = _plan(run, c, now)
    respond = getattr(run.analyser.sensors, "respond", None)
    if respond is not None:  # a simulated person reacts to what the robot does
        respond(c.action, c.style, now)
    run.action_before_at, run.last_action_at, run.last_origin = run.last_action_at, now, c.origin
    run.speaking_until = now + plan.speaking_s
    run.stats.executed += 1
    text = None if plan.utterance is None else plan.utterance.text
    dialogue = _dialogue(run, c)
    if plan.utterance is not None:  # the warm-up's line under the warm-up, not the walk
        run.heard[(dialogue, c.style)] = plan.utterance.index
        run.last_line = plan.utterance.text
    eye = run.shared.learner.space.eye_colour(c.style)
    executed = payloads.executed(c, validation, plan, eye_colour=eye, dialogue=dialogue)
    batch.add("action_executed", executed)
    batch.commands += plan.commands
    if text is not None:
        batch.add("subtitle", {"text": text, "style": c.style})
    if c.action == "check_pre":
        batch.add("pre_prompt", {"question": text, "answers": list(PRE_ANSWERS)})
