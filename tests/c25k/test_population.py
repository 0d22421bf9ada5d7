"""Issue 32: drawn instructors (the population), the paper's protocol, and their spread."""

from __future__ import annotations

from dataclasses import replace
from typing import ClassVar

import pytest

from app.scenarios.c25k.actions import PAIRINGS
from app.scenarios.c25k.simulation import population as drawn
from app.scenarios.c25k.simulation.cohort import (
    ROWS,
    _weeks,
    figures,
    never_acts,
    spread,
    summary,
)
from app.scenarios.c25k.simulation.expert import Rule, ScriptedInstructor
from app.scenarios.c25k.simulation.run import plan
from app.scenarios.c25k.state import C25K_SCHEMA
from app.sessions.kinds import Condition

H, S, A = Condition.HEURISTIC, Condition.SUPERVISED, Condition.AUTONOMOUS


def state(**values: float | None) -> tuple[float | None, ...]:
    base: dict[str, float | None] = dict.fromkeys(C25K_SCHEMA.names, 0.5)
    base["time_since_last_action"] = 1.0
    base.update(values)
    return tuple(base[n] for n in C25K_SCHEMA.names)


class TestTheGenerator:
    def test_the_same_seed_draws_the_same_population_and_another_seed_another(self) -> None:
        assert drawn.population(12, seed=3) == drawn.population(12, seed=3)
        assert drawn.draw(5, seed=3) == drawn.population(12, seed=3)[5]  # alone or in a crowd
        assert drawn.population(12, seed=3) != drawn.population(12, seed=4)

    def test_every_feature_family_is_drawn_across_a_population(self) -> None:
        read = set().union(*(drawn.families(i) for i in drawn.population(30, seed=1)))
        assert read == set(drawn.FAMILIES)
        features = {n for i in drawn.population(30, seed=1) for r in i.policy.rules for n in r.when}
        # time_since_last_action is every instructor's gap, not a rule's
        assert features == set(C25K_SCHEMA.names) - {"time_since_last_action"}

    def test_rules_gaps_and_the_ways_it_is_not_a_rule_file_are_in_range(self) -> None:
        people = drawn.population(60, seed=2)
        assert {len(i.policy.rules) for i in people} == set(range(2, 8))
        assert all(15 <= i.policy.min_gap_s <= 90 for i in people)
        assert all(abs(i.drift_per_week) <= 0.15 for i in people)
        assert all(0 <= i.off_rule_per_min <= 0.07 for i in people)
        assert {i.change for i in people} == {None, "dropped", "added"}
        for i in people:
            assert all(r.do in PAIRINGS and r.do[0] not in ("run", "walk") for r in i.policy.rules)
            low, high = i.policy.reaction_s
            assert 0.5 <= low < high

    def test_the_gap_drifts_by_the_week_and_a_rule_goes_or_comes_after_week_2(self) -> None:
        base = drawn.draw(0, seed=1)
        rules = (Rule({}, ("time", "positive")), Rule({}, ("reward", "positive")))
        dropping = replace(
            base,
            policy=replace(base.policy, rules=rules, min_gap_s=40.0),
            drift_per_week=0.1,
            change="dropped",
        )
        assert dropping.for_week(1).min_gap_s == 40.0
        assert dropping.for_week(3).min_gap_s == pytest.approx(40 * 1.1**2, abs=0.05)  # 48.4
        assert dropping.for_week(2).rules == rules and dropping.for_week(3).rules == rules[:1]
        adding = replace(dropping, change="added", drift_per_week=0.0)
        assert adding.for_week(2).rules == rules[:1] and adding.for_week(3).rules == rules

    def test_one_whose_gap_is_over_the_states_60_s_in_every_week_run_never_acts(self) -> None:
        base = drawn.draw(0, seed=1)
        still = replace(base, policy=replace(base.policy, min_gap_s=75.0), drift_per_week=0.0)
        # time_since_last_action stops at 1 (60 s): 75 s never passes, nor 65 s (75 read 10 s
        # short), at the tablet or in the seat.
        assert never_acts(still, 9)
        # 65 s read 10 s short is 55 s: the seat's moments exist (metrics), so it is run.
        assert not never_acts(replace(still, policy=replace(still.policy, min_gap_s=65.0)), 1)
        # 75 s drifting 15 % down a week is 63.75 s in week 2 (53.75 s read short): inert in a
        # run of week 1 only, not in one that reaches week 2.
        easing = replace(still, drift_per_week=-0.15)
        assert never_acts(easing, 1) and not never_acts(easing, 2)
        # Four sessions then one alone: five runs, the last run 2 of week 2.
        options = {"sessions": 4, "autonomous": 1, "condition": S}
        assert _weeks(options) == 2 and _weeks({**options, "autonomous": 0}) == 2
        assert _weeks({**options, "sessions": 2}) == 1

    def test_those_that_never_act_are_counted_apart_with_no_figures(self) -> None:
        lines = [{key: None for key, _, _ in ROWS} | {"rate_vs_seat": None, "never_acts": True}]
        lines.append({key: 1.0 for key, _, _ in ROWS})
        result = summary(lines)
        assert result["never_act"] == 1 and result["instructors"] == 2
        assert result["precision"]["n"] == 1


class TestOffRuleInitiatives:
    def test_an_instructor_without_them_initiates_what_its_rules_want(self) -> None:
        policy = drawn.draw(0, seed=1).policy
        plain = ScriptedInstructor(policy, seed=4)
        quiet = state(task_action_type=0.0, session_progress=0.0, motivation=1.0)
        for _ in range(1000):
            assert plain.initiate(quiet, every_s=0.5) == policy.wanted(quiet)

    def test_now_and_then_it_does_something_off_every_rule_after_its_gap(self) -> None:
        never = replace(drawn.draw(0, seed=1).policy, rules=(), min_gap_s=30.0)
        off = ScriptedInstructor(never, seed=4, off_rule_per_min=0.06, off_rule=drawn.SOCIAL)
        idle = state(time_since_last_action=1.0)
        # 0.06 a minute, asked every 0.5 s: 0.0005 a tick; 200,000 ticks give about 100
        taken = [off.initiate(idle, every_s=0.5) for _ in range(200_000)]
        done = [t for t in taken if t is not None]
        assert 70 <= len(done) <= 130 and set(done) <= set(drawn.SOCIAL)
        soon = state(time_since_last_action=20 / 60)  # within its 30 s gap: nothing
        assert all(off.initiate(soon, every_s=0.5) is None for _ in range(20_000))


class TestThePapersProtocol:
    def test_table_iv_alternates_then_teaches_then_runs_alone_with_the_heuristic_between(self):
        even = plan("paper", 0, sessions=5, autonomous=4, condition=S)
        assert even == [H, S, H, S, H, S, H, S, S, A, A, H, A, A]  # Table IV, S# 1-9, 23-27
        odd = plan("paper", 1, sessions=5, autonomous=4, condition=S)
        assert odd[:8] == [S, H] * 4 and odd[8:] == even[8:]  # counterbalanced
        assert even.count(S) == 5

    def test_the_default_protocol_is_as_before(self) -> None:
        assert plan("default", 3, sessions=2, autonomous=1, condition=S) == [S, S, A]

    def test_an_unknown_protocol_is_named(self) -> None:
        with pytest.raises(ValueError, match="no protocol 'wizard'; known: default, paper"):
            plan("wizard", 0, sessions=1, autonomous=0, condition=S)


class TestTheSpread:
    def test_figures_against_the_seat(self) -> None:
        learner = {
            "learner": "tree",
            "precision": 0.8,
            "recall": 0.6,
            "last_acceptance": 0.45,
            "autonomous_per_min": 1.2,
            "autonomous_distribution": {"time/positive": 1.0},
        }
        seat = learner | {
            "learner": "expert",
            "precision": 1.0,
            "recall": 0.7,
            "last_acceptance": 0.5,
            "autonomous_per_min": 1.0,
        }
        line = figures(learner, seat)
        assert line["recall_minus_seat"] == pytest.approx(-0.1)
        assert line["rate_vs_seat"] == 1.2 and line["acceptance_vs_seat"] == 0.9

    def test_median_tenth_percentile_and_worst(self) -> None:
        # Eleven values 0.0, 0.1, ... 1.0: the median 0.5, the 10th percentile the rank
        # int(0.1 x 10) = 1, 0.1; the worst the lowest.
        values = [k / 10 for k in range(11)]
        assert spread(values) == {"median": 0.5, "p10": 0.1, "worst": 0.0, "n": 11}
        # Rates: the worst is the farthest from the seat's, above or below.
        assert spread([0.9, 1.05, 1.3, None], worst="far")["worst"] == 1.3
        assert spread([None])["median"] is None

    def test_rates_within_fifteen_percent_are_counted(self) -> None:
        lines = [
            {key: 1.0 for key, _, _ in ROWS} | {"rate_vs_seat": r}
            for r in (0.85, 1.15, 1.16, 0.7, None)
        ]
        result = summary(lines)
        assert result["rate_within_15_percent"] == 2 and result["rates_compared"] == 4
        assert result["instructors"] == 5


def fake_run(*, classifier: str, out, **options) -> dict:
    """A run's summary as `row` reads it, different per learner (module level: it is pickled)."""
    per_min = {"tree": 1.2, "expert": 1.0, "knn": 2.0}[classifier]
    timing = {
        "expert_moments_met_within_10_s": 0.5,
        "expert_moments": 4,
        "within_10_s": 0.75,
        "actions": 8,
        "precision": 0.6,
        "recall": 0.5,
    }
    return {
        "learner": classifier,
        "expert_actions_per_minute": 0.5,
        "rates": {"autonomous_actions_per_minute": per_min},
        "timing": timing,
        "distribution_divergence": 0.01,
        "personalisation_p": 0.5,
        "acceptance_by_round": [0.4, 0.6],
        "autonomous_distribution": {"time/positive": 1.0},
        "out": str(out),
        "seed": options["seed"],
    }


def test_compare_in_processes_gives_the_rows_it_gives_in_one(tmp_path) -> None:
    from app.scenarios.c25k.simulation.compare import compare

    learners = ["knn", "tree", "expert"]
    alone, text = compare(learners, out=tmp_path, run=fake_run, seed=3)
    together, text2 = compare(learners, out=tmp_path, run=fake_run, jobs=2, seed=3)
    assert together == alone and text2 == text
    assert [r["learner"] for r in together] == learners  # in the order asked
    assert [r["rate_vs_seat"] for r in together] == [2.0, 1.2, 1.0]


class TestTheSeatReadBack:
    """`--reuse-seat`: the seat reads no learner, so tuning one need not run its ceiling twice;
    but a seat run with other options is not this run's and is run again."""

    OPTIONS: ClassVar[dict[str, object]] = {
        "condition": Condition.SUPERVISED,
        "seed": 0,
        "min_interval_s": None,
        "without": frozenset(),
        "participants_n": 2,
        "sessions": 3,
        "autonomous": 1,
        "protocol": "default",
    }
    SUMMARY: ClassVar[dict[str, object]] = {
        "learner": "expert",
        "expert": "p7-03",
        "seed": 0,
        "participants": 2,
        "sessions_per_participant": 3,
        "autonomous_per_participant": 1,
        "condition": "supervised",
        "min_interval_s": 10.0,  # EngineSettings' default, which `None` asks for
        "features_removed": [],
    }

    def test_a_seat_run_with_the_same_options_is_read_back(self) -> None:
        from app.scenarios.c25k.simulation.cohort import reusable

        assert reusable(dict(self.SUMMARY), dict(self.OPTIONS), instructor="p7-03")

    @pytest.mark.parametrize(
        ("key", "value"),
        [
            ("expert", "p7-04"),
            ("learner", "tree"),
            ("seed", 1),
            ("participants", 3),
            ("sessions_per_participant", 10),
            ("autonomous_per_participant", 3),
            ("min_interval_s", 0.0),
            ("features_removed", ["lip_pull"]),
            ("protocol", "paper"),
        ],
    )
    def test_any_other_option_runs_it_again(self, key: str, value: object) -> None:
        from app.scenarios.c25k.simulation.cohort import reusable

        assert not reusable({**self.SUMMARY, key: value}, dict(self.OPTIONS), instructor="p7-03")
