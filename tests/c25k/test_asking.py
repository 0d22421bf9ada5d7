"""A tick asks the learner only when its decision can reach the moderator or readiness (issue
35, app/scenarios/c25k/asking.py): the same run, event for event, with fewer questions."""

from __future__ import annotations

import random
from dataclasses import dataclass

import pytest

from app.learning.dual import DualLearner
from app.moderation.moderator import Answer, ModerationError
from app.scenarios.c25k import asking
from app.scenarios.c25k.actions import C25K_ACTIONS
from app.scenarios.c25k.asking import Coin, Projection
from app.scenarios.c25k.coaching import Coaching
from app.scenarios.c25k.state import C25K_SCHEMA
from app.sessions.kinds import Condition
from tests.c25k.conftest import START, Shared, coaching, kinds, tick

# What the scripted instructor initiates in turn: {social, sympathetic} is the pairing of two
# actions (sympathise or challenge), whose coin the learner's suggestions toss too.
EXEMPLARS = [("social", "sympathetic"), ("reward", "positive"), ("time", "positive")]
ANSWERS = [Answer.ACCEPT, Answer.ACCEPT, Answer.REFUSE]


@dataclass
class Script:
    """Three simulated minutes at 2 Hz: an exemplar every 15 s, each suggestion answered 1.5 s
    after it came. Every batch, as its repr (missing features are NaN), in order."""

    batches: list[str]
    suggestions: list[dict[str, object]]
    asked: int  # the action-type learner's explanations
    readiness: dict[str, object]


def scripted(classifier: str, *, always_ask: bool, monkeypatch: pytest.MonkeyPatch) -> Script:
    with monkeypatch.context() as patch:
        if always_ask:
            patch.setattr(asking, "asks", lambda run, now: True)
        run = coaching(shared=Shared(DualLearner(C25K_ACTIONS, C25K_SCHEMA, classifier=classifier)))
        explain = run.shared.learner.action_type.explain
        asked = [0]

        def counting(*args, **kwargs):
            asked[0] += 1
            return explain(*args, **kwargs)

        patch.setattr(run.shared.learner.action_type, "explain", counting)
        batches: list[str] = []
        suggestions: list[dict[str, object]] = []
        answer_at: tuple[float, str] | None = None
        answered = 0
        for i in range(1, 361):
            at = START + 0.5 * i
            batch = tick(run, at)
            batches.append(repr((batch.events, batch.commands)))
            for kind, payload, _ in batch.events:
                if kind == "suggestion":
                    suggestions.append(payload)
                    answer_at = (at + 1.5, str(payload["id"]))
            if answer_at is not None and at >= answer_at[0]:
                reply = ANSWERS[answered % len(ANSWERS)]
                answered += 1
                with_id, answer_at = answer_at[1], None
                try:
                    done = run.answer(at, with_id, reply)
                    batches.append(repr((done.events, done.commands)))
                except ModerationError as error:  # timed out first, or a run kept its time
                    batches.append(error.code)
            if i % 30 == 0:  # every 15 s
                action_type, style = EXEMPLARS[(i // 30) % len(EXEMPLARS)]
                done = run.initiate(at + 0.1, action_type, style)
                batches.append(repr((done.events, done.commands)))
        return Script(batches, suggestions, asked[0], run.readiness.snapshot(START + 180))


class TestAskingOnlyWhenItMatters:
    @pytest.mark.parametrize("classifier", ["knn", "tree"])
    def test_the_run_is_the_same_event_for_event_with_fewer_questions(
        self, classifier: str, monkeypatch: pytest.MonkeyPatch
    ):
        every = scripted(classifier, always_ask=True, monkeypatch=monkeypatch)
        gated = scripted(classifier, always_ask=False, monkeypatch=monkeypatch)
        assert gated.batches == every.batches
        assert gated.readiness == every.readiness
        learned = [s for s in gated.suggestions if s["origin"] == "learner"]
        assert len(learned) >= 5  # the script teaches enough for the learner to suggest
        # Once a tick against far fewer: after each suggestion the gap closes the gate for
        # 16 ticks (10 s less the 2 s a candidate lives), where readiness counts nothing either
        # (when written: knn 152 and tree 195 of 360, with 15 and 13 learner suggestions).
        # Since what was just done holds (issue 32, answers.py), tree asks more: a held
        # suggestion is not made, so the gap does not close the gate (tree 267 of 360).
        assert every.asked == 360
        assert gated.asked <= 0.8 * every.asked

    def test_a_learner_suggestion_tosses_the_coin_of_its_own_tick(
        self, monkeypatch: pytest.MonkeyPatch
    ):
        # knn learns {social, sympathetic} from the first exemplar and suggests it: its action
        # is the coin of its tick, whether or not the ticks before asked.
        gated = scripted("knn", always_ask=False, monkeypatch=monkeypatch)
        tossed = [s for s in gated.suggestions if (s["action_type"], s["style"]) == EXEMPLARS[0]]
        assert tossed and all(s["action"] in ("sympathise", "challenge") for s in tossed)


class TestProjection:
    def test_an_act_counts_once_per_interval(self):
        # min_interval 10 s: counted at 100, then nothing before 110.
        readiness = Projection(min_interval_s=10.0, started_at=0.0)
        assert readiness.counting(100.0)  # nothing counted yet
        readiness.would_act(100.0, True)
        assert not readiness.counting(109.5)
        readiness.would_act(109.5, True)  # not counted: what `counting` said
        assert readiness.counting(110.0)
        readiness.would_act(110.0, True)
        assert readiness.snapshot(120.0)["projected_per_min"] == 1.0  # 2 acts in 2 minutes


class TestAsks:
    @staticmethod
    def run_at(last_suggested: float | None, condition: Condition = Condition.SUPERVISED):
        run = coaching(condition)
        run.moderator.last_suggested_at = last_suggested
        run.readiness.would_act(last_suggested or 0.0, True)  # readiness counts nothing now
        return run

    def test_not_while_the_shortest_gap_outlasts_a_candidate_offered_now(self):
        # Suggested at 100, min_interval 10 s: a candidate is stale 2 s after it is offered, so
        # one offered before 108 can never go (110 is its earliest); at 108 it can, just.
        run = self.run_at(100.0)
        assert run.moderator.min_interval_s == 10.0
        assert not asking.asks(run, 105.0)
        assert not asking.asks(run, 107.99)
        assert asking.asks(run, 108.0)

    def test_always_when_nothing_was_suggested_yet_readiness_counts_or_the_heuristic_rules(self):
        assert asking.asks(self.run_at(None), 105.0)
        counted = self.run_at(100.0)
        counted.readiness = Projection(min_interval_s=10.0, started_at=0.0)
        assert asking.asks(counted, 105.0)
        assert asking.asks(self.run_at(100.0, Condition.HEURISTIC), 105.0)

    def test_a_tick_that_does_not_ask_leaves_the_learner_alone(self):
        run: Coaching = self.run_at(100.0)
        asked = []
        run.shared.learner.action_type.explain = lambda *a, **k: asked.append(a)  # type: ignore[method-assign]
        assert "state" in kinds(tick(run, 105.0))
        assert asked == []


class TestCoin:
    def test_a_ticks_draw_is_its_own_whatever_was_drawn_before(self):
        options = ("sympathise", "challenge")
        fresh = Coin(7)
        fresh.at(12)
        busy = Coin(7)
        for earlier in range(1, 12):
            busy.at(earlier)
            busy.choice(options)
        busy.at(12)
        expected = random.Random("coin:7:12")
        drawn = [expected.choice(options) for _ in range(4)]
        assert [fresh.choice(options) for _ in range(4)] == drawn
        assert [busy.choice(options) for _ in range(4)] == drawn
