"""PreferenceQ and the feedback of paper 002 (Eqs. 3-6), with numbers worked by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.learning.preferences import (
    PreferenceQ,
    UnknownActivity,
    combined_reward,
    implicit_reward,
    less_visited_bonus,
    typical_time,
)

ACTS = ["animals", "noise", "cooking"]


class TestUpdateRule:
    def test_every_q_value_starts_at_five(self) -> None:
        assert PreferenceQ(ACTS).q == {"animals": 5.0, "noise": 5.0, "cooking": 5.0}

    def test_eq_3_with_alpha_one_half(self) -> None:
        learner = PreferenceQ(ACTS)
        # 5 + 0.5 (1 - 5) = 3; 3 + 0.5 (4 - 3) = 3.5; 3.5 + 0.5 (0 - 3.5) = 1.75
        assert learner.update("noise", 1) == 3.0
        assert learner.update("noise", 4) == 3.5
        assert learner.update("noise", 0) == 1.75
        assert learner.q == {"animals": 5.0, "noise": 1.75, "cooking": 5.0}
        assert learner.updates == {"animals": 0, "noise": 3, "cooking": 0}

    def test_another_step_size(self) -> None:
        learner = PreferenceQ(ACTS, alpha=0.25, initial=2.0)
        assert learner.update("animals", 4.0) == 2.5  # 2 + 0.25 (4 - 2)

    @pytest.mark.parametrize("reward", [-0.5, 5.5, math.nan, math.inf, None, "3", True])
    def test_rewards_outside_zero_to_five_are_refused(self, reward: object) -> None:
        learner = PreferenceQ(ACTS)
        with pytest.raises(ValueError):
            learner.update("animals", reward)  # type: ignore[arg-type]
        assert learner.q["animals"] == 5.0
        assert learner.updates["animals"] == 0

    def test_an_unknown_activity_is_refused(self) -> None:
        with pytest.raises(UnknownActivity):
            PreferenceQ(ACTS).update("opera", 3)
        with pytest.raises(ValueError):
            PreferenceQ(ACTS).update("opera", 3)


class TestBoltzmann:
    def test_equal_q_values_give_equal_chances(self) -> None:
        assert PreferenceQ(ACTS).boltzmann() == pytest.approx(dict.fromkeys(ACTS, 1 / 3))

    def test_softmax_of_q_over_temperature(self) -> None:
        learner = PreferenceQ(ACTS)
        learner.update("noise", 0)  # Q = 2.5
        # e^(5/5) = e, e^(2.5/5) = e^0.5; p(animals) = 2.7182818 / 7.0852819 = 0.3836517
        # p(noise) = 1.6487213 / 7.0852819 = 0.2326965
        p = learner.boltzmann(temperature=5.0)
        assert p["animals"] == pytest.approx(0.3836517, abs=1e-7)
        assert p["cooking"] == pytest.approx(0.3836517, abs=1e-7)
        assert p["noise"] == pytest.approx(0.2326965, abs=1e-7)

    def test_a_lower_temperature_is_greedier(self) -> None:
        learner = PreferenceQ(ACTS)
        learner.update("noise", 0)
        assert learner.boltzmann(1.0)["noise"] < learner.boltzmann(5.0)["noise"]

    def test_temperature_must_be_positive(self) -> None:
        with pytest.raises(ValueError):
            PreferenceQ(ACTS).boltzmann(0.0)


class TestLessVisitedBonus:
    def test_unvisited_activities_weigh_double(self) -> None:
        # weights: 0.5 * (1 + 1/1) = 1.0, 0.5 * (1 + 1/4) = 0.625; total 1.625
        p = less_visited_bonus({"a": 0.5, "b": 0.5}, {"a": 0, "b": 3})
        assert p == pytest.approx({"a": 1.0 / 1.625, "b": 0.625 / 1.625})

    def test_no_bonus_leaves_the_distribution_unchanged(self) -> None:
        assert less_visited_bonus({"a": 0.2, "b": 0.8}, {"a": 9}, bonus=0.0) == pytest.approx(
            {"a": 0.2, "b": 0.8}
        )

    def test_the_robot_draws_from_the_bonus_distribution(self) -> None:
        learner = PreferenceQ(["a", "b"])
        for _ in range(3):
            learner.update("b", 5)
        assert learner.selection() == pytest.approx({"a": 1.0 / 1.625, "b": 0.625 / 1.625})
        rng = np.random.default_rng(0)
        draws = [learner.choose(rng) for _ in range(4000)]
        assert draws.count("a") / 4000 == pytest.approx(1.0 / 1.625, abs=0.03)


class TestFeedback:
    @pytest.mark.parametrize(
        ("us", "ar", "et", "expected"),
        [
            (True, True, True, 5.0),
            (True, True, False, 4.0),
            (False, True, True, 3.0),
            (True, False, False, 2.0),
            (False, False, True, 1.0),
            (False, False, False, 0.0),
        ],
    )
    def test_eq_5(self, us: bool, ar: bool, et: bool, expected: float) -> None:
        assert implicit_reward(us, ar, et) == expected

    def test_eq_6_averages_when_the_user_was_asked(self) -> None:
        assert combined_reward(3.0, 4) == 3.5
        assert combined_reward(5.0, 0) == 2.5

    def test_eq_6_is_the_implicit_reward_when_not_asked(self) -> None:
        assert combined_reward(3.0) == 3.0
        assert combined_reward(3.0, None) == 3.0

    @pytest.mark.parametrize(("implicit", "explicit"), [(6.0, None), (3.0, 7), (3.0, -1)])
    def test_combined_rewards_stay_within_zero_to_five(
        self, implicit: float, explicit: int | None
    ) -> None:
        with pytest.raises(ValueError):
            combined_reward(implicit, explicit)


class TestExecutionTime:
    def test_within_one_standard_deviation_of_the_mean(self) -> None:
        history = [150.0, 170.0, 190.0, 210.0]  # mu = 180, population sigma = sqrt(500) = 22.36
        assert typical_time(180.0, history)
        assert typical_time(202.3, history)
        assert not typical_time(202.4, history)
        assert not typical_time(157.0, history)

    def test_too_little_history_counts_as_typical(self) -> None:
        assert typical_time(10.0, [])
        assert typical_time(10.0, [180.0])
