"""Which action a C25K tick offers the moderator: the heuristic's rule in the heuristic
condition, else the learner's decision with its why in the instructor's words (issues 16, 23),
held to what the instructor just turned down for this person (issue 32)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from app.learning.answers import DEFAULT_GAP_S, TurnedDown
from app.moderation.moderator import Candidate, Origin
from app.programme.manager import Position
from app.scenarios.c25k import words
from app.scenarios.c25k.heuristic import moment_at
from app.scenarios.c25k.state import SINCE_SCALE_S

if TYPE_CHECKING:
    from app.scenarios.c25k.coaching import Coaching


def candidate(run: Coaching, position: Position, now: float) -> Candidate | None:
    """This tick's candidate action, or None; the learner's would-act counts for readiness."""
    learner = run.shared.learner
    if run.heuristic is not None:
        moment = moment_at(position, elapsed=run.elapsed(now), state=run.state)
        chosen = run.heuristic.decide(moment, position.index)
        action = None if chosen is None else learner.space.resolve(*chosen, run.rng)
        if action is None:
            return None
        return Candidate(
            action.action_type,
            action.style,
            action.name,
            Origin.HEURISTIC,
            run.state,
            "heuristic rule",
        )
    # Most ticks the action-type learner says "not now", and then no style can make a
    # suggestion (Algorithm 2 needs both): ask it alone first, and the style learner and the
    # explanation only when it acts (issue 35: they were ~20% of the loop at 100 sessions).
    # The same decisions; the coin is the tick's own (asking.py).
    action_why = learner.action_type.explain(learner.schema.project(run.state))
    if action_why.suggestion is None or action_why.suggestion in learner.space.task_types:
        run.readiness.would_act(now, False)
        return None
    held = _held(run, now)
    avoid = {(a.action_type, a.style) for a in held}
    decision = learner.decide(run.state, rng=run.coin, avoid=avoid, action_why=action_why)
    run.readiness.would_act(now, decision.action is not None)
    if decision.action is None or any(a.not_now for a in held):
        return None
    a = decision.action
    said = words.why(
        decision,
        name=run.name,
        kind=position.segment.kind,
        into_s=position.elapsed_in_segment,
        heart_rate=run.analyser.heart_rate,
        features=learner.schema.active,
    )
    return Candidate(
        a.action_type, a.style, a.name, Origin.LEARNER, run.state, decision.reason, words=said
    )


def _held(run: Coaching, now: float) -> list[TurnedDown]:
    """This person's answers that still hold here (issue 32): for the instructor's gap (never
    less than the moderator's), in the same moment to the learner."""
    learner = run.shared.learner
    if not learner.answers_at_once:
        return []
    gap = learner.gap()
    gap_s = DEFAULT_GAP_S if gap is None else gap * SINCE_SCALE_S
    gap_s = max(gap_s, run.moderator.min_interval_s)
    return run.answers.holding(now, run.state, gap_s=gap_s, same=learner.same_moment)
