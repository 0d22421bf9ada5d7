"""A person's answers teach at once (issue 32, item 3), on the coach's run as a pure state
machine with the simulated clock: a refusal or a "not now" changes the very next decision in
that moment, for the instructor's gap, and a line turned down is not offered again next.

The learner is `tree`, taught twelve praises ({reward, positive}) 30 s after the robot's last
action (`time_since_last_action` 0.5, so its learned gap is 0.5 · 60 = 30 s) and no quiet tick
(the session samples none here), so it suggests praise wherever the moderator lets it: one
suggestion every 10 s at most.
"""

from __future__ import annotations

from datetime import timedelta
from typing import Any

from app.learning.answers import DEFAULT_GAP_S, RecentAnswers
from app.learning.dual import DualLearner
from app.learning.quiet import QuietSampler
from app.learning.rewards import Validation
from app.moderation.moderator import Answer
from app.programme.plan import Segment
from app.scenarios.c25k.actions import C25K_ACTIONS
from app.scenarios.c25k.coaching import Coaching
from app.scenarios.c25k.policy import EARLY_S
from app.scenarios.c25k.state import C25K_SCHEMA
from tests.c25k.conftest import START, WALL, Shared
from tests.c25k.conftest import coaching as base_coaching

GAP_S = 30.0  # the learned gap: time_since_last_action 0.5 of its 60 s


def praising(praises: int = 12) -> DualLearner:
    learner = DualLearner(C25K_ACTIONS, C25K_SCHEMA, classifier="tree")
    since = C25K_SCHEMA.active.index("time_since_last_action")
    for i in range(praises):
        state = [0.3 + 0.02 * i] * len(C25K_SCHEMA.active)
        state[since] = 0.5
        learner.learn(
            action_type="reward",
            style="positive",
            state=tuple(state),
            validation=Validation.EXPERT_INITIATED,
        )
    return learner


def coaching() -> Coaching:
    segments = (Segment("warmup", 600), Segment("walk", 60))
    run = base_coaching(shared=Shared(learner=praising()), segments=segments)
    run.quiet = QuietSampler(every=10**9)  # no quiet tick: the praises alone decide
    return run


class Tablet:
    """Ticks the run at 2 Hz and keeps the learner's suggestions: (time, pairing, line)."""

    def __init__(self, run: Coaching) -> None:
        self.run, self.at = run, START
        self.suggested: list[tuple[float, tuple[str, str], str | None]] = []
        self.states: list[dict[str, Any]] = []

    def until(self, end: float) -> None:
        while self.at < end:
            self.at += 0.5
            batch = self.run.tick(self.at, WALL + timedelta(seconds=self.at - START))
            for kind, payload, _ in batch.events:
                if kind == "state":
                    self.states.append(payload)
                if kind == "suggestion" and payload["origin"] == "learner":
                    pairing = (payload["action_type"], payload["style"])
                    self.suggested.append((self.at, pairing, payload["utterance"]))

    def first_suggestion(self) -> tuple[float, tuple[str, str], str | None]:
        """Accept the warm-up's cue, then tick to the learner's first suggestion."""
        self.until(START + 0.5)
        cue = self.run.moderator.pending
        assert cue is not None and cue.candidate.origin.value == "programme"
        self.run.answer(self.at, cue.id, Answer.ACCEPT)
        while not self.suggested:
            self.until(self.at + 0.5)
            assert self.at < START + 120, "the learner never suggested anything"
        return self.suggested[-1]

    def answer(self, reply: Answer) -> float:
        pending = self.run.moderator.pending
        assert pending is not None
        self.at += 0.2  # between two ticks, as a tap is
        self.run.answer(self.at, pending.id, reply)
        return self.at


def test_a_refused_suggestion_is_not_offered_again_in_that_moment_within_the_gap():
    tablet = Tablet(coaching())
    _, pairing, _ = tablet.first_suggestion()
    assert pairing == ("reward", "positive")
    refused_at = tablet.answer(Answer.REFUSE)
    tablet.until(refused_at + GAP_S)
    # Before, the same praise came back 10 s later (the moderator's interval): one refusal
    # among twelve praises did not tip the seven nearest.
    again = [s for s in tablet.suggested[1:] if s[1] == pairing]
    assert again == []


def test_after_not_now_nothing_is_suggested_in_that_moment_within_the_gap_then_another_line():
    tablet = Tablet(coaching())
    _, _, line = tablet.first_suggestion()
    not_now_at = tablet.answer(Answer.NOT_NOW)
    tablet.until(not_now_at + GAP_S - 0.5)
    assert tablet.suggested[1:] == []  # before: the same praise 10 s after "not now"
    tablet.until(not_now_at + GAP_S + 20)
    later = tablet.suggested[1:]
    assert later, "after the gap the learner suggests again"
    at, pairing, again = later[0]
    assert at >= not_now_at + GAP_S
    assert pairing == ("reward", "positive") and again != line  # not word for word


def test_the_tablet_is_told_the_learner_needs_examples_until_it_has_a_moment():
    run = coaching()
    run.shared.learner = DualLearner(C25K_ACTIONS, C25K_SCHEMA, classifier="tree")  # fresh
    tablet = Tablet(run)
    tablet.until(START + 1.0)
    assert tablet.states[-1]["readiness"]["needs_examples"] is True
    run.shared.learner = praising()
    tablet.until(START + 1.5)
    assert tablet.states[-1]["readiness"]["needs_examples"] is False


def test_what_the_instructor_initiated_is_not_echoed_before_a_gap_is_learned():
    # Six praises: fewer than GAP_MIN, so no gap yet, and no quiet tick: it would praise anywhere.
    learner = praising(6)
    run = base_coaching(shared=Shared(learner=learner), segments=(Segment("warmup", 600),))
    run.quiet = QuietSampler(every=10**9)
    tablet = Tablet(run)
    tablet.until(START + 40)  # past the warm-up's cue and the moderator's interval
    assert learner.gap() is None
    tablet.at += 0.2
    initiated_at = tablet.at
    run.initiate(initiated_at, "reward", "positive")
    before = len(tablet.suggested)
    # The praises that ran by themselves so far set the spacing (two 21.7 s apart here)
    spacing = run.answers.spacing() or DEFAULT_GAP_S
    hold = max(min(spacing, DEFAULT_GAP_S) - EARLY_S, run.moderator.min_interval_s)
    assert hold > 10.0
    tablet.until(initiated_at + hold - 0.5)
    # Before: praise again 3.5 s later (a person tapped "keep the pace" and
    # was offered "keep the pace" 5 s later, spoken 11 s after the first).
    assert [s for s in tablet.suggested[before:] if s[1] == ("reward", "positive")] == []
    tablet.until(initiated_at + hold + 20)
    again = [s for s in tablet.suggested[before:] if s[1] == ("reward", "positive")]
    assert again and again[0][0] >= initiated_at + hold


def test_the_instructors_spacing_sets_the_hold_before_a_gap():
    answers = RecentAnswers()
    assert answers.spacing() is None
    answers.done(10.0, action_type="reward", style="positive")
    assert answers.spacing() is None
    answers.done(35.0, action_type="performance", style="positive")
    answers.done(51.0, action_type="reward", style="positive")
    assert answers.spacing() == 16.0
    held = answers.holding(60.0, (0.1,), gap_s=30.0, same=lambda a, b: False, done_s=10.0)
    assert [(a.at, a.action_type) for a in held] == [(51.0, "reward")]  # in any moment


def test_what_ran_without_the_instructors_choice_sets_no_spacing():
    # A tester tapped at 61 s and 89 s; a suggestion let run at 109 s; a tap at 118 s. Their
    # rhythm is 28-29 s, not the 9 s between what ran and their tap (before: 9 s, so the
    # hold fell to the moderator's 10 s and the praise came back 11 s after it was tapped).
    answers = RecentAnswers()
    answers.done(61.0, action_type="performance", style="positive")
    answers.done(89.0, action_type="performance", style="positive")
    answers.done(109.0, action_type="performance", style="positive", chosen=False)
    answers.done(118.0, action_type="reward", style="positive")
    assert answers.spacing() == 28.0
    # what ran still holds, in any moment, as what was chosen does
    held = answers.holding(120.0, (0.1,), gap_s=30.0, same=lambda a, b: False, done_s=18.0)
    assert [a.at for a in held] == [109.0, 118.0]
