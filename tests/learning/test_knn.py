"""Adapted KNN (Algorithm 3) and SPARC's threshold, with numbers worked by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.learning.knn import INITIAL_THRESHOLD, WAIT, AdaptedKNN
from app.learning.literal import LiteralKNN

NAN = float("nan")


class TestSimilarityAndExpectedReward:
    def test_expected_reward_is_similarity_of_the_closest_instance_times_its_reward(self):
        knn = AdaptedKNN(n_features=2)
        knn.add([0.0, 0.0], "a", 1)
        knn.add([1.0, 1.0], "a", -1)
        # At [0.5, 0.25]: Δ to [0,0] = 1 − (0.25 + 0.0625)/2 = 0.84375, Δ to [1,1] =
        # 1 − (0.25 + 0.5625)/2 = 0.59375. Closest is [0,0] with reward +1: 0.84375 · 1.
        assert knn.expected_rewards([0.5, 0.25]) == {"a": pytest.approx(0.84375)}
        # At [0.2, 0.1]: Δ to [0,0] = 1 − (0.04 + 0.01)/2 = 0.975.
        assert knn.expected_rewards([0.2, 0.1]) == {"a": pytest.approx(0.975)}

    def test_the_closest_instance_decides_even_when_it_was_refused(self):
        knn = AdaptedKNN(n_features=2)
        knn.add([0.0, 0.0], "a", 1)
        knn.add([1.0, 1.0], "a", -1)
        # Δ to [1,1] = 1 − (0.01 + 0.01)/2 = 0.99, reward −1.
        assert knn.expected_rewards([0.9, 0.9]) == {"a": pytest.approx(-0.99)}

    def test_each_label_scores_against_its_own_closest_instance(self):
        knn = AdaptedKNN(n_features=2)
        knn.add([0.0, 0.0], "a", 1)
        knn.add([1.0, 0.0], "b", 1)
        knn.add([0.6, 0.0], "b", 0)
        # a: 1 − 0.36/2 = 0.82; b: closest is [0.6,0] (Δ 1.0) with reward 0.
        assert knn.expected_rewards([0.6, 0.0]) == {"a": pytest.approx(0.82), "b": 0.0}

    def test_a_missing_feature_is_left_out_of_the_sum_and_of_n(self):
        knn = AdaptedKNN(n_features=3)
        knn.add([0.0, 0.0, 0.0], "a", 1)
        # Present features 0 and 2: 1 − (0.09 + 0)/2 = 0.955.
        assert knn.expected_rewards([0.3, NAN, 0.0]) == {"a": pytest.approx(0.955)}
        knn.add([NAN, 1.0, 1.0], "b", 1)
        # b compared on feature 2 only (feature 0 missing in b, 1 missing in the query): 1 − 1/1.
        assert knn.expected_rewards([0.3, NAN, 0.0])["b"] == pytest.approx(0.0)

    def test_equally_close_instances_resolve_to_the_latest(self):
        knn = AdaptedKNN(n_features=2)
        knn.add([0.2, 0.2], "a", 1)
        knn.add([0.2, 0.2], "a", -1)
        assert knn.expected_rewards([0.2, 0.2]) == {"a": -1.0}


class TestSuggest:
    def test_nothing_is_suggested_by_an_empty_learner(self):
        assert AdaptedKNN(n_features=2).suggest([0.1, 0.1]) is None

    def test_a_label_is_suggested_only_above_the_threshold(self):
        knn = AdaptedKNN(n_features=2)
        knn.add([0.0, 0.0], "a", 1)
        assert knn.threshold == INITIAL_THRESHOLD
        # Δ = 1 − 0.04/2 = 0.98 > 0.8.
        assert knn.suggest([0.2, 0.0]) == "a"
        # Δ = 1 − (0.25 + 0.25)/2 = 0.75 <= 0.8.
        assert knn.suggest([0.5, 0.5]) is None

    def test_exactly_at_the_threshold_is_not_above_it(self):
        knn = AdaptedKNN(n_features=5)
        knn.add([0.0] * 5, "a", 1)
        # Δ = 1 − 1/5 = 0.8, not > 0.8.
        assert knn.expected_rewards([1.0, 0, 0, 0, 0]) == {"a": 0.8}
        assert knn.suggest([1.0, 0, 0, 0, 0]) is None

    def test_wait_is_never_suggested_and_silences_the_others(self):
        knn = AdaptedKNN(n_features=2)
        knn.add([0.0, 0.0], WAIT, 1)
        knn.add([0.1, 0.0], "a", 1)
        # wait: Δ 1.0 · 1; a: 1 − 0.01/2 = 0.995. wait wins: do nothing.
        assert knn.expected_rewards([0.0, 0.0]) == {WAIT: 1.0, "a": pytest.approx(0.995)}
        assert knn.suggest([0.0, 0.0]) is None
        # At [0.1, 0] a wins (1.0 against 0.995) and is suggested.
        assert knn.suggest([0.1, 0.0]) == "a"

    def test_a_tie_between_wait_and_an_action_is_read_as_do_nothing(self):
        knn = AdaptedKNN(n_features=2)
        knn.add([0.3, 0.3], "a", 1)
        knn.add([0.3, 0.3], WAIT, 1)
        assert knn.explain([0.3, 0.3]).best == WAIT
        assert knn.suggest([0.3, 0.3]) is None

    def test_explain_names_the_closest_instance_of_each_label(self):
        knn = AdaptedKNN(n_features=2)
        knn.add([0.0, 0.0], "a", 1)
        knn.add([1.0, 1.0], "b", 1)
        knn.add([0.1, 0.0], "a", 1)
        why = knn.explain([0.1, 0.1])
        assert why.suggestion == "a"
        assert why.threshold == knn.threshold
        a, b = why.evidence
        assert (a.label, a.instance, a.reward) == ("a", 2, 1.0)
        assert a.similarity == pytest.approx(1 - 0.01 / 2)
        assert (b.label, b.instance) == ("b", 1)
        assert b.similarity == pytest.approx(1 - (0.81 + 0.81) / 2)


class TestThreshold:
    def test_the_first_instance_of_a_label_does_not_move_it(self):
        knn = AdaptedKNN(n_features=2)
        knn.add([0.0, 0.0], "a", -1)
        knn.add([1.0, 1.0], "b", 1)
        assert knn.threshold == 0.8

    def test_an_unexpected_good_action_lowers_it(self):
        knn = AdaptedKNN(n_features=2)
        knn.add([0.0, 0.0], "a", 1)
        # Δ* = 1 − 1/2 = 0.5 < 0.8, r > 0: t = 0.8 − (0.8 − 0.5)/10 = 0.77.
        knn.add([1.0, 0.0], "a", 1)
        assert knn.threshold == pytest.approx(0.77)

    def test_a_refusal_of_a_confident_label_raises_it(self):
        knn = AdaptedKNN(n_features=2)
        knn.add([0.0, 0.0], "a", 1)
        knn.add([1.0, 0.0], "a", 1)  # t = 0.77
        # Δ* = max(1 − 0.04/2, 1 − 1.04/2) = 0.98 > 0.77, r < 0: t = 0.77 + 0.21/5 = 0.812.
        knn.add([0.0, 0.2], "a", -1)
        assert knn.threshold == pytest.approx(0.812)

    def test_passive_acceptance_does_not_move_it(self):
        knn = AdaptedKNN(n_features=2)
        knn.add([0.0, 0.0], "a", 1)
        knn.add([1.0, 1.0], "a", 0)  # Δ* = 0 < 0.8 but r = 0
        knn.add([0.0, 0.0], "a", 0)  # Δ* = 1 > 0.8 but r = 0
        assert knn.threshold == 0.8

    def test_no_move_when_the_rule_does_not_apply(self):
        knn = AdaptedKNN(n_features=2)
        knn.add([0.0, 0.0], "a", 1)
        knn.add([0.1, 0.0], "a", 1)  # r > 0 but Δ* = 0.995 >= t
        knn.add([1.0, 1.0], "a", -1)  # r < 0 but Δ* = 1 − (0.81 + 1)/2 = 0.095 <= t
        assert knn.threshold == 0.8

    def test_delta_star_uses_only_the_same_label_and_the_instances_before(self):
        knn = AdaptedKNN(n_features=2)
        knn.add([0.0, 0.0], "a", 1)
        knn.add([1.0, 0.0], "b", 1)
        # For a: Δ* against [0,0] only (b's identical state is another label): 0.5 -> 0.77.
        knn.add([1.0, 0.0], "a", 1)
        assert knn.threshold == pytest.approx(0.77)


class TestInput:
    @pytest.mark.parametrize(
        "state", [[0.1], [0.1, 0.2, 0.3], [1.5, 0.0], [-0.1, 0], [math.inf, 0]]
    )
    def test_a_state_of_the_wrong_shape_or_range_is_refused(self, state):
        knn = AdaptedKNN(n_features=2)
        with pytest.raises(ValueError):
            knn.add(state, "a", 1)
        with pytest.raises(ValueError):
            knn.suggest(state)
        assert len(knn) == 0

    @pytest.mark.parametrize("reward", [2, -1.5, math.nan, math.inf])
    def test_a_reward_outside_algorithm_1_is_refused(self, reward):
        knn = AdaptedKNN(n_features=2)
        with pytest.raises(ValueError, match="reward"):
            knn.add([0.0, 0.0], "a", reward)
        assert len(knn) == 0


class TestStorage:
    def test_capacity_doubles_instead_of_growing_per_insert(self):
        knn = AdaptedKNN(n_features=4)
        sizes = []
        for i in range(300):
            knn.add([i / 300] * 4, "a", 1)
            sizes.append(knn.nbytes)
        assert len(set(sizes)) == 4  # 64 -> 128 -> 256 -> 512 rows: three growths in 300 adds
        assert sizes[63] < sizes[64] == sizes[127] < sizes[128]

    def test_extend_gives_the_same_learner_as_adding_one_by_one(self):
        rng = np.random.default_rng(7)
        states = rng.random((1500, 6))
        states[rng.random(states.shape) < 0.03] = np.nan
        states[900] = states[400]  # an exact duplicate
        labels = [f"L{i}" for i in rng.integers(0, 5, len(states))]
        rewards = rng.choice([-1, 0, 1], len(states)).tolist()
        one_by_one, bulk = AdaptedKNN(6), AdaptedKNN(6)
        for s, label, r in zip(states, labels, rewards, strict=True):
            one_by_one.add(s, label, r)
        bulk.extend(states, labels, rewards)
        assert bulk.threshold == one_by_one.threshold
        for query in rng.random((50, 6)):
            assert bulk.explain(query) == one_by_one.explain(query)


class TestRestore:
    def test_a_restored_snapshot_decides_like_the_learner_it_was_taken_from(self):
        rng = np.random.default_rng(5)
        states = rng.random((600, 8))
        labels = [f"L{i}" for i in rng.integers(0, 4, 600)]
        rewards = rng.choice([-1, 0, 1], 600).tolist()
        live = AdaptedKNN(8)
        live.extend(states, labels, rewards)
        restored = AdaptedKNN.restore(states, labels, rewards, threshold=live.threshold)
        assert restored.threshold == live.threshold
        for query in rng.random((30, 8)):
            assert restored.explain(query) == live.explain(query)


class TestAgainstTheLiteralAlgorithm:
    def test_the_vectorised_learner_agrees_with_the_literal_loop(self):
        rng = np.random.default_rng(3)
        fast, literal = AdaptedKNN(20), LiteralKNN(20)
        for _ in range(800):
            # The store keeps float32 values; give the literal loop the same ones.
            state = rng.random(20).astype(np.float32).tolist()
            label = f"L{rng.integers(0, 12)}"
            reward = int(rng.choice([-1, 0, 1]))
            fast.add(state, label, reward)
            literal.add(state, label, reward)
        assert fast.threshold == pytest.approx(literal.threshold, abs=1e-12)
        for query in rng.random((100, 20)).astype(np.float32).tolist():
            expected = literal.expected_rewards(query)
            got = fast.expected_rewards(query)
            assert list(got) == list(expected)
            assert got == pytest.approx(expected, abs=1e-12)
            assert fast.suggest(query) == literal.suggest(query)


class TestForget:
    def test_the_newest_instance_is_taken_back_with_its_threshold_move(self):
        knn = AdaptedKNN(n_features=2)
        knn.add([0.0, 0.0], "a", 1)
        knn.add([1.0, 0.0], "a", 1)  # t: 0.8 -> 0.77
        assert knn.forget_last("a") is True
        assert knn.threshold == 0.8
        assert len(knn) == 1
        assert knn.expected_rewards([1.0, 0.0]) == {"a": pytest.approx(0.5)}  # only [0,0] left

    def test_only_the_newest_can_be_taken_back(self):
        knn = AdaptedKNN(n_features=2)
        knn.add([0.0, 0.0], "a", 1)
        knn.add([0.5, 0.5], "b", 1)
        assert knn.forget_last("a") is False
        assert len(knn) == 2
