"""The simulation's parts: expert policies as data, simulated people, the summary's measures."""

from __future__ import annotations

import json
from datetime import UTC, datetime, timedelta
from pathlib import Path
from types import SimpleNamespace

import pytest

from app.kit.statistics import compare_counts, distribution, jensen_shannon
from app.moderation.moderator import Answer, Origin
from app.scenarios.c25k.simulation import expert as experts
from app.scenarios.c25k.simulation.metrics import summarise
from app.scenarios.c25k.simulation.people import make_person
from app.scenarios.c25k.simulation.run import Driver
from app.scenarios.c25k.state import C25K_SCHEMA

NAMES = C25K_SCHEMA.names


def state(**values: float | None) -> tuple[float | None, ...]:
    base: dict[str, float | None] = dict.fromkeys(NAMES, 0.5)
    base["time_since_last_action"] = 1.0
    base.update(values)
    return tuple(base[n] for n in NAMES)


class TestExperts:
    def test_the_shipped_experts_load_and_differ(self) -> None:
        assert {"coach", "cheerleader"} <= set(experts.available())
        coach, cheer = experts.load("coach"), experts.load("cheerleader")
        mid_run = state(task_action_type=1.0, action_progress=0.5, extroversion=0.8)
        assert coach.wanted(mid_run) == ("social", "challenging")
        assert cheer.wanted(mid_run) == ("performance", "positive") or cheer.wanted(
            mid_run
        ) != coach.wanted(mid_run)

    def test_the_coach_treats_people_differently(self) -> None:
        coach = experts.load("coach")
        mid_run = {"task_action_type": 1.0, "action_progress": 0.5}
        assert coach.wanted(state(**mid_run, extroversion=0.8)) == ("social", "challenging")
        assert coach.wanted(state(**mid_run, extroversion=0.3, emotional_stability=0.3)) == (
            "social",
            "sympathetic",
        )
        assert coach.wanted(state(**mid_run, extroversion=0.3, emotional_stability=0.7)) == (
            "time",
            "positive",
        )

    def test_nothing_within_the_minimum_gap(self) -> None:
        coach = experts.load("coach")  # 30 s: time_since_last_action below 0.5
        assert (
            coach.wanted(
                state(task_action_type=1.0, action_progress=0.9, time_since_last_action=0.4)
            )
            is None
        )
        assert coach.wanted(state(task_action_type=1.0, action_progress=0.9)) == (
            "reward",
            "positive",
        )

    def test_a_missing_feature_can_be_a_condition(self) -> None:
        coach = experts.load("coach")
        assert coach.wanted(state(task_action_type=0.5, motivation=None, session_progress=0.3)) == (
            "check_user",
            "sympathetic",
        )
        assert (
            coach.wanted(state(task_action_type=0.5, motivation=1.0, session_progress=0.3)) is None
        )

    def test_a_policy_naming_an_unknown_feature_is_refused(self) -> None:
        data = json.loads((experts.EXPERTS / "coach.json").read_text())
        data["rules"][0]["when"]["pulse"] = [0, 1]
        with pytest.raises(ValueError, match="pulse"):
            experts.ExpertPolicy.from_data(data)

    def test_answers_follow_the_policy(self) -> None:
        quiet = experts.ExpertPolicy.from_data(
            {
                **json.loads((experts.EXPERTS / "coach.json").read_text()),
                "silence": 0,
                "mistakes": 0,
            }
        )
        instructor = experts.ScriptedInstructor(quiet, seed=1)
        mid_run = state(task_action_type=1.0, action_progress=0.5, extroversion=0.8)
        assert (
            instructor.answer(action_type="social", style="challenging", task=False, state=mid_run)
            is Answer.ACCEPT
        )
        assert (
            instructor.answer(action_type="time", style="positive", task=False, state=mid_run)
            is Answer.REFUSE
        )
        assert (
            instructor.answer(action_type="time", style="positive", task=False, state=state())
            is Answer.NOT_NOW
        )
        assert (
            instructor.answer(action_type="run", style="neutral", task=True, state=state())
            is Answer.ACCEPT
        )
        assert 1.0 <= instructor.reaction_s <= 3.0


class TestPeople:
    def test_heart_rate_rises_on_runs_and_recovers_on_walks(self) -> None:
        person = make_person(0, seed=1)
        person.start_session(seed=0)
        for t in range(0, 240, 1):
            run = person.read(float(t), kind="run", elapsed_in_segment=float(t))
        for t in range(240, 480, 1):
            walk = person.read(float(t), kind="walk", elapsed_in_segment=float(t - 240))
        assert run.heart_rate_bpm > person.resting_heart_rate * 1.5
        assert walk.heart_rate_bpm < run.heart_rate_bpm - 15
        assert run.speed_kmh > walk.speed_kmh

    def test_a_challenge_speeds_an_extrovert_and_slows_the_less_stable(self) -> None:
        bold, shy = make_person(0, seed=2), make_person(1, seed=2)
        assert bold.traits["extroversion"] > 0.6 and shy.traits["emotional_stability"] < 0.45
        for person in (bold, shy):
            person.start_session(seed=0)
            person.respond("speed_up", "challenging", now=0.0)
        assert sum(e.speed_kmh for e in bold.effects) > 0 > sum(e.speed_kmh for e in shy.effects)

    def test_fitness_grows_with_completed_runs(self) -> None:
        person = make_person(3, seed=0)
        before = person.fitness
        person.end_session(completed=True)
        assert person.fitness == pytest.approx(min(1.0, before + 0.01))


class TestAnalysis:
    def test_jensen_shannon_by_hand(self) -> None:
        # P = (1, 0), Q = (0, 1): disjoint, 1 bit. P = (.5, .5), Q = (1, 0): M = (.75, .25)
        # KL(P||M) = .5 log2(.5/.75) + .5 log2(.5/.25) = -0.2925 + 0.5 = 0.2075
        # KL(Q||M) = log2(1/.75) = 0.4150; JSD = (0.2075 + 0.4150) / 2 = 0.3113
        assert jensen_shannon({"a": 1.0}, {"b": 1.0}) == pytest.approx(1.0)
        assert jensen_shannon({"a": 0.5, "b": 0.5}, {"a": 1.0}) == pytest.approx(0.3113, abs=1e-4)
        assert jensen_shannon({"a": 0.3, "b": 0.7}, {"a": 0.3, "b": 0.7}) == 0.0

    def test_fisher_exact_on_the_tea_tasting_table(self) -> None:
        # Fisher (1935): 3 of 4 cups right each way; two-sided p = 34/70 = 0.4857
        result = compare_counts({"milk": 3, "tea": 1}, {"milk": 1, "tea": 3})
        assert result.p_value == pytest.approx(34 / 70)
        assert result.method == "Fisher's exact test (2x2)"

    def test_freeman_halton_by_enumeration(self) -> None:
        # 2 x 3 with row sums (2, 2) and column sums (2, 1, 1): four tables, first rows
        # (2,0,0), (0,1,1), (1,1,0), (1,0,1), with P = (2! 2! 2! 1! 1!) / (4! prod cells!) =
        # 1/6, 1/6, 1/3, 1/3. The observed first row (2,0,0) has P = 1/6; two tables are as
        # extreme, so p = 1/6 + 1/6 = 1/3.
        result = compare_counts({"a": 2, "b": 0, "c": 0}, {"a": 0, "b": 1, "c": 1})
        assert result.p_value == pytest.approx(1 / 3)
        assert result.method == "Fisher-Freeman-Halton exact test"

    def test_large_tables_use_a_named_permutation_test(self) -> None:
        a = {f"x{i}": 20 + 5 * i for i in range(8)}
        b = {f"x{i}": 60 - 5 * i for i in range(8)}
        result = compare_counts(a, b, seed=1)
        assert "Monte Carlo" in result.method and result.p_value < 0.01
        assert compare_counts(a, b, seed=1).p_value == result.p_value  # seeded

    def test_distribution(self) -> None:
        assert distribution({"a": 1, "b": 3}) == {"a": 0.25, "b": 0.75}


class TestSummary:
    def test_measures_from_a_known_log(self) -> None:
        t0 = datetime(2026, 1, 5, 9, tzinfo=UTC)

        def at(s: float) -> datetime:
            return t0 + timedelta(seconds=s)

        def decision(
            origin: str, outcome: str, kind: str = "social", style: str = "positive"
        ) -> dict:
            return {"origin": origin, "outcome": outcome, "action_type": kind, "style": style}

        def executed(kind: str, style: str) -> dict:
            return {"origin": "learner", "action_type": kind, "style": style}

        sessions = [
            {"session_id": 1, "participant_id": 1, "mode": "supervised", "elapsed_s": 600.0},
            {"session_id": 2, "participant_id": 1, "mode": "autonomous", "elapsed_s": 300.0},
            {"session_id": 3, "participant_id": 2, "mode": "autonomous", "elapsed_s": 300.0},
        ]
        events = {
            1: [
                (at(10), "decision", decision("learner", "accepted")),
                (at(20), "decision", decision("learner", "accepted")),
                (at(30), "decision", decision("learner", "refused")),
                (at(40), "decision", decision("learner", "not_now")),
                (at(50), "decision", decision("instructor", "initiated", "reward", "positive")),
                (at(60), "decision", decision("programme", "accepted", "run", "neutral")),
            ],
            2: [(at(100), "action_executed", executed("social", "positive"))] * 2
            + [(at(200), "action_executed", executed("reward", "positive"))],
            3: [(at(100), "action_executed", executed("time", "positive"))] * 3,
        }
        would_act = {
            2: [
                (at(95), "social/positive"),
                (at(95.5), "social/positive"),
                (at(230), "time/positive"),
            ],
            3: [],
        }
        report = summarise(sessions, events, would_act, pair=(1, 2), seed=0)
        assert report["acceptance_by_session"] == [0.5]  # 2 of 4 learner suggestions
        # the expert's own: 2 accepted + 1 initiated (the run is the programme's) in 10 minutes
        assert report["expert_actions_per_minute"] == pytest.approx(0.3)
        # 6 autonomous actions in 10 min: the learner's own rate, named for what it is
        assert report["learner_actions_per_minute"] == pytest.approx(6 / 10)
        assert report["learner_actions_of"] == "autonomous"
        assert report["suggestions_per_minute"] == report["learner_actions_per_minute"]  # old name
        expert = {"social/positive": 2 / 3, "reward/positive": 1 / 3}
        assert report["expert_distribution"] == pytest.approx(expert)
        learner = {"social/positive": 2 / 6, "reward/positive": 1 / 6, "time/positive": 3 / 6}
        assert report["autonomous_distribution"] == pytest.approx(learner)
        assert report["distribution_divergence"] == pytest.approx(
            jensen_shannon(expert, learner), abs=1e-4
        )
        # participant 1: social 2, reward 1; participant 2: time 3 -> Freeman-Halton on 2 x 3
        assert report["personalisation"]["table"] == [[1, 2, 0], [0, 0, 3]]
        assert 0 < report["personalisation_p"] < 0.2
        timing = report["timing"]
        assert timing["actions"] == 3  # session 3 had no expert moments to compare with
        assert timing["median_s_to_expert_moment"] == 4.5  # 100 vs 95.5 twice, 200 vs 230
        assert timing["expert_moments"] == 2 and timing["expert_moments_met_within_10_s"] == 0.5
        assert timing["within_10_s"] == pytest.approx(2 / 3, abs=1e-4)
        # Same type and style within 10 s: the two socials of session 2; not the reward (no
        # reward wanted), nor session 3's three (nothing wanted there): 2 of 6.
        assert timing["precision"] == pytest.approx(2 / 6, abs=1e-4)
        assert timing["recall"] == 0.5  # social at 95 met by the socials at 100; time at 230 not


T0 = datetime(2026, 1, 5, 9, tzinfo=UTC)
ALONE = [{"session_id": 1, "participant_id": 1, "mode": "autonomous", "elapsed_s": 600.0}]


def at(s: float) -> datetime:
    return T0 + timedelta(seconds=s)


def acted(*actions: tuple[float, str]) -> dict:
    return {
        1: [
            (
                at(t),
                "action_executed",
                dict(zip(("action_type", "style"), a.split("/"), strict=True))
                | {"origin": "learner"},
            )
            for t, a in actions
        ]
    }


class TestPrecisionAndRecall:
    """Issue 32: same type *and* style within 10 s, each way; the expert's gap read 10 s short."""

    def test_a_learner_half_a_second_before_the_gap_is_on_time(self) -> None:
        # An instructor who praises whenever 40 s have passed since the robot last acted. The
        # robot acted at 0; the learner praises at 39.5 s, which restarts the gap: without the
        # slack the expert never wanted anything in this session (no tick reached 40 s).
        policy = experts.ExpertPolicy(
            name="patient",
            description="",
            rules=(experts.Rule({}, ("reward", "positive")),),
            reaction_s=(1.0, 1.0),
            silence=0.0,
            mistakes=0.0,
            min_gap_s=40,
        )
        ticks = [k / 2 for k in range(80)]  # 0, 0.5, ... 39.5 s: the learner's action ends them
        assert all(policy.wanted(state(time_since_last_action=t / 60)) is None for t in ticks)
        marks = [
            (at(t), "/".join(w))
            for t in ticks
            if (w := policy.wanted(state(time_since_last_action=t / 60), slack_s=10)) is not None
        ]
        assert marks[0] == (at(30), "reward/positive") and len(marks) == 20  # 30 s to 39.5 s
        report = summarise(ALONE, acted((39.5, "reward/positive")), {1: marks}, pair=None, seed=0)
        timing = report["timing"]
        assert timing["within_10_s"] == 1.0 and timing["precision"] == 1.0
        # One moment, starting at 30 s; the action 9.5 s later meets it.
        assert timing["expert_moments"] == 1
        assert timing["expert_moments_met_within_10_s"] == 1.0 and timing["recall"] == 1.0

    def test_a_learner_two_seconds_before_the_window_opens_is_on_time(self) -> None:
        # The coach's mid-run rule opens at 40.5 s into a run (0.45 of 90 s); its gap is 30 s and
        # the run's cue came at 0. The learner acts at 38.5 s: its action restarts the gap, so
        # read from the state as it is, the expert wants nothing until 58.5 s (20 s, the gap
        # read 10 s short), when the window has closed at 54 s. Read as if that action had not
        # been made yet (for 10 s after it), the expert wants it from 40.5 s to 48 s: 2 s after.
        policy = experts.ExpertPolicy(
            name="mid-run",
            description="",
            rules=(experts.Rule({"action_progress": (0.45, 0.6)}, ("social", "challenging")),),
            reaction_s=(1.0, 1.0),
            silence=0.0,
            mistakes=0.0,
            min_gap_s=30,
        )
        coach = SimpleNamespace(
            state=(),
            last_action_at=38.5,
            action_before_at=0.0,
            last_origin=Origin.LEARNER,
            elapsed=lambda now: 100.0 + now,
        )
        clock = SimpleNamespace(now=lambda: 0.0)
        driver = Driver.__new__(Driver)
        driver.runner, driver.clock = SimpleNamespace(coach=coach), clock  # type: ignore[assignment]

        def wants(t: float) -> str | None:
            clock.now = lambda: t
            coach.state = state(action_progress=t / 90, time_since_last_action=(t - 38.5) / 60)
            wanted = policy.wanted(driver._unprompted(), slack_s=10)
            return None if wanted is None else "/".join(wanted)

        ticks = [k / 2 for k in range(78, 110)]  # 39 s to 54.5 s
        marks = [(at(t), w) for t in ticks if (w := wants(t)) is not None]
        assert marks[0] == (at(40.5), "social/challenging") and marks[-1][0] == at(48)
        report = summarise(
            ALONE, acted((38.5, "social/challenging")), {1: marks}, pair=None, seed=0
        )
        assert report["timing"]["precision"] == 1.0 and report["timing"]["recall"] == 1.0
        # 10 s after the learner's action, or after the programme's own cue, the state is as is.
        assert wants(48.5) is None and wants(54) is None
        coach.last_origin = Origin.PROGRAMME
        assert wants(41) is None

    def test_ten_seconds_either_way_counts_and_a_tenth_more_does_not(self) -> None:
        marks = {1: [(at(100), "time/positive"), (at(300), "time/positive")]}
        report = summarise(
            ALONE, acted((90, "time/positive"), (310.1, "time/positive")), marks, pair=None, seed=0
        )
        timing = report["timing"]
        assert timing["precision"] == 0.5  # 90 is 10 s before 100; 310.1 is 10.1 s after 300
        assert timing["expert_moments"] == 2 and timing["recall"] == 0.5

    def test_the_right_moment_with_the_wrong_style_is_near_but_not_precise(self) -> None:
        marks = {1: [(at(100), "social/challenging")]}
        report = summarise(ALONE, acted((101, "social/sympathetic")), marks, pair=None, seed=0)
        timing = report["timing"]
        assert timing["within_10_s"] == 1.0 and timing["precision"] == 0.0
        assert timing["expert_moments_met_within_10_s"] == 1.0 and timing["recall"] == 0.0

    def test_a_moment_is_the_onset_of_a_run_and_wants_what_it_wanted_first(self) -> None:
        # Ticks 0.5 s apart from 100 to 120 s: one run (gaps up to 5 s join it), wanting time
        # first and then praise (another rule took over). A run after a 6 s pause is another.
        run = [(at(100 + k / 2), "time/positive") for k in range(20)]
        run += [(at(110 + k / 2), "reward/positive") for k in range(21)]
        run += [(at(124.5), "reward/positive"), (at(130.6), "reward/positive")]
        report = summarise(ALONE, acted((118, "reward/positive")), {1: run}, pair=None, seed=0)
        timing = report["timing"]
        assert timing["expert_moments"] == 2  # onsets at 100 (time) and 130.6 (praise)
        assert timing["precision"] == 1.0  # praise was wanted at 118 itself
        # At 100 time was wanted, not praise; 118 is 18 s after it, inside its late side (20 s
        # after the onset, the run still wanting), so the moment was met by *an* action. 130.6
        # is 12.6 s after 118: neither.
        assert timing["expert_moments_met_within_10_s"] == 0.5 and timing["recall"] == 0.0

    def test_a_learner_a_second_after_the_instructors_gap_meets_its_moment(self) -> None:
        # Gap 57 s, read 10 s short: the expert wants praise from 47 s (the onset) to 60 s. A
        # learner praising at 58 s, 1 s after the instructor's own gap and 11 s after the onset,
        # met it: the late side reaches 10 + 10 s after the onset, while it is still wanted.
        marks = {1: [(at(47 + k / 2), "reward/positive") for k in range(27)]}  # 47 to 60 s
        report = summarise(ALONE, acted((58, "reward/positive")), marks, pair=None, seed=0)
        assert report["timing"]["recall"] == 1.0
        assert report["timing"]["expert_moments_met_within_10_s"] == 1.0
        # 67.5 s is more than 20 s after the onset: missed
        report = summarise(ALONE, acted((67.5, "reward/positive")), marks, pair=None, seed=0)
        assert report["timing"]["recall"] == 0.0
        # A moment wanted for one tick only (47 s): its late side is 10 s after that tick
        once = {1: [(at(47), "reward/positive")]}
        report = summarise(ALONE, acted((57, "reward/positive")), once, pair=None, seed=0)
        assert report["timing"]["recall"] == 1.0
        report = summarise(ALONE, acted((57.5, "reward/positive")), once, pair=None, seed=0)
        assert report["timing"]["recall"] == 0.0

    def test_nothing_to_measure_is_none_not_zero(self) -> None:
        report = summarise(ALONE, {1: []}, {1: []}, pair=None, seed=0)
        assert report["timing"]["precision"] is None and report["timing"]["recall"] is None


def test_the_summary_file_names_every_measure(tmp_path: Path) -> None:
    from app.scenarios.c25k.simulation.run import run
    from app.sessions.kinds import Condition

    report = run(
        participants_n=2,
        sessions=1,
        autonomous=1,
        condition=Condition.SUPERVISED,
        seed=2,
        out=tmp_path,
        expert_name="cheerleader",
        min_interval_s=0.0,
        without=frozenset({"lip_pull", "mouth_open"}),
        plots=True,
        quiet=True,
    )
    written = json.loads((tmp_path / "summary.json").read_text())
    for key in (
        "acceptance_by_session",
        "learner_actions_per_minute",
        "learner_actions_of",
        "expert_actions_per_minute",
        "distribution_divergence",
        "personalisation_p",
        "timing",
    ):
        assert key in written
    assert len(written["acceptance_by_session"]) == 2  # one supervised session each
    assert written["expert"] == "cheerleader" and written["min_interval_s"] == 0.0
    assert written["features_removed"] == ["lip_pull", "mouth_open"]
    assert report["plots"] == [
        str(tmp_path / "acceptance.png"),
        str(tmp_path / "distributions.png"),
    ]
    assert (tmp_path / "acceptance.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
