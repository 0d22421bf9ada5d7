"""Table III: the 20 features, their order and normalisations, worked by hand."""

from __future__ import annotations

from dataclasses import replace

import pytest

from app.scenarios.c25k.state import (
    C25K_SCHEMA,
    FACIAL_FEATURES,
    Inputs,
    UserRecord,
    build_state,
    missing,
    record_traits,
)

RECORD = UserRecord(
    resting_heart_rate=65,
    average_speed_kmh=6.0,
    best_speed_kmh=7.5,
    elaboration_self=0.6,
    elaboration_expert=0.4,
    activity_level=0.3,
    extroversion=0.9,
    agreeableness=0.8,
    conscientiousness=0.7,
    emotional_stability=0.2,
    openness=0.1,
)
INPUTS = Inputs(
    segment_kind="run",
    session_elapsed_s=900,
    session_duration_s=1800,
    programme_elapsed_s=12_000,
    programme_duration_s=60_000,
    segment_elapsed_s=30,
    segment_duration_s=60,
    since_last_action_s=45,
    speed_kmh=9.0,
    heart_rate_bpm=97.5,
    pre="ok",
    lip_pull_au=2.0,
    mouth_open_au=5.5,
)


def as_dict(inputs: Inputs = INPUTS, record: UserRecord = RECORD) -> dict[str, float | None]:
    return dict(zip(C25K_SCHEMA.names, build_state(inputs, record), strict=True))


class TestFeatures:
    def test_twenty_features_in_the_papers_order(self):
        assert C25K_SCHEMA.names == (
            "task_action_type", "session_progress", "programme_progress", "action_progress",
            "action_duration", "time_since_last_action", "relative_speed_average",
            "relative_speed_best", "heart_rate", "motivation", "lip_pull", "mouth_open",
            "elaboration_self", "elaboration_expert", "activity_level", "extroversion",
            "agreeableness", "conscientiousness", "emotional_stability", "openness",
        )  # fmt: skip
        assert C25K_SCHEMA.version == 1

    def test_the_normalisations_by_hand(self):
        assert as_dict() == {
            "task_action_type": 1.0,  # run
            "session_progress": 0.5,  # 900 / 1800
            "programme_progress": 0.2,  # 12000 / 60000
            "action_progress": 0.5,  # 30 / 60
            "action_duration": 0.0,  # a 1-minute run is <= 3 min
            "time_since_last_action": 0.75,  # 45 / 60
            "relative_speed_average": 0.75,  # 9 / (2 x 6)
            "relative_speed_best": 0.6,  # 9 / (2 x 7.5)
            "heart_rate": 0.75,  # 97.5 / (2 x 65)
            "motivation": 0.5,  # ok
            "lip_pull": 0.4,  # AU12 2.0 / 5
            "mouth_open": 1.0,  # 5.5 / 5, clipped
            "elaboration_self": 0.6,
            "elaboration_expert": 0.4,
            "activity_level": 0.3,
            "extroversion": 0.9,
            "agreeableness": 0.8,
            "conscientiousness": 0.7,
            "emotional_stability": 0.2,
            "openness": 0.1,
        }

    @pytest.mark.parametrize(
        ("kind", "value"), [("warmup", 0.0), ("walk", 0.5), ("run", 1.0), ("cooldown", 0.5)]
    )
    def test_task_action_type(self, kind, value):
        assert as_dict(replace(INPUTS, segment_kind=kind))["task_action_type"] == value

    @pytest.mark.parametrize(
        ("seconds", "value"),
        [(60, 0.0), (180, 0.0), (181, 0.5), (1199, 0.5), (1200, 1.0), (1800, 1.0)],
    )
    def test_action_duration_is_short_other_or_long(self, seconds, value):
        inputs = replace(INPUTS, segment_duration_s=seconds)
        assert as_dict(inputs)["action_duration"] == value

    @pytest.mark.parametrize(("pre", "value"), [("not_great", 0.0), ("ok", 0.5), ("good", 1.0)])
    def test_motivation_from_the_pre_answer(self, pre, value):
        assert as_dict(replace(INPUTS, pre=pre))["motivation"] == value

    def test_heart_rate_and_time_since_last_action_are_capped_at_one(self):
        state = as_dict(replace(INPUTS, heart_rate_bpm=160, since_last_action_s=200))
        assert state["heart_rate"] == 1.0  # 160 / 130, capped
        assert state["time_since_last_action"] == 1.0  # 200 / 60, capped

    def test_running_faster_than_twice_the_best_is_clipped(self):
        assert as_dict(replace(INPUTS, speed_kmh=20.0))["relative_speed_best"] == 1.0


class TestTraitsKept:
    def test_the_traits_a_caller_keeps_are_the_records_last_eight(self):
        # record_traits: elaboration self 0.6, expert 0.4, activity 0.3, then the Big Five.
        assert record_traits(RECORD) == (0.6, 0.4, 0.3, 0.9, 0.8, 0.7, 0.2, 0.1)
        kept = build_state(INPUTS, RECORD, traits=record_traits(RECORD))
        assert kept == build_state(INPUTS, RECORD)
        assert kept[12:] == record_traits(RECORD)


class TestMissing:
    def test_a_missing_input_is_none_not_zero(self):
        inputs = replace(INPUTS, heart_rate_bpm=None, pre=None, lip_pull_au=None, speed_kmh=None)
        state = build_state(inputs, RECORD)
        assert missing(state) == (
            "relative_speed_average",
            "relative_speed_best",
            "heart_rate",
            "motivation",
            "lip_pull",
        )

    def test_before_the_first_run_there_is_no_average_or_best_speed(self):
        fresh = replace(RECORD, average_speed_kmh=None, best_speed_kmh=None)
        assert missing(build_state(INPUTS, fresh)) == (
            "relative_speed_average",
            "relative_speed_best",
        )

    def test_unknown_inputs_are_refused(self):
        with pytest.raises(ValueError, match="segment kind"):
            build_state(replace(INPUTS, segment_kind="sprint"), RECORD)
        with pytest.raises(ValueError, match="PRE"):
            build_state(replace(INPUTS, pre="great"), RECORD)


class TestSchema:
    def test_switching_off_the_facial_features_leaves_eighteen(self):
        schema = C25K_SCHEMA.without(FACIAL_FEATURES)
        assert len(schema.active) == 18
        assert "lip_pull" not in schema.active
        assert schema.version == C25K_SCHEMA.version  # the stored layout is unchanged
        projected = schema.project(build_state(INPUTS, RECORD))
        assert projected.tolist()[9:12] == [0.5, 0.6, 0.4]  # motivation, then elaboration

    def test_an_unknown_feature_cannot_be_switched_off(self):
        with pytest.raises(ValueError, match="unknown features: nose"):
            C25K_SCHEMA.without(["nose"])


class TestNotKnownAtEnrolment:
    """Issue 33, item 12: a score or resting rate "not known" is a missing feature."""

    def test_a_resting_rate_not_known_leaves_the_heart_rate_out(self):
        state = as_dict(record=replace(RECORD, resting_heart_rate=None))
        assert state["heart_rate"] is None
        assert as_dict()["heart_rate"] == 0.75  # 97.5 / (2 x 65)

    def test_a_score_not_known_is_missing_and_named(self):
        record = replace(RECORD, elaboration_self=None, openness=None)
        state = build_state(INPUTS, record)
        assert {"elaboration_self", "openness"} <= set(missing(state))
        assert as_dict(record=record)["extroversion"] == 0.9
