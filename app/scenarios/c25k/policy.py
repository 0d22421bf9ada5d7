"""Which action a C25K tick offers the moderator: the heuristic's rule in the heuristic
condition, else the learner's decision with its why in the instructor's words (issues 16, 23)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from app.moderation.moderator import Candidate, Origin
from app.programme.manager import Position
from app.scenarios.c25k import words
from app.scenarios.c25k.heuristic import moment_at

if TYPE_CHECKING:
    from app.scenarios.c25k.runner import SessionRunner


def candidate(runner: SessionRunner, position: Position) -> Candidate | None:
    """This tick's candidate action, or None; the learner's would-act counts for readiness."""
    space = runner.engine.learner.space
    if runner.heuristic is not None:
        moment = moment_at(position, elapsed=runner.elapsed, state=runner.state)
        chosen = runner.heuristic.decide(moment, position.index)
        action = None if chosen is None else space.resolve(*chosen, runner.rng)
        if action is None:
            return None
        return Candidate(
            action.action_type,
            action.style,
            action.name,
            Origin.HEURISTIC,
            runner.state,
            "heuristic rule",
        )
    decision = runner.engine.learner.decide(runner.state, rng=runner.rng)
    runner.readiness.would_act(runner.engine.clock.now(), decision.action is not None)
    if decision.action is None:
        return None
    a = decision.action
    said = words.why(
        decision,
        name=runner.name,
        kind=position.segment.kind,
        into_s=position.elapsed_in_segment,
        heart_rate=runner.analyser.heart_rate,
        features=runner.engine.learner.schema.active,
    )
    return Candidate(
        a.action_type, a.style, a.name, Origin.LEARNER, runner.state, decision.reason, words=said
    )
