"""The onset learner (issue 16): *when* as counted odds of each label's moments against doing
nothing, with a learned veto where the instructor never acts.

Expected numbers are worked by hand from the formulas in `app/learning/onset.py`:
p(b | c) = (count + M p(b)) / (n_c + M), M = 2, with the pooled p(b) = (count over every class
+ α) / (n + α 21), α = 0.5, 21 bins; the prior (n_L + α) / (n_still + α).
"""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from app.learning import onset
from app.learning.dual import DualLearner, StoredInstance
from app.learning.knn import WAIT
from app.learning.onset import OnsetLearner, fine_bins
from app.learning.rewards import QUIET, Validation
from app.learning.timing import TimingExplanation
from app.scenarios.c25k.actions import C25K_ACTIONS
from app.scenarios.c25k.state import C25K_SCHEMA


def odds(p_act: float) -> float:
    return p_act / (1 - p_act)


class TestOdds:
    def test_the_bins_are_a_twentieth_wide_with_one_for_missing(self):
        b = fine_bins(
            np.array([0.0, 0.049, 0.05, 0.999, 1.0, 0.0]), np.array([1, 1, 1, 1, 1, 0], bool)
        )
        assert b.tolist() == [0, 0, 1, 19, 19, 20]

    def test_one_moment_against_two_quiet_ticks_worked_by_hand(self):
        learner = OnsetLearner(1)
        learner.add([0.10], QUIET, 0)  # bin 2
        learner.add([0.12], QUIET, 0)  # bin 2
        learner.add([0.50], "social", 1)  # bin 10
        # prior 1.5 / 2.5 = 0.6; pooled p(bin 10) = 1.5 / 13.5 = 1/9;
        # p(10 | social) = (1 + 2/9) / 3 = 11/27, p(10 | still) = (2/9) / 4 = 1/18
        assert odds(learner.explain([0.51]).p_act) == pytest.approx(0.6 * (11 / 27) * 18)
        assert learner.suggest([0.51]) == "social"  # 4.4 > 4
        # Bin 2: pooled p(2) = 2.5 / 13.5 = 5/27; p(2 | social) = (2 · 5/27) / 3 = 10/81,
        # p(2 | still) = (2 + 10/27) / 4 = 16/27: odds 0.6 · (10/81) / (16/27) = 0.125
        assert odds(learner.explain([0.11]).p_act) == pytest.approx(0.6 * (10 / 81) / (16 / 27))
        assert learner.suggest([0.11]) is None

    def test_a_not_now_weighs_twice_a_quiet_tick(self):
        one, two = OnsetLearner(1), OnsetLearner(1)
        for learner in (one, two):
            learner.add([0.50], "social", 1)
        one.add([0.10], QUIET, 0)
        one.add([0.12], QUIET, 0)
        two.add([0.10], WAIT, 1)  # weight 2, in bin 2
        assert one.explain([0.51]).p_act == pytest.approx(two.explain([0.51]).p_act)

    def test_a_feature_that_says_nothing_adds_nothing(self):
        one, two = OnsetLearner(1), OnsetLearner(2)
        for v, label, r in ((0.10, QUIET, 0), (0.12, QUIET, 0), (0.50, "social", 1)):
            one.add([v], label, r)
            two.add([v, 0.3], label, r)  # feature 1 always in bin 6, whatever the class
        # pooled p(6) = 3.5 / 13.5 (every instance, plus α); p(6 | c) = (n_c + 2 p(6)) / (n_c + 2):
        # p(6 | social) = (1 + 7/13.5) / 3, p(6 | still) = (2 + 7/13.5) / 4
        factor = ((1 + 7 / 13.5) / 3) / ((2 + 7 / 13.5) / 4)
        assert odds(two.explain([0.51, 0.3]).p_act) == pytest.approx(
            odds(one.explain([0.51]).p_act) * factor
        )
        assert 0.79 < factor < 0.81  # close to 1: the few moments are hardly held against it

    def test_a_bin_nobody_has_seen_says_nothing(self):
        one, two = OnsetLearner(1), OnsetLearner(2)
        for v, label, r in ((0.10, QUIET, 0), (0.12, QUIET, 0), (0.50, "social", 1)):
            one.add([v], label, r)
            two.add([v, 0.3], label, r)  # feature 1 always in bin 6
        # At feature 1 = 0.9 (bin 18, never seen by either class) the odds are feature 0's.
        assert two.explain([0.51, 0.9]).p_act == pytest.approx(one.explain([0.51]).p_act)

    def test_the_instructors_gap_is_learned_as_a_veto(self):
        # Feature: time since the last action. The instructor acts only after 0.5; the quiet
        # ticks are all before. At 0.1 the label would have been seen 10 × 20/20 = 10 times
        # by chance and never was: vetoed, whatever the odds.
        learner = OnsetLearner(1)
        for i in range(20):
            learner.add([0.1 + 0.001 * i], QUIET, 0)
        for i in range(10):
            learner.add([0.6 + 0.001 * i], "social", 1)
        assert learner.explain([0.1]).p_act == 0.0
        assert learner.suggest([0.1]) is None
        assert learner.suggest([0.6]) == "social"

    def test_a_rare_label_is_not_vetoed_on_thin_evidence(self):
        learner = OnsetLearner(1)
        for i in range(20):
            learner.add([0.1 + 0.001 * i], QUIET, 0)
        learner.add([0.6], "social", 1)
        # Expected count at 0.1: 1 × 20/20 = 1 < 3: no veto, the odds decide (far under 4).
        why = learner.explain([0.1])
        assert 0.0 < why.p_act < onset.ACT_ODDS / (1 + onset.ACT_ODDS)

    def test_a_refused_label_is_not_suggested_where_it_was_refused(self):
        learner = OnsetLearner(1)
        learner.add([0.1], QUIET, 0)
        for v in (0.50, 0.51, 0.52):
            learner.add([v], "social", 1)
        assert learner.suggest([0.51]) == "social"
        for _ in range(4):
            learner.add([0.51], "social", -1)  # refused here: the *what* vote turns negative
        assert learner.suggest([0.51]) is None


class TestContract:
    def test_it_learns_online_the_next_decision_knows(self):
        learner = OnsetLearner(1)
        learner.add([0.1], QUIET, 0)
        for v in (0.50, 0.52):
            learner.add([v], "social", 1)
        assert learner.suggest([0.51]) == "social"
        for _ in range(3):
            learner.add([0.51], WAIT, 1)
        assert learner.suggest([0.51]) is None

    def test_forget_last_gives_back_the_learner_that_never_had_it(self):
        rng = random.Random(5)
        states = [[rng.random() for _ in range(3)] for _ in range(80)]
        labels = [rng.choice(["a", "b", QUIET, QUIET, WAIT]) for _ in states]
        live = OnsetLearner(3)
        for x, label in zip(states, labels, strict=True):
            live.add(x, label, 0 if label == QUIET else 1)
        newest = max(i for i in range(80) if labels[i] == "a")
        assert newest < 79
        never = OnsetLearner(3)
        for i in range(80):
            if i != newest:
                never.add(states[i], labels[i], 0 if labels[i] == QUIET else 1)
        assert live.forget_last("a")
        for q in [[rng.random() for _ in range(3)] for _ in range(40)]:
            assert live.explain(q) == never.explain(q)

    def test_forgetting_a_labels_only_instance_leaves_a_working_learner(self):
        learner = OnsetLearner(1)
        learner.add([0.1], QUIET, 0)
        learner.add([0.2], "b", 1)
        learner.add([0.9], "a", 1)
        assert learner.forget_last("a") and not learner.forget_last("a")
        assert learner.labels == [QUIET, "b"]
        fresh = OnsetLearner(1)
        fresh.add([0.1], QUIET, 0)
        fresh.add([0.2], "b", 1)
        assert learner.explain([0.2]) == fresh.explain([0.2])

    def test_the_same_instances_give_the_same_learner(self):
        def build() -> OnsetLearner:
            rng = random.Random(11)
            learner = OnsetLearner(4)
            for _ in range(300):
                label = rng.choice(["a", "b", QUIET, QUIET, WAIT])
                learner.add([rng.random() for _ in range(4)], label, 0 if label == QUIET else 1)
            return learner

        one, two = build(), build()
        rng = random.Random(3)
        for q in [[rng.random() for _ in range(4)] for _ in range(50)]:
            assert one.explain(q) == two.explain(q)

    def test_the_explanation_names_where_the_instructor_acted(self):
        learner = OnsetLearner(2)
        for i in range(30):
            learner.add([0.1 + 0.01 * i, 0.5], QUIET, 0)
        for v in (0.80, 0.90):
            learner.add([v, 0.5], "a", 1)
        why = learner.explain([0.85, 0.5])
        assert isinstance(why, TimingExplanation) and why.has_when
        assert why.suggestion == "a"
        assert why.acted_at == pytest.approx((0.85, 0.5), abs=1e-6)  # the mean of its moments
        assert why.moments[:2] == (2, 30)
        weights = dict(enumerate(why.when_weights))
        assert max(weights, key=lambda k: weights[k]) == 0  # feature 0 carried the odds
        assert math.isclose(sum(why.when_weights), 1.0)


def test_a_rebuilt_dual_onset_learner_decides_as_the_live_one():
    rng = random.Random(1)
    live = DualLearner(C25K_ACTIONS, C25K_SCHEMA, classifier="onset")
    stored: list[StoredInstance] = []
    probes = []
    for tick in range(600):
        state: list[float | None] = [round(rng.random(), 3) for _ in range(20)]
        if tick % 7 == 0:
            state[9] = None
        probes.append(state)
        progress = state[3]
        assert progress is not None
        if progress > 0.8:
            examples = live.learn(
                action_type="social",
                style="challenging",
                state=state,
                validation=Validation.EXPERT_INITIATED,
            )
        elif tick % 3 == 0:
            examples = live.learn_quiet(state)
        else:
            continue
        stored += [
            StoredInstance(e.learner, e.label, e.reward, list(state), C25K_SCHEMA.version)
            for e in examples
        ]
    rebuilt = DualLearner.rebuild(C25K_ACTIONS, C25K_SCHEMA, stored, classifier="onset")
    acted = 0
    for state in probes[::3]:
        a = live.decide(state, rng=random.Random(0))
        b = rebuilt.decide(state, rng=random.Random(0))
        assert (a.action, a.reason) == (b.action, b.reason)
        acted += a.action is not None
    assert 0 < acted < len(probes[::3])  # it both acts and keeps quiet
