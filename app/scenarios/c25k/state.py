"""Table III of paper 000: the 20 state features, their order and normalisations.

Every value is clipped to [0, 1]. An input that has not arrived (no heart-rate reading yet, no
PRE answer, no face, no average speed before the first run) is None, never a silent 0; the
learners leave a missing feature out of their similarity.
"""

from __future__ import annotations

from dataclasses import dataclass

from app.learning.features import Feature, FeatureSchema

FEATURE_SCHEMA_VERSION = 1

FEATURES = (
    # Dynamic task state
    Feature("task_action_type", "warm-up 0, walk 0.5, run 1"),
    Feature("session_progress", "time in session / session duration"),
    Feature("programme_progress", "time on programme / programme duration"),
    Feature("action_progress", "time in the current walk or run / its duration"),
    Feature("action_duration", "current walk or run: <= 3 min 0, other 0.5, >= 20 min 1"),
    Feature("time_since_last_action", "seconds since the robot last acted / 60, capped at 1"),
    # Dynamic performance
    Feature("relative_speed_average", "speed / (2 x average speed)"),
    Feature("relative_speed_best", "speed / (2 x personal best speed)"),
    # Dynamic engagement
    Feature("heart_rate", "heart rate / (2 x resting heart rate), capped at 1"),
    Feature("motivation", "PRE answer: not great 0, ok 0.5, good 1"),
    Feature("lip_pull", "OpenFace AU12 intensity / 5"),
    Feature("mouth_open", "OpenFace AU25/AU26 intensity / 5"),
    # Static engagement
    Feature("elaboration_self", "self-rated elaboration, normalised"),
    Feature("elaboration_expert", "instructor-rated elaboration, normalised"),
    Feature("activity_level", "Likert activity level, normalised"),
    # Static personality (Big Five, normalised to the maximum score)
    Feature("extroversion", "Big Five"),
    Feature("agreeableness", "Big Five"),
    Feature("conscientiousness", "Big Five"),
    Feature("emotional_stability", "Big Five"),
    Feature("openness", "Big Five"),
)
FACIAL_FEATURES = ("lip_pull", "mouth_open")  # dropped mid-study in the paper (Section III.B.1)

C25K_SCHEMA = FeatureSchema(FEATURE_SCHEMA_VERSION, FEATURES)

TASK_ACTION_TYPE = {"warmup": 0.0, "walk": 0.5, "cooldown": 0.5, "run": 1.0}
MOTIVATION = {"not_great": 0.0, "ok": 0.5, "good": 1.0}
SINCE_SCALE_S = 60.0  # time_since_last_action: seconds / 60, capped at 1 (Table III)
SHORT_ACTION_S = 3 * 60
LONG_ACTION_S = 20 * 60
AU_MAX = 5.0  # OpenFace action-unit intensities run from 0 to 5


@dataclass(frozen=True, slots=True)
class UserRecord:
    """The participant's record as the state needs it; None: not known at enrolment, and the
    features it gives are missing (issue 33, item 12)."""

    resting_heart_rate: float | None
    average_speed_kmh: float | None
    best_speed_kmh: float | None
    elaboration_self: float | None
    elaboration_expert: float | None
    activity_level: float | None
    extroversion: float | None
    agreeableness: float | None
    conscientiousness: float | None
    emotional_stability: float | None
    openness: float | None


@dataclass(slots=True)  # not frozen: one made a tick, 13 fields set through object.__setattr__
class Inputs:
    """The latest of everything the state analyser hears, at one tick."""

    segment_kind: str  # warmup | walk | run | cooldown
    session_elapsed_s: float
    session_duration_s: float
    programme_elapsed_s: float  # time on programme, this session included
    programme_duration_s: float
    segment_elapsed_s: float
    segment_duration_s: float
    since_last_action_s: float  # since the session began if the robot has not acted yet
    speed_kmh: float | None = None
    heart_rate_bpm: float | None = None
    pre: str | None = None  # good | ok | not_great
    lip_pull_au: float | None = None
    mouth_open_au: float | None = None


def _unit(value: float | None) -> float | None:
    return None if value is None else min(max(float(value), 0.0), 1.0)


def _ratio(numerator: float | None, denominator: float | None) -> float | None:
    if numerator is None or denominator is None or denominator <= 0:
        return None
    return _unit(numerator / denominator)


def _action_duration(seconds: float) -> float:
    if seconds <= SHORT_ACTION_S:
        return 0.0
    if seconds >= LONG_ACTION_S:
        return 1.0
    return 0.5


def build_state(
    inputs: Inputs, record: UserRecord, *, traits: tuple[float | None, ...] | None = None
) -> tuple[float | None, ...]:
    """The 20 features in Table III's order. `traits`: `record_traits(record)`, if the caller
    keeps them (they are the same at every tick of a session)."""
    if inputs.segment_kind not in TASK_ACTION_TYPE:
        raise ValueError(f"unknown segment kind {inputs.segment_kind!r}")
    if inputs.pre is not None and inputs.pre not in MOTIVATION:
        raise ValueError(f"a PRE answer is good, ok or not_great, not {inputs.pre!r}")
    average = None if record.average_speed_kmh is None else 2 * record.average_speed_kmh
    best = None if record.best_speed_kmh is None else 2 * record.best_speed_kmh
    resting = None if record.resting_heart_rate is None else 2 * record.resting_heart_rate
    return (
        *_dynamic(inputs, average=average, best=best, resting=resting),
        *(record_traits(record) if traits is None else traits),
    )


def _dynamic(
    inputs: Inputs, *, average: float | None, best: float | None, resting: float | None
) -> tuple[float | None, ...]:
    return (
        TASK_ACTION_TYPE[inputs.segment_kind],
        _ratio(inputs.session_elapsed_s, inputs.session_duration_s),
        _ratio(inputs.programme_elapsed_s, inputs.programme_duration_s),
        _ratio(inputs.segment_elapsed_s, inputs.segment_duration_s),
        _action_duration(inputs.segment_duration_s),
        _ratio(inputs.since_last_action_s, SINCE_SCALE_S),
        _ratio(inputs.speed_kmh, average),
        _ratio(inputs.speed_kmh, best),
        _ratio(inputs.heart_rate_bpm, resting),
        None if inputs.pre is None else MOTIVATION[inputs.pre],
        _ratio(inputs.lip_pull_au, AU_MAX),
        _ratio(inputs.mouth_open_au, AU_MAX),
    )


def record_traits(record: UserRecord) -> tuple[float | None, ...]:
    """The last eight features: the person's traits as the record gives them."""
    return (
        _unit(record.elaboration_self),
        _unit(record.elaboration_expert),
        _unit(record.activity_level),
        _unit(record.extroversion),
        _unit(record.agreeableness),
        _unit(record.conscientiousness),
        _unit(record.emotional_stability),
        _unit(record.openness),
    )


NAMES = tuple(f.name for f in FEATURES)


def missing(state: tuple[float | None, ...]) -> tuple[str, ...]:
    """The names of the features whose input has not arrived."""
    return tuple(name for name, v in zip(NAMES, state, strict=True) if v is None)
