"""The coach's run as a pure state machine (issue 19): no loop, database or robot, only the time
given and the batch returned. The live runner around it is tested through the server elsewhere
(test_live.py, test_freeze.py, tests/test_handover.py)."""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import UTC, datetime, timedelta

import pytest

from app.behaviour.dialogues import Dialogues
from app.behaviour.manager import BehaviourManager
from app.learning.dual import DualLearner
from app.moderation.moderator import Answer, ModerationError
from app.programme.plan import Segment
from app.robot.vocabulary import EYE_COLOUR, SAY
from app.scenarios.c25k.actions import C25K_ACTIONS
from app.scenarios.c25k.coaching import UNDO_WINDOW_S, Coaching
from app.scenarios.c25k.records import Batch
from app.scenarios.c25k.state import C25K_SCHEMA, UserRecord
from app.sensors.simulated import SimulatedSensors
from app.sessions.engine import EngineSettings
from app.sessions.kinds import Condition

START = 100.0  # the machine's clock is whatever it is given: not zero, to show it is used
WALL = datetime(2026, 12, 15, 9, 0, tzinfo=UTC)
RECORD = UserRecord(
    resting_heart_rate=70.0,
    average_speed_kmh=None,
    best_speed_kmh=None,
    elaboration_self=0.5,
    elaboration_expert=0.5,
    activity_level=0.5,
    extroversion=0.5,
    agreeableness=0.5,
    conscientiousness=0.5,
    emotional_stability=0.5,
    openness=0.5,
)


@dataclass
class Shared:
    """What the engine shares, without the engine: the machine needs no more."""

    learner: DualLearner = field(default_factory=lambda: DualLearner(C25K_ACTIONS, C25K_SCHEMA))
    behaviour: BehaviourManager = field(
        default_factory=lambda: BehaviourManager(C25K_ACTIONS, Dialogues())
    )
    settings: EngineSettings = field(default_factory=EngineSettings)
    programme_duration_s: float = 3600.0

    def taught(self) -> None:
        pass

    def needs_examples(self) -> bool:
        return self.learner.needs_examples


def coaching(condition: Condition = Condition.SUPERVISED) -> Coaching:
    return Coaching(
        Shared(),
        session_id=7,
        condition=condition,
        participant_id=3,
        name="Jo",
        record=RECORD,
        programme_before_s=0.0,
        week=1,
        run=1,
        segments=[Segment("warmup", 60), Segment("run", 60), Segment("walk", 60)],
        heard={},
        sensors=SimulatedSensors(resting_heart_rate=70.0, seed=1),
        seed=1,
        started_at=START,
    )


def tick(run: Coaching, at: float) -> Batch:
    return run.tick(at, WALL + timedelta(seconds=at - START))


def kinds(batch: Batch) -> list[str]:
    return [kind for kind, _, _ in batch.events]


def test_the_same_inputs_give_the_same_batches():
    # Nothing but the time given and the seed moves it: two runs side by side agree, event
    # for event, for two simulated minutes at 2 Hz.
    a, b = coaching(), coaching()
    for i in range(1, 241):
        at = START + i * 0.5
        first, second = tick(a, at), tick(b, at)
        assert repr(first.events) == repr(second.events)  # repr: missing features are NaN
        assert first.commands == second.commands


def test_the_first_tick_starts_the_warm_up_and_offers_its_cue():
    run = coaching()
    batch = tick(run, START + 0.5)
    assert kinds(batch) == ["segment_started", "state", "suggestion"]
    assert batch.events[0][1] == {"index": 0, "kind": "warmup", "seconds": 60}
    assert batch.commands == []  # a suggestion is the instructor's to answer, not the robot's
    pending = run.moderator.pending
    assert pending is not None and pending.candidate.action_type == "walk"


def test_an_unanswered_suggestion_is_passively_accepted_after_the_timeout():
    run = coaching()
    tick(run, START + 0.5)  # suggested at 100.5; the timeout is 6.0 s (paper 000: passive)
    for i in range(2, 12):
        assert "decision" not in kinds(tick(run, START + i * 0.5))  # up to 105.5
    batch = tick(run, START + 6.5)  # 106.5 = 100.5 + 6.0
    decision = next(p for k, p, _ in batch.events if k == "decision")
    assert decision["outcome"] == "passive_accepted"
    assert [name for name, _ in batch.commands] == [EYE_COLOUR, SAY]
    assert batch.commands[0] == (EYE_COLOUR, "white")  # Table II: neutral is white


def test_an_accepted_suggestion_trains_runs_and_can_be_taken_back_within_the_window():
    run = coaching()
    tick(run, START + 0.5)
    pending = run.moderator.pending
    assert pending is not None
    batch = run.answer(START + 2.0, pending.id, Answer.ACCEPT)
    assert kinds(batch) == ["decision", "action_executed", "subtitle"]
    _, decision, examples = batch.events[0]
    assert (decision["outcome"], decision["trained"], len(examples)) == ("accepted", True, 1)
    assert run.stats.instances == 1 and run.stats.executed == 1
    assert run.speaking_until > START + 2.0  # the robot is talking: nothing else is released

    with pytest.raises(ModerationError) as late:
        run.take_back(START + 2.0 + UNDO_WINDOW_S + 0.5)
    assert late.value.code == "too_late"
    outcome, taken = run.take_back(START + 2.0 + UNDO_WINDOW_S)  # 15 s is still in time
    assert (outcome, taken) == ("accepted", list(examples))
    with pytest.raises(ModerationError) as again:
        run.take_back(START + 3.0)
    assert again.value.code == "nothing_to_undo"


def test_a_refused_command_changes_nothing():
    run = coaching()
    tick(run, START + 0.5)
    with pytest.raises(ModerationError) as bad:
        run.answer_pre("fine")
    assert bad.value.code == "bad_answer"
    assert run.pre is None
    autonomous = coaching(Condition.AUTONOMOUS)
    tick(autonomous, START + 0.5)  # the warm-up's cue runs at once: ML-A asks no one
    before = dict(autonomous.stats.outcomes)
    with pytest.raises(ModerationError) as nothing:
        autonomous.answer(START + 1.0, "7-1", Answer.ACCEPT)
    assert nothing.value.code == "not_supervised"
    assert autonomous.stats.outcomes == before == {"scheduled": 1}


def test_the_robot_failing_and_coming_back_is_said_once_each():
    run = coaching()
    failed = run.robot_failed("timed out", SAY)
    assert failed.events == [("robot_error", {"message": "timed out", "command": SAY}, ())]
    assert run.robot_online is False and run.stats.robot_errors == 1
    assert kinds(run.robot_back("virtual")) == ["robot_online"]
    assert run.robot_back("virtual").events == []  # already back: nothing to log
    state = next(p for k, p, _ in tick(run, START + 0.5).events if k == "state")
    assert state["robot"] == {"online": True, "speaking": False}


def test_a_resumed_run_carries_on_where_the_elapsed_time_says():
    # Taken over 70 s in (the run's second segment), with cues up to 65 s already past.
    run = coaching()
    run.resume_at(500.0, elapsed_s=70.0, cues_from_s=65.0)
    assert run.started_at == 430.0
    assert run.elapsed(500.5) == 70.5
    batch = run.tick(500.5, WALL)
    assert "segment_started" not in kinds(batch)  # the run's segment was already announced
    assert run.moderator.pending is None  # the run's cue (due at 45 s) is not offered again


class TestTheStyleLearnerIsAskedOnlyWhenItMatters:
    """Algorithm 2 suggests only when both learners do: a tick whose action-type learner says
    nothing needs no style and no explanation (issue 35: they cost ~20% of the server's loop
    at 100 sessions, every tick)."""

    @staticmethod
    def counted(run: Coaching) -> list[int]:
        style = run.shared.learner.style
        asked = [0]
        explain = style.explain

        def counting(*args, **kwargs):
            asked[0] += 1
            return explain(*args, **kwargs)

        style.explain = counting  # type: ignore[method-assign]
        return asked

    def test_a_learner_with_nothing_to_suggest_does_not_ask_for_a_style(self):
        run = coaching()
        tick(run, START + 0.5)  # the warm-up's cue asks the style learner for its style
        asked = self.counted(run)
        batches = [tick(run, START + i * 0.5) for i in range(2, 41)]  # 20 s, no cue due
        assert asked[0] == 0
        assert not any("suggestion" in kinds(b) for b in batches)
        assert run.readiness.snapshot(START + 20)["projected_per_min"] == 0

    def test_once_the_action_type_would_act_the_style_is_asked_and_it_suggests(self):
        run = coaching()
        tick(run, START + 0.5)
        # One exemplar: its state is nearly the next ticks', so both KNNs score it ~1 > 0.8.
        run.initiate(START + 0.6, "reward", "positive")
        asked = self.counted(run)
        batches = [tick(run, START + 0.5 * i) for i in range(2, 40)]
        assert asked[0] > 0
        assert any("suggestion" in kinds(b) for b in batches)
