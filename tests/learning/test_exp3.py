"""Exp3 (paper 001, Algorithm 1): numbers worked from Eqs. 1 and 2 by hand."""

from __future__ import annotations

import json
import math

import pytest

from app.learning.exp3 import Exp3, time_reward


class TestProbabilities:
    def test_equal_weights_give_the_uniform_distribution(self) -> None:
        assert Exp3(k=4, gamma=0.1).probabilities() == pytest.approx([0.25] * 4)

    def test_one_update_follows_eqs_1_and_2(self) -> None:
        learner = Exp3(k=4, gamma=0.1, seed=0)
        learner.update(0, 1.0)
        # x_hat = 1 / 0.25 = 4; w_0 = e^(0.1 * 4 / 4) = e^0.1 = 1.1051709; sum = 4.1051709
        # p_0 = 0.9 * 1.1051709 / 4.1051709 + 0.025 = 0.2672929
        # p_j = 0.9 * 1 / 4.1051709 + 0.025 = 0.2442357
        assert learner.probabilities() == pytest.approx(
            [0.2672929, 0.2442357, 0.2442357, 0.2442357], abs=1e-7
        )

    def test_a_second_update_uses_the_probability_of_its_own_round(self) -> None:
        learner = Exp3(k=4, gamma=0.1)
        learner.update(0, 1.0)
        learner.update(1, 0.5)
        # x_hat = 0.5 / 0.2442357 = 2.0472028; log w_1 = 0.1 * 2.0472028 / 4 = 0.0511801
        # weights e^0.1 = 1.1051709, e^0.0511801 = 1.0525124, 1, 1; sum = 4.1576833
        # p_0 = 0.9 * 1.1051709 / 4.1576833 + 0.025 = 0.2642327
        # p_1 = 0.9 * 1.0525124 / 4.1576833 + 0.025 = 0.2528339
        # p_2 = p_3 = 0.9 / 4.1576833 + 0.025 = 0.2414667
        assert learner.probabilities() == pytest.approx(
            [0.2642327, 0.2528339, 0.2414667, 0.2414667], abs=1e-7
        )

    def test_the_stored_probability_of_an_earlier_choice_can_be_used(self) -> None:
        learner = Exp3(k=4, gamma=0.1)
        learner.update(0, 1.0)
        learner.update(1, 0.5, p=0.25)  # drawn before the first update, at 0.25
        # x_hat = 0.5 / 0.25 = 2; log w_1 = 0.1 * 2 / 4 = 0.05 above the untouched arms
        assert learner.log_weights[1] - learner.log_weights[2] == pytest.approx(0.05)

    def test_a_zero_reward_leaves_the_weights_alone(self) -> None:
        learner = Exp3(k=4, gamma=0.1)
        learner.update(2, 0.0)
        assert learner.probabilities() == pytest.approx([0.25] * 4)
        assert learner.rounds == 1

    def test_probabilities_never_fall_below_gamma_over_k(self) -> None:
        learner = Exp3(k=4, gamma=0.2)
        for _ in range(500):
            learner.update(3, 1.0)
        p = learner.probabilities()
        assert min(p) >= 0.2 / 4
        assert p[3] == pytest.approx(1 - 0.2 + 0.05)


class TestChoice:
    def test_the_same_seed_draws_the_same_arms(self) -> None:
        a, b = Exp3(seed=7), Exp3(seed=7)
        assert [a.choose() for _ in range(50)] == [b.choose() for _ in range(50)]

    def test_draws_follow_the_distribution(self) -> None:
        learner = Exp3(k=4, gamma=0.1, seed=3)
        for _ in range(40):
            learner.update(1, 1.0)
        p = learner.probabilities()
        counts = [0] * 4
        for _ in range(20_000):
            counts[learner.choose()] += 1
        for arm in range(4):
            # four standard deviations of a binomial proportion over 20,000 draws
            sd = math.sqrt(p[arm] * (1 - p[arm]) / 20_000)
            assert abs(counts[arm] / 20_000 - p[arm]) < 4 * sd

    def test_saved_state_carries_on_identically(self) -> None:
        learner = Exp3(k=4, gamma=0.1, seed=11)
        for _ in range(30):
            arm = learner.choose()
            learner.update(arm, 0.8 if arm == 2 else 0.1)
        copy = Exp3.from_state(json.loads(json.dumps(learner.state())))
        assert copy.probabilities() == learner.probabilities()
        assert [copy.choose() for _ in range(20)] == [learner.choose() for _ in range(20)]


class TestBadInput:
    @pytest.mark.parametrize("reward", [-0.01, 1.01, math.nan, math.inf, True, "1"])
    def test_rewards_outside_the_unit_interval_are_refused(self, reward: object) -> None:
        learner = Exp3()
        with pytest.raises(ValueError):
            learner.update(0, reward)  # type: ignore[arg-type]
        assert learner.rounds == 0
        assert learner.probabilities() == pytest.approx([0.25] * 4)

    @pytest.mark.parametrize("arm", [-1, 4, 1.0, None])
    def test_unknown_arms_are_refused(self, arm: object) -> None:
        with pytest.raises(ValueError):
            Exp3(k=4).update(arm, 0.5)  # type: ignore[arg-type]

    @pytest.mark.parametrize("gamma", [-0.1, 1.5, math.nan])
    def test_gamma_must_lie_in_the_unit_interval(self, gamma: float) -> None:
        with pytest.raises(ValueError):
            Exp3(gamma=gamma)


class TestNumericalSafety:
    def test_a_million_rounds_stay_finite_and_normalised(self) -> None:
        learner = Exp3(k=4, gamma=0.1, seed=0)
        for t in range(1_000_000):
            if t % 10 == 0:
                learner.update(1 + (t // 10) % 3, 0.0)
            else:
                learner.update(0, 1.0)
        p = learner.probabilities()
        assert all(math.isfinite(v) for v in p)
        assert math.fsum(p) == pytest.approx(1.0, abs=1e-12)
        assert all(math.isfinite(v) for v in learner.log_weights)
        # arm 0 dominates: its probability tends to 1 - gamma + gamma / K
        assert p[0] == pytest.approx(0.925, abs=1e-9)
        assert learner.rounds == 1_000_000


class TestTimeReward:
    def test_scaled_linearly_to_the_reference_time(self) -> None:
        assert time_reward(0.0, reference_s=120.0) == 1.0
        assert time_reward(30.0, reference_s=120.0) == pytest.approx(0.75)
        assert time_reward(240.0, reference_s=120.0) == 0.0

    @pytest.mark.parametrize("seconds", [-1.0, math.nan, math.inf])
    def test_impossible_times_are_refused(self, seconds: float) -> None:
        with pytest.raises(ValueError):
            time_reward(seconds, reference_s=60.0)
