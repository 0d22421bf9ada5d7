"""The online MLP: learns a separable policy, refusals push away, seeded and deterministic."""

from __future__ import annotations

import numpy as np
import pytest

from app.learning.mlp import OnlineMLP
from app.learning.registry import make_classifier


def policy(x: np.ndarray) -> str:
    """The expert's rule: challenge the fresh (x0 < 0.5), sympathise with the tired."""
    return "challenging" if x[0] < 0.5 else "sympathetic"


class TestLearning:
    def test_it_learns_a_simple_separable_policy(self):
        rng = np.random.default_rng(0)
        mlp = OnlineMLP(3, seed=0)
        for x in rng.random((600, 3)):
            mlp.add(x, policy(x), 1)
        test = rng.random((300, 3))
        test = test[np.abs(test[:, 0] - 0.5) > 0.05]  # leave out the boundary itself
        predicted = [max(mlp.expected_rewards(x).items(), key=lambda kv: kv[1])[0] for x in test]
        accuracy = np.mean([p == policy(x) for p, x in zip(predicted, test, strict=True)])
        assert accuracy >= 0.95

    def test_refusals_push_the_refused_label_away(self):
        mlp = OnlineMLP(2, seed=1)
        here = np.array([0.2, 0.8])
        for _ in range(20):
            mlp.add(here, "humour", 1)
            mlp.add(np.array([0.9, 0.1]), "praise", 1)
        before = mlp.expected_rewards(here)["humour"]
        for _ in range(20):
            mlp.add(here, "humour", -1)
        after = mlp.expected_rewards(here)["humour"]
        assert before > 0.8
        assert after < before - 0.3

    def test_passive_acceptance_teaches_nothing(self):
        # replay=0: each add steps on its own instance only, so its weight alone shows.
        mlp = OnlineMLP(2, seed=2, replay=0)
        for _ in range(10):
            mlp.add([0.2, 0.2], "a", 1)
            mlp.add([0.8, 0.8], "b", 1)
        before = mlp.expected_rewards([0.2, 0.2])
        for _ in range(10):
            mlp.add([0.2, 0.2], "b", 0)
        assert mlp.expected_rewards([0.2, 0.2]) == before
        mlp.add([0.2, 0.2], "b", 1)
        assert mlp.expected_rewards([0.2, 0.2])["b"] > before["b"]

    def test_suggest_uses_the_threshold_and_never_wait(self):
        mlp = OnlineMLP(2, seed=3, threshold=0.6)
        for _ in range(30):
            mlp.add([0.1, 0.1], "wait", 1)
            mlp.add([0.9, 0.9], "time", 1)
        assert mlp.suggest([0.9, 0.9]) == "time"
        assert mlp.suggest([0.1, 0.1]) is None
        assert mlp.explain([0.1, 0.1]).best == "wait"


class TestDeterminism:
    def test_the_same_seed_and_instances_give_the_same_network(self):
        rng = np.random.default_rng(4)
        data = [(x, policy(x), int(rng.choice([-1, 0, 1]))) for x in rng.random((200, 3))]
        a, b = OnlineMLP(3, seed=9), OnlineMLP(3, seed=9)
        for x, label, r in data:
            a.add(x, label, r)
            b.add(x, label, r)
        assert a.expected_rewards([0.3, 0.3, 0.3]) == b.expected_rewards([0.3, 0.3, 0.3])

    def test_it_is_in_the_registry_by_name(self):
        assert make_classifier("mlp", n_features=4).name == "mlp"
        assert make_classifier("knn", n_features=4).name == "knn"

    @pytest.mark.parametrize("reward", [2.0, float("nan")])
    def test_bad_rewards_are_refused(self, reward):
        with pytest.raises(ValueError):
            OnlineMLP(2).add([0.1, 0.1], "a", reward)
