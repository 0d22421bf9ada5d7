"""The tree learner (issue 16): *when* and the action type from a classification tree over
the binned state, counted online at the leaves, refitted on a schedule set by the count alone.

Expected numbers are worked by hand from `app/learning/tree.py`: codes 0 (missing) and
1 + ⌊40 x⌋; weighted Gini 1 − Σ p²; the first best (feature, threshold) wins.
"""

from __future__ import annotations

import itertools
import random

import numpy as np
import pytest

from app.learning import tree as tree_module
from app.learning.dual import DualLearner, StoredInstance
from app.learning.knn import WAIT
from app.learning.rewards import QUIET, Validation
from app.learning.tree import Condition, TreeExplanation, TreeLearner, codes, fit, ranges
from app.scenarios.c25k.actions import C25K_ACTIONS
from app.scenarios.c25k.state import C25K_SCHEMA


def test_codes_are_a_fortieth_wide_with_missing_first():
    x = np.array([0.0, 0.0249, 0.025, 0.999, 1.0, 0.0])
    present = np.array([1, 1, 1, 1, 1, 0], dtype=bool)
    assert codes(x, present).tolist() == [1, 1, 2, 40, 40, 0]


def test_the_split_with_the_most_gini_gain_lowest_threshold_first():
    # One feature: still at 0.1 and 0.2 (codes 5, 9), class 1 at 0.8 and 0.9 (33, 37).
    # Root Gini 1 − (½² + ½²) = ½; any threshold from 9 to 32 leaves both sides pure: gain ½.
    b = np.array([[5], [9], [33], [37]])
    tree = fit(b, np.array([0, 0, 1, 1]), np.ones(4), 2)
    assert tree.feature.tolist() == [0, -1, -1]
    assert tree.threshold[0] == 9  # the lowest of the equal thresholds: "≤ 0.225"


def test_a_not_now_weighs_twice_in_the_split():
    # Still: one not-now (weight 2) at code 5; class 1: one at 9 and one at 33. Splitting at 5
    # leaves {2 still} | {1, 1 of class 1}: gain = (1 − (½² + ½²)) − 0 = ½. Splitting at 9:
    # {2 still, 1} (Gini 1 − (2/3)² − (1/3)² = 4/9, weight 3) | {1}: gain ½ − ¾ · 4/9 = 1/6.
    tree = fit(np.array([[5], [9], [33]]), np.array([0, 1, 1]), np.array([2.0, 1.0, 1.0]), 2)
    assert tree.threshold[0] == 5


def window(n: int = 400, seed: int = 0) -> TreeLearner:
    """Acts (`social`) where feature 0 is in [0.45, 0.6) and feature 1 ≥ 0.5; else quiet."""
    learner = TreeLearner(3)
    rng = random.Random(seed)
    for _ in range(n):
        x = [rng.random() for _ in range(3)]
        if 0.45 <= x[0] < 0.6 and x[1] >= 0.5:
            learner.add(x, "social", 1)
        else:
            learner.add(x, QUIET, 0)
    return learner


class TestWhen:
    def test_it_finds_the_instructors_edges(self):
        learner = window()
        assert learner.suggest([0.5, 0.7, 0.3]) == "social"
        assert learner.suggest([0.40, 0.7, 0.3]) is None
        assert learner.suggest([0.62, 0.7, 0.3]) is None
        assert learner.suggest([0.5, 0.45, 0.3]) is None
        why = learner.explain([0.5, 0.7, 0.3])
        assert isinstance(why, TreeExplanation)
        assert ranges(why.path, ["progress", "since", "noise"]) == [
            "since ≥ 0.500",
            "progress 0.450-0.600",
        ]
        assert why.leaf_still == 0 and why.leaf_acted > 5

    def test_missing_is_a_bin_of_its_own(self):
        learner = TreeLearner(2)
        rng = random.Random(2)
        for i in range(60):
            if i % 3 == 0:  # no answer yet (missing): the instructor asks
                learner.add([float("nan"), rng.random()], "check_user", 1)
            else:
                learner.add([rng.random(), rng.random()], QUIET, 0)
        assert learner.suggest([float("nan"), 0.5]) == "check_user"
        assert learner.suggest([0.3, 0.5]) is None
        why = learner.explain([float("nan"), 0.5])
        assert isinstance(why, TreeExplanation)
        assert ranges(why.path, ["motivation", "x"]) == ["motivation missing"]

    def test_refusals_count_against_their_label_at_the_leaf(self):
        learner = window()
        acted = learner.explain([0.5, 0.7, 0.3])
        assert isinstance(acted, TreeExplanation)
        for _ in range(int(acted.leaf_acted)):
            learner.add([0.5, 0.7, 0.3], "social", -1)
        assert learner.suggest([0.5, 0.7, 0.3]) is None

    def test_without_quiet_evidence_it_answers_what_only(self):
        learner = TreeLearner(1)
        learner.add([0.5], "positive", 1)
        assert learner.suggest([0.5]) == "positive"  # a style learner: `timing`'s *what*


class TestContract:
    def test_an_answer_counts_at_once_the_next_decision_knows(self):
        learner = window(n=320)  # refitted at 320; the next fit is at 336
        fits = learner._next_fit
        why = learner.explain([0.5, 0.7, 0.3])
        assert isinstance(why, TreeExplanation) and why.suggestion == "social"
        not_nows = int(why.leaf_acted // 2) + 1  # each weighs 2: now more still than acted
        assert learner._size + not_nows < fits  # no refit on the way: the counts alone
        for _ in range(not_nows):
            learner.add([0.5, 0.7, 0.3], WAIT, 1)
        assert learner.suggest([0.5, 0.7, 0.3]) is None

    def test_the_refit_schedule_is_set_by_the_count(self):
        learner = TreeLearner(1)
        learner.add([0.1], QUIET, 0)
        seen = []
        for i in range(300):
            before = learner._fitted
            learner.add(
                [0.9 if i % 5 == 0 else 0.2], "a" if i % 5 == 0 else QUIET, 0 if i % 5 else 1
            )
            if learner._fitted != before:
                seen.append(learner._fitted)
        # Each of the first 32 actions refits at once (issue 32's cold start): the action of
        # i = 0, 5, 10, ... makes the memory 2, 7, 12, ... 157; then 16 new instances at least,
        # or 10 % of the memory: 173, 191, ...
        eager = [2 + 5 * k for k in range(tree_module.EAGER_ACTIONS)]
        assert seen[:33] == [*eager, 173]
        after = seen[len(eager) :]
        assert all(b - a == max(16, -(-a * 10 // 100)) for a, b in itertools.pairwise(after))

    def test_forget_last_before_a_refit_gives_back_the_learner_that_never_had_it(self):
        rng = random.Random(5)
        states = [[rng.random() for _ in range(3)] for _ in range(100)]
        labels = [rng.choice(["a", "b", QUIET, QUIET, WAIT]) for _ in states]
        live, never = TreeLearner(3), TreeLearner(3)
        for i, (x, label) in enumerate(zip(states, labels, strict=True)):
            live.add(x, label, 0 if label == QUIET else 1)
            if i < 99:
                never.add(x, label, 0 if label == QUIET else 1)
        assert live._fitted <= 99  # the newest came after the last refit
        assert live.forget_last(labels[99])
        for q in [[rng.random() for _ in range(3)] for _ in range(40)]:
            assert live.explain(q) == never.explain(q)

    def test_after_a_refit_forget_last_asks_for_a_rebuild(self):
        learner = window(n=64)
        assert learner._fitted == 64 or learner._fitted > 0
        oldest = learner.labels[0]
        rows = learner._rows[oldest].view()
        if int(rows[-1]) < learner._fitted:
            assert not learner.forget_last(oldest)

    def test_the_same_instances_give_the_same_learner(self):
        one, two = window(seed=4), window(seed=4)
        rng = random.Random(3)
        for q in [[rng.random() for _ in range(3)] for _ in range(60)]:
            assert one.explain(q) == two.explain(q)


def test_a_rebuilt_dual_tree_learner_decides_as_the_live_one():
    rng = random.Random(1)
    live = DualLearner(C25K_ACTIONS, C25K_SCHEMA, classifier="tree")
    stored: list[StoredInstance] = []
    probes = []
    for tick in range(800):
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
        elif progress > 0.75:
            examples = live.learn(
                action_type="time", style="positive", state=state, validation=Validation.NOT_NOW
            )
        elif tick % 3 == 0:
            examples = live.learn_quiet(state)
        else:
            continue
        stored += [
            StoredInstance(e.learner, e.label, e.reward, list(state), C25K_SCHEMA.version)
            for e in examples
        ]
    rebuilt = DualLearner.rebuild(C25K_ACTIONS, C25K_SCHEMA, stored, classifier="tree")
    acted = 0
    for state in probes[::3]:
        a = live.decide(state, rng=random.Random(0))
        b = rebuilt.decide(state, rng=random.Random(0))
        assert (a.action, a.reason) == (b.action, b.reason)
        acted += a.action is not None
    assert 0 < acted < len(probes[::3])
    state = [0.5] * 20
    state[3] = 0.9
    decision = live.decide(state, rng=random.Random(0))
    assert decision.action is not None
    assert "when: acts: here the instructor acted" in decision.reason
    assert "action_progress ≥ 0.8" in decision.reason


def test_the_path_reads_as_ranges():
    path = (
        Condition(0, 20, below=False),
        Condition(1, 0, below=True),
        Condition(0, 24, below=True),
        Condition(2, 36, below=True),
    )
    assert ranges(path, ["progress", "motivation", "hr"]) == [
        "progress 0.500-0.600",
        "motivation missing",
        "hr < 0.900",
    ]
    assert tree_module.edge(0) == -1.0


@pytest.mark.parametrize("n", [1, 15])
def test_the_first_action_refits_at_once(n):
    # Before, a first action among fewer than 16 instances waited at the root for the 16th.
    learner = TreeLearner(1)
    for i in range(n):
        learner.add([0.1 * (i % 10)], QUIET, 0)
    learner.add([0.95], "a", 1)
    assert learner._fitted == n + 1
