"""Paper 002's evaluation measures, against values worked by hand."""

from __future__ import annotations

import math

import pytest

from app.scenarios.companion.evaluation import by_condition, rmse, spearman, user_scores
from app.scenarios.companion.simulation import compare


class TestMeasures:
    def test_rmse(self) -> None:
        # errors 1, -1, 2, 0: sqrt((1 + 1 + 4 + 0) / 4) = sqrt(1.5) = 1.2247449
        assert rmse([3, 4, 5, 1], [2, 5, 3, 1]) == pytest.approx(1.2247449)

    def test_spearman_of_a_monotone_relation_is_one(self) -> None:
        rho, _ = spearman([1, 2, 3, 4], [1.5, 2.0, 4.9, 5.0])
        assert rho == pytest.approx(1.0)

    def test_spearman_by_hand(self) -> None:
        # ranks x: 1 2 3 4 5; y = [2, 1, 4, 3, 5] ranks 2 1 4 3 5; d^2 = 1+1+1+1+0 = 4
        # rho = 1 - 6 * 4 / (5 * (25 - 1)) = 1 - 24 / 120 = 0.8
        rho, p = spearman([1, 2, 3, 4, 5], [2, 1, 4, 3, 5])
        assert rho == pytest.approx(0.8)
        assert p is not None and 0 < p < 1

    def test_a_constant_side_has_no_correlation(self) -> None:
        assert spearman([1, 2, 3], [5, 5, 5]) == (None, None)

    def test_user_scores_cover_all_and_each_category(self) -> None:
        survey = {"animals": 5, "sad": 0, "noise": 1, "latin": 4}
        q = {"animals": 4.5, "sad": 1.0, "noise": 2.0, "latin": 4.0}
        scores = user_scores(survey, q)
        assert set(scores) == {"all", "photos", "videos", "music"}
        # all: errors .5, -1, -1, 0: sqrt(2.25 / 4) = 0.75
        assert scores["all"]["rmse"] == pytest.approx(0.75)
        assert scores["photos"]["rmse"] == pytest.approx(math.sqrt((0.25 + 1) / 2))
        assert scores["videos"]["rmse"] is None

    def test_conditions_are_compared(self) -> None:
        users = [
            {
                "condition": c,
                "survey": {"animals": 5, "sad": 0, "latin": 3},
                "q": q,
                "updates": u,
                "seconds": s,
            }
            for c, q, u, s in [
                ("explicit", {"animals": 5, "sad": 1, "latin": 3}, {"animals": 3}, 1300.0),
                ("explicit", {"animals": 4, "sad": 0, "latin": 3}, {"animals": 2}, 1250.0),
                ("implicit", {"animals": 5, "sad": 5, "latin": 5}, {"sad": 4}, 1280.0),
                ("implicit", {"animals": 3, "sad": 4, "latin": 5}, {"sad": 1}, 1210.0),
            ]
        ]
        report = by_condition(users)
        assert (
            report["conditions"]["explicit"]["all"]["rmse"]
            < report["conditions"]["implicit"]["all"]["rmse"]
        )
        assert 0 <= report["engagement_anova"]["p"] <= 1
        assert set(report["updates_kruskal"]) == {"photos", "videos", "music"}


class TestSimulation:
    def test_explicit_feedback_tracks_the_survey_better_than_implicit(self) -> None:
        report = compare(users=4, sessions=3, seed=1)
        conditions = report["conditions"]
        assert set(conditions) == {"explicit", "implicit", "combined"}
        assert conditions["explicit"]["all"]["rmse"] < conditions["implicit"]["all"]["rmse"]
        assert all(c["users"] == 4 for c in conditions.values())
