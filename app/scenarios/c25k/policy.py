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

# Before the instructor's gap is learned, an action just done may be suggested again this much
# sooner than the instructor's own spacing: the simulated expert's window (`WINDOW_S`) and the
# tablet's reaction time both say an action a few seconds early is one the instructor accepts.
EARLY_S = 10.0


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
    less than the moderator's), in the same moment to the learner; and what was just done, in
    any moment."""
    learner = run.shared.learner
    if not learner.answers_at_once:
        return []
    gap = learner.gap()
    gap_s = DEFAULT_GAP_S if gap is None else gap * SINCE_SCALE_S
    # What was just done holds for the gap too. Before one is learned, for the instructor's
    # shortest spacing of actions yet (at most the default), less `EARLY_S`: a learner that saw
    # four "keep the pace" 25 s apart may suggest the fifth 24 s after the fourth, which the
    # instructor would accept, but not 5 s after it (an echo, spoken before the first sank in).
    spacing = run.answers.spacing()
    cold = DEFAULT_GAP_S if spacing is None else min(spacing, DEFAULT_GAP_S)
    done_s = gap_s if gap is not None else cold - EARLY_S
    floor = run.moderator.min_interval_s
    return run.answers.holding(
        now,
        run.state,
        gap_s=max(gap_s, floor),
        same=learner.same_moment,
        done_s=max(done_s, floor),
    )
