"""Thompson sampling over each person's best category (issue 25), its numbers worked by hand."""

from __future__ import annotations

import math

import pytest

from app.learning.thompson import Prior, Thompson, population_prior


class TestUpdate:
    def test_one_reward_moves_its_category_by_the_normal_log_likelihood_ratio(self):
        learner = Thompson(4)  # defaults: best 0.6, other 0.45, noise 0.2², shares 1/4
        learner.update(0, 0.9)
        # f(0.9) = (0.6 − 0.45)(2·0.9 − 0.6 − 0.45) / (2·0.04) = 0.15·0.75/0.08 = 1.40625
        assert learner.evidence == pytest.approx([1.40625, 0, 0, 0])
        # P(0 is best) = e^1.40625 / (e^1.40625 + 3) = 4.08077 / 7.08077 = 0.57632
        p = learner.probabilities()
        assert p[0] == pytest.approx(math.exp(1.40625) / (math.exp(1.40625) + 3))
        assert p[1] == p[2] == p[3] == pytest.approx(1 / (math.exp(1.40625) + 3))

    def test_a_reward_halfway_between_best_and_other_says_nothing(self):
        learner = Thompson(4)
        learner.update(2, 0.525)  # (0.6 + 0.45) / 2
        assert learner.probabilities() == pytest.approx([0.25] * 4)

    def test_a_poor_reward_counts_against_its_category(self):
        learner = Thompson(4)
        learner.update(1, 0.0)
        # f(0) = 0.15·(0 − 1.05)/0.08 = −1.96875: P(1) = e^−1.96875 / (e^−1.96875 + 3)
        assert learner.probabilities()[1] == pytest.approx(
            math.exp(-1.96875) / (math.exp(-1.96875) + 3)
        )

    def test_the_shares_of_the_prior_come_first(self):
        prior = Prior(0.6, 0.45, 0.04, (0.4, 0.2, 0.2, 0.2))
        assert Thompson(4, prior=prior).probabilities() == pytest.approx([0.4, 0.2, 0.2, 0.2])

    @pytest.mark.parametrize("reward", [-0.1, 1.5, math.nan, True])
    def test_a_reward_outside_0_1_is_refused(self, reward):
        with pytest.raises(ValueError):
            Thompson(4).update(0, reward)


class TestSeedsAndState:
    def test_the_same_seed_makes_the_same_choices(self):
        def run(seed: int) -> list[int]:
            learner, chosen = Thompson(4, seed=seed), []
            for _ in range(30):
                arm = learner.choose()
                chosen.append(arm)
                learner.update(arm, 0.8 if arm == 2 else 0.3)
            return chosen

        assert run(7) == run(7)
        assert run(7) != run(8)

    def test_a_learner_carries_on_exactly_from_its_saved_state(self):
        learner = Thompson(4, seed=3)
        for arm, reward in [(0, 0.2), (3, 0.9), (3, 0.7)]:
            learner.update(arm, reward)
        learner.choose()
        copy = Thompson.from_state(learner.state())
        assert copy.probabilities() == learner.probabilities()
        assert [copy.choose() for _ in range(10)] == [learner.choose() for _ in range(10)]

    def test_choices_follow_the_posterior(self):
        learner = Thompson(4, seed=1)
        for _ in range(3):
            learner.update(1, 0.9)
        p = learner.probabilities()
        draws = [learner.choose() for _ in range(4000)]
        assert draws.count(1) / 4000 == pytest.approx(p[1], abs=0.03)


class TestPopulationPrior:
    def test_the_defaults_until_three_people_have_been_tutored(self):
        assert population_prior(4, [[(0, 0.8)], [(1, 0.5)]]) == Prior.default(4)

    def test_means_noise_and_shares_from_earlier_people(self):
        people = [
            [(0, 0.8), (0, 0.6), (1, 0.4), (1, 0.2)],  # best: 0 (mean 0.7 against 0.3)
            [(1, 0.9), (1, 0.7), (2, 0.3), (2, 0.5)],  # best: 1 (0.8 against 0.4)
            [(2, 0.6), (2, 0.8), (3, 0.2), (3, 0.4)],  # best: 2 (0.7 against 0.3)
        ]
        prior = population_prior(4, people)
        # best rewards 0.8 0.6 0.9 0.7 0.6 0.8: mean 4.4/6; others 0.4 0.2 0.3 0.5 0.2 0.4: 2/6
        assert prior.best_mean == pytest.approx(4.4 / 6)
        assert prior.other_mean == pytest.approx(2.0 / 6)
        best = [0.8, 0.6, 0.9, 0.7, 0.6, 0.8]
        other = [0.4, 0.2, 0.3, 0.5, 0.2, 0.4]
        residuals = [(r - 4.4 / 6) ** 2 for r in best] + [(r - 2 / 6) ** 2 for r in other]
        assert prior.noise_var == pytest.approx(sum(residuals) / 12)
        # Laplace: (1 + 1) / (3 + 4) for categories 0-2, (0 + 1) / 7 for 3
        assert prior.share == pytest.approx((2 / 7, 2 / 7, 2 / 7, 1 / 7))
        assert prior.people == 3
