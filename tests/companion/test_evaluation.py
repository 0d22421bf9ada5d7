"""Paper 002's evaluation measures, against values worked by hand and the paper's own data."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from app import cli
from app.kit.exact import SPEARMAN_EXACT, SPEARMAN_T, spearman
from app.research.imports import Refused, read_ratings
from app.scenarios.companion.evaluation import Rated, evaluate, rmse, user_scores
from app.scenarios.companion.simulation import compare

# Table 4 of paper 002 (its appendix), the photos columns typed row by row: user id, condition
# (C1 explicit, C2 implicit, C3 combined), then survey ("Real") and Q ("Pred") per activity.
PHOTOS = Path(__file__).parents[1] / "research" / "data" / "paper002_photos.csv"
PHOTOS_WIDE = PHOTOS.with_name("paper002_photos_wide.tsv")  # as the appendix prints it
COMMAND = (sys.executable, "-m", "app.cli", "companion", "evaluate")


class TestMeasures:
    def test_rmse(self) -> None:
        # errors 1, -1, 2, 0: sqrt((1 + 1 + 4 + 0) / 4) = sqrt(1.5) = 1.2247449
        assert rmse([3, 4, 5, 1], [2, 5, 3, 1]) == pytest.approx(1.2247449)

    def test_spearman_of_a_monotone_relation_is_one(self) -> None:
        assert spearman([1, 2, 3, 4], [1.5, 2.0, 4.9, 5.0]).rho == pytest.approx(1.0)

    def test_spearman_by_hand_with_its_exact_p(self) -> None:
        # ranks x: 1 2 3 4 5; y = [2, 1, 4, 3, 5] ranks 2 1 4 3 5; d^2 = 1+1+1+1+0 = 4
        # rho = 1 - 6 * 4 / (5 * (25 - 1)) = 1 - 24 / 120 = 0.8. Of the 5! = 120 pairings,
        # rho >= 0.8 means sum d^2 <= 4: the identity (0), the 4 adjacent swaps (2) and the 3
        # pairs of disjoint adjacent swaps (4): 8; by symmetry 8 more have rho <= -0.8.
        # Exact two-sided p = 16 / 120; the t approximation would say 0.104.
        found = spearman([1, 2, 3, 4, 5], [2, 1, 4, 3, 5])
        assert found.rho == pytest.approx(0.8)
        assert found.p_value == pytest.approx(16 / 120)
        assert found.method == SPEARMAN_EXACT

    def test_ten_points_and_more_use_the_t_approximation(self) -> None:
        # rho = 1 on 10 points: t infinite, p = 0
        found = spearman(list(range(10)), list(range(10)))
        assert found.method == SPEARMAN_T and found.p_value == pytest.approx(0.0)

    def test_a_constant_side_has_no_correlation(self) -> None:
        found = spearman([1, 2, 3], [5, 5, 5])
        assert (found.rho, found.p_value) == (None, None)
        assert found.method.startswith("none")

    def test_user_scores_cover_all_and_each_category(self) -> None:
        survey = {"animals": 5, "sad": 0, "noise": 1, "latin": 4}
        q = {"animals": 4.5, "sad": 1.0, "noise": 2.0, "latin": 4.0}
        scores = user_scores(survey, q)
        assert set(scores) == {"all", "photos", "videos", "music"}
        # all: errors .5, -1, -1, 0: sqrt(2.25 / 4) = 0.75
        assert scores["all"]["rmse"] == pytest.approx(0.75)
        assert scores["all"]["n"] == 4
        assert scores["photos"]["rmse"] == pytest.approx(math.sqrt((0.25 + 1) / 2))
        assert scores["videos"]["rmse"] is None

    def test_a_category_nobody_rated_says_no_ratings(self) -> None:
        # Issue 34: not "none: exact permutation test ... needs 3 points" for zero points.
        scores = user_scores(
            {"animals": 5, "sad": 0, "noise": 1}, {"animals": 4, "sad": 1, "noise": 2}
        )
        assert scores["videos"] == {
            "rmse": None,
            "spearman": None,
            "spearman_p": None,
            "spearman_method": "none: no ratings",
            "n": 0,
        }
        assert scores["music"]["spearman_method"].startswith("none: exact")  # one point: too few


class TestPooledAgainstPerUser:
    def test_two_users_by_hand(self) -> None:
        # a: survey 1, 2, 3 / Q 1, 2, 3 (errors 0, rho 1); b: survey 1, 2, 3 / Q 3, 3, 3 + 0
        # (errors 2, 1, 0). Pooled RMSE = sqrt((0 + 0 + 0 + 4 + 1 + 0) / 6) = sqrt(5/6);
        # per user: (0 + sqrt(5/3)) / 2. b's Q is constant: no rho, so the per-user mean of rho
        # is a's alone (1.0), from 1 of the 2 users.
        survey = {"animals": 1, "landscapes": 2, "monuments": 3}
        users = [
            Rated("a", "C1", survey, {"animals": 1, "landscapes": 2, "monuments": 3}),
            Rated("b", "C1", survey, {"animals": 3, "landscapes": 3, "monuments": 3}),
        ]
        report = evaluate(users)
        assert report["pooled"]["C1"]["photos"]["rmse"] == pytest.approx(math.sqrt(5 / 6))
        assert report["pooled"]["C1"]["photos"]["n"] == 6
        mean = report["per_user"]["C1"]["photos"]
        assert mean["rmse"] == pytest.approx(math.sqrt(5 / 3) / 2)
        assert (mean["spearman"], mean["n"], mean["spearman_users"]) == (1.0, 2, 1)
        assert report["pooled"]["C1"]["videos"]["rmse"] is None
        assert "paper 002" in report["methods"]["pooled"]

    def test_conditions_are_compared_with_named_tests(self) -> None:
        names = ("animals", "sad", "latin")
        users = [
            Rated(
                f"u{n}",
                c,
                {"animals": 5, "sad": 0, "latin": 3},
                dict(zip(names, q, strict=True)),
                u,
                s,
            )
            for n, (c, q, u, s) in enumerate(
                [
                    ("explicit", (5, 1, 3), {"animals": 3}, 1300.0),
                    ("explicit", (4, 0, 3), {"animals": 2}, 1250.0),
                    ("implicit", (5, 5, 5), {"sad": 4}, 1280.0),
                    ("implicit", (3, 4, 5), {"sad": 1}, 1210.0),
                ]
            )
        ]
        report = evaluate(users)
        assert (
            report["pooled"]["explicit"]["all"]["rmse"]
            < report["pooled"]["implicit"]["all"]["rmse"]
        )
        anova = report["tests"]["engagement_anova"]
        assert 0 <= anova["p"] <= 1 and "ANOVA" in anova["method"]
        assert anova["mean_seconds"] == {"explicit": 1275.0, "implicit": 1245.0}
        assert set(report["tests"]["updates_kruskal"]) == {"photos", "videos", "music"}
        assert report["users"] == {"explicit": 2, "implicit": 2}


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """Table 4 through `insitu companion evaluate`, as a researcher would run it."""
    out = tmp_path_factory.mktemp("evaluate") / "photos.json"
    done = subprocess.run(
        [*COMMAND, "--ratings", str(PHOTOS), "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    written = json.loads(out.read_text())
    assert json.loads(done.stdout) == written
    return written


class TestPaperAppendix:
    """Done when: Table 4 of the appendix gives the paper's photos row, pooled."""

    def test_pooled_is_the_papers_table_3_and_figure_5(self, report: dict) -> None:
        # Table 3, photos: 0.826 / 0.462 / 0.850; the issue's recomputation of RMSE from the
        # same data 0.855 / 1.246 / 0.640 (the paper prints 0.86 / 1.28 / 0.64).
        for condition, rho, error in [
            ("C1", 0.826, 0.855),
            ("C2", 0.462, 1.246),
            ("C3", 0.850, 0.640),
        ]:
            photos = report["pooled"][condition]["photos"]
            assert photos["spearman"] == pytest.approx(rho, abs=5e-4)
            assert photos["rmse"] == pytest.approx(error, abs=0.01)
            assert photos["n"] == 32  # 8 users x 4 photo activities
            assert photos["spearman_method"] == SPEARMAN_T  # 32 points
        # Table 3 marks all three p <= 0.01 (bilateral)
        assert all(report["pooled"][c]["photos"]["spearman_p"] <= 0.01 for c in report["pooled"])

    def test_per_user_means_differ_as_the_issue_says(self, report: dict) -> None:
        for condition, rho, error in [
            ("C1", 0.788, 0.715),
            ("C2", 0.693, 1.105),
            ("C3", 0.865, 0.547),
        ]:
            photos = report["per_user"][condition]["photos"]
            assert photos["spearman"] == pytest.approx(rho, abs=5e-4)
            assert photos["rmse"] == pytest.approx(error, abs=5e-4)
            assert photos["spearman_users"] == 8

    def test_without_times_there_is_no_engagement_test(self, report: dict) -> None:
        assert report["tests"]["engagement_anova"] is None

    def test_the_appendix_as_published_gives_the_same(
        self, report: dict, tmp_path: Path, capsys: pytest.CaptureFixture[str]
    ) -> None:
        """Issue 34, item 9: Table 4 in its wide form (a row per user, tab separated, `Id`,
        `Cond` 1-3, `Photos_<Cat>_Real|Pred`, decimal commas) through the same command, run in
        this process (the `report` fixture runs it as its own)."""
        out = tmp_path / "wide.json"
        assert cli.main([*COMMAND[3:], "--ratings", str(PHOTOS_WIDE), "--json", str(out)]) == 0
        assert json.loads(out.read_text()) == report
        assert json.loads(capsys.readouterr().out) == report


class TestRatingsFile:
    def test_bad_rows_are_refused_by_line_number(self) -> None:
        text = [
            "user,condition,activity,survey,q,notes\n",
            "1,C1,animals,3,4.04,ignored\n",
            "1,C1,dragons,3,4.0,\n",  # line 3: not an activity
            "1,C1,sad,7,1.4,\n",  # line 4: survey past 5
            "1,C2,landscapes,4,3.5,\n",  # line 5: user 1 is in C1
            "1,C1,animals,3,4.0,\n",  # line 6: animals again
            "2,C1,sad,1,nan,\n",  # line 7: not a number in range
        ]
        with pytest.raises(Refused) as refused:
            read_ratings(text)
        assert [line for line, _ in refused.value.problems] == [3, 4, 5, 6, 7]
        assert "dragons" in refused.value.problems[0][1]

    def test_a_missing_column_refuses_the_header(self) -> None:
        with pytest.raises(Refused) as refused:
            read_ratings(["user,condition,activity,survey\n", "1,C1,animals,3\n"])
        assert refused.value.problems == [(1, "missing columns: q")]

    def test_the_command_refuses_with_the_lines(
        self, tmp_path: Path, capsys: pytest.CaptureFixture[str]
    ) -> None:
        bad = tmp_path / "bad.csv"
        bad.write_text("user,condition,activity,survey,q\n1,C1,animals,six,4\n")
        assert cli.main([*COMMAND[3:], "--ratings", str(bad)]) == 2  # in this process
        assert "line 2:" in capsys.readouterr().err


class TestSimulation:
    def test_explicit_feedback_tracks_the_survey_better_than_implicit(self) -> None:
        report = compare(users=4, sessions=3, seed=1)
        pooled = report["pooled"]
        assert set(pooled) == {"explicit", "implicit", "combined"}
        assert pooled["explicit"]["all"]["rmse"] < pooled["implicit"]["all"]["rmse"]
        assert report["users"] == {"explicit": 4, "implicit": 4, "combined": 4}
        assert report["tests"]["engagement_anova"]["method"].startswith("one-way ANOVA")
