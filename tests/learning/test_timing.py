"""The timing learner (issue 16): *when* from action moments against quiet ticks and not-nows,
*what* from the actions, each in a metric learned from the instructor's choices.

Expected numbers are worked by hand from the formulas in `app/learning/timing.py` and
`app/learning/relevance.py`.
"""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from app.learning.dual import DualLearner, StoredInstance
from app.learning.knn import WAIT
from app.learning.relevance import BINS, FLOOR, Relevance, bins
from app.learning.rewards import QUIET, Validation
from app.learning.timing import TimingExplanation, TimingLearner
from app.scenarios.c25k.actions import C25K_ACTIONS
from app.scenarios.c25k.state import C25K_SCHEMA

NAN = float("nan")


def one_feature(*, acts=(0.9, 0.8), quiet=(0.1, 0.2, 0.3), waits=()) -> TimingLearner:
    learner = TimingLearner(1)
    for v in acts:
        learner.add([v], "a", 1)
    for v in quiet:
        learner.add([v], QUIET, 0)
    for v in waits:
        learner.add([v], WAIT, 1)
    return learner


class TestRelevance:
    def test_a_feature_that_separates_the_classes_gets_the_weight(self):
        # Feature 0: class 0 in bin 0, class 1 in bin 9; feature 1: both in bin 5.
        # I(F0; C) = 2 · ½ log(½ / (½ · ½)) = log 2; I(F1; C) = 0.
        r = Relevance(2)
        r.add(bins(np.array([0.05, 0.55]), np.array([True, True])), 0, 1.0)
        r.add(bins(np.array([0.95, 0.55]), np.array([True, True])), 1, 1.0)
        assert r.information() == pytest.approx([math.log(2), 0.0])
        # Weights: (1 − 2·FLOOR)·share + FLOOR, share = (1, 0).
        assert r.weights() == pytest.approx([1 - FLOOR, FLOOR])

    def test_a_missing_feature_has_its_own_bin(self):
        assert bins(np.array([0.0, 1.0, 0.0]), np.array([True, True, False])).tolist() == [
            0,
            BINS - 1,
            BINS,
        ]

    def test_one_class_only_says_nothing(self):
        r = Relevance(2)
        r.add(np.array([0, 3]), 0, 1.0)
        assert r.information().tolist() == [0.0, 0.0]
        assert r.weights() == pytest.approx([0.5, 0.5])


class TestDistance:
    def test_the_weighted_distance_with_missing_features(self):
        learner = TimingLearner(2)
        learner.add([0.2, NAN], "a", 1)
        learner.add([NAN, NAN], "a", 1)
        learner.add([0.6, 0.4], "a", 1)
        w = [0.75, 0.25]
        # 0.75 · 0.4² + 0.25 · 1 (missing on one side only), 0.75 + 0.25, and 0.
        assert learner.distances([0.6, 0.4], w) == pytest.approx([0.37, 1.0, 0.0])
        # Missing on both sides costs nothing: 0.75 · 0.4²; 0.75; 0.25.
        assert learner.distances([0.6, NAN], w) == pytest.approx([0.12, 0.75, 0.25])


class TestWhen:
    def test_it_acts_near_the_actions_and_keeps_quiet_near_the_quiet_ticks(self):
        learner = one_feature()
        near = learner.explain([0.85])
        # d_a = mean(0.05², 0.05²) = 0.0025; d_quiet = mean(0.55², 0.65², 0.75²) = 0.42917.
        assert near.suggestion == "a"
        assert near.p_act == pytest.approx(0.42917 / (0.0025 + 0.42917), abs=1e-4)
        far = learner.explain([0.25])
        # d_a = mean(0.55², 0.65²) = 0.3625; d_quiet = mean(0.05², 0.05², 0.15²) = 0.0091667;
        # the vote of all five: 2 of 5.
        assert far.suggestion is None
        assert far.p_act == pytest.approx(0.0091667 / (0.3625 + 0.0091667), abs=1e-4)
        assert far.moments == (2, 3, 0)

    def test_not_now_where_it_would_act_keeps_it_quiet(self):
        learner = one_feature(waits=(0.85, 0.85, 0.85))
        why = learner.explain([0.85])
        # Three not-nows at distance 0: d_still = 0, so the per-label reading is 0/(0.0025 + 0);
        # the vote, 2 / (2 + 3·2 + 3) = 2/11, is no majority either.
        assert why.suggestion is None
        assert why.p_act == 0.0
        assert why.moments == (2, 3, 3)

    def test_without_any_quiet_evidence_it_answers_what_only(self):
        learner = TimingLearner(1)
        learner.add([0.9], "positive", 1)
        why = learner.explain([0.1])
        assert not why.has_when
        assert why.suggestion == "positive"  # a style learner: always a style for the action

    def test_it_never_suggests_wait_or_quiet(self):
        learner = one_feature(acts=(), waits=(0.5,))
        assert learner.suggest([0.5]) is None
        assert learner.labels == [QUIET, WAIT]


class TestWhat:
    def test_refusals_vote_against_their_label(self):
        learner = one_feature(acts=(0.9,))
        learner.add([0.9], "b", 1)
        learner.add([0.9], "a", -1)
        learner.add([0.9], "a", -1)
        # Nearest three action instances: a +1, b +1, a −1, a −1; votes /7: a −1/7, b +1/7.
        why = learner.explain([0.9])
        assert why.scores == pytest.approx({"a": -1 / 7, "b": 1 / 7})
        assert why.suggestion == "b"


class TestContract:
    def test_it_learns_online_the_next_decision_knows(self):
        learner = one_feature(acts=())
        learner.add([0.9], "a", 1)
        assert learner.suggest([0.9]) == "a"
        learner.add([0.9], WAIT, 1)
        learner.add([0.9], WAIT, 1)
        learner.add([0.9], WAIT, 1)
        assert learner.suggest([0.9]) is None

    def test_forget_last_gives_back_the_learner_that_never_had_it(self):
        rng = random.Random(5)
        states = [[rng.random() for _ in range(3)] for _ in range(60)]
        labels = [rng.choice(["a", "b", QUIET, WAIT]) for _ in states]
        live = TimingLearner(3)
        for x, label in zip(states, labels, strict=True):
            live.add(x, label, 0 if label == QUIET else 1)
        # The newest "a" is not the newest instance: later ones of other labels stay.
        newest = max(i for i in range(60) if labels[i] == "a")
        assert newest < 59
        never = TimingLearner(3)
        for i in range(60):
            if i != newest:
                never.add(states[i], labels[i], 0 if labels[i] == QUIET else 1)
        assert live.forget_last("a")
        assert len(live) == len(never) == 59
        for q in [[rng.random() for _ in range(3)] for _ in range(30)]:
            assert live.explain(q) == never.explain(q)
        np.testing.assert_array_equal(live.relevance()[0], never.relevance()[0])
        np.testing.assert_array_equal(live.relevance()[1], never.relevance()[1])

    def test_forgetting_a_labels_only_instance_leaves_a_working_learner(self):
        learner = one_feature(acts=())
        learner.add([0.9], "a", 1)
        assert learner.forget_last("a")
        assert not learner.forget_last("a")  # none left: the caller rebuilds
        assert "a" not in learner.labels
        why = learner.explain([0.9])
        assert why.suggestion is None and why.scores == {}

    def test_the_same_instances_give_the_same_learner(self):
        def build() -> TimingLearner:
            rng = random.Random(11)
            learner = TimingLearner(4)
            for _ in range(200):
                label = rng.choice(["a", "b", QUIET, QUIET, WAIT])
                learner.add([rng.random() for _ in range(4)], label, 0 if label == QUIET else 1)
            return learner

        one, two = build(), build()
        rng = random.Random(3)
        for q in [[rng.random() for _ in range(4)] for _ in range(50)]:
            assert one.explain(q) == two.explain(q)


def study(seed: int) -> tuple[DualLearner, list[StoredInstance], list[list[float | None]]]:
    """A live dual timing learner fed decisions and quiet ticks, and what was stored."""
    rng = random.Random(seed)
    live = DualLearner(C25K_ACTIONS, C25K_SCHEMA, classifier="timing")
    stored: list[StoredInstance] = []
    probes: list[list[float | None]] = []
    for tick in range(600):
        state: list[float | None] = [round(rng.random(), 3) for _ in range(20)]
        if tick % 7 == 0:
            state[9] = None  # no PRE answer yet
        probes.append(state)
        progress = state[3]
        assert progress is not None
        if progress > 0.8:
            action, style = rng.choice([("social", "challenging"), ("reward", "positive")])
            validation = rng.choice([Validation.EXPERT_INITIATED, Validation.ACCEPTED])
            examples = live.learn(
                action_type=action, style=style, state=state, validation=validation
            )
        elif progress > 0.7:
            examples = live.learn(
                action_type="time", style="positive", state=state, validation=Validation.NOT_NOW
            )
        elif tick % 3 == 0:
            examples = live.learn_quiet(state)
        elif tick % 5 == 0:
            examples = live.learn(
                action_type="run", style="neutral", state=state, validation=Validation.ACCEPTED
            )
        else:
            continue
        stored += [
            StoredInstance(e.learner, e.label, e.reward, list(state), C25K_SCHEMA.version)
            for e in examples
        ]
    return live, stored, probes


class TestDual:
    def test_the_rebuilt_learner_decides_as_the_live_one(self):
        live, stored, probes = study(1)
        rebuilt = DualLearner.rebuild(C25K_ACTIONS, C25K_SCHEMA, stored, classifier="timing")
        assert len(rebuilt.action_type) == len(live.action_type)
        assert sum(i.label == QUIET for i in stored) > 50
        for state in probes[::3]:
            a, b = (
                live.decide(state, rng=random.Random(0)),
                rebuilt.decide(state, rng=random.Random(0)),
            )
            assert (a.action, a.reason) == (b.action, b.reason)

    def test_the_papers_learner_never_hears_the_quiet_ticks(self):
        _, stored, _ = study(2)
        knn = DualLearner.rebuild(C25K_ACTIONS, C25K_SCHEMA, stored, classifier="knn")
        assert QUIET not in knn.action_type.labels
        assert knn.learn_quiet([0.5] * 20) == []

    def test_the_reason_names_the_evidence_for_when(self):
        live, _, _ = study(3)
        state: list[float | None] = [0.5] * 20
        state[3] = 0.9
        decision = live.decide(state, rng=random.Random(0))
        assert decision.action is not None
        assert "when: acts" in decision.reason
        assert "the instructor acted at action_progress ≈ 0.89 (now 0.90)" in decision.reason
        why = decision.action_why
        assert isinstance(why, TimingExplanation) and why.has_when
        weights = dict(zip(C25K_SCHEMA.active, why.when_weights, strict=True))
        assert max(weights, key=lambda k: weights[k]) == "action_progress"

    def test_the_style_is_the_one_learned_for_that_action_type(self):
        live = DualLearner(C25K_ACTIONS, C25K_SCHEMA, classifier="timing")
        state = [0.5] * 20
        for _ in range(3):
            live.learn(
                action_type="run", style="neutral", state=state, validation=Validation.ACCEPTED
            )
        live.learn(
            action_type="social",
            style="challenging",
            state=state,
            validation=Validation.EXPERT_INITIATED,
        )
        decision = live.decide(state, rng=random.Random(0))
        # Three neutral run styles are nearer in number, but a social action was styled
        # challenging: that is the style for it.
        assert decision.action is not None
        assert (decision.action.action_type, decision.action.style) == ("social", "challenging")
