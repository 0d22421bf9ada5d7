"""The action moderator: priority, rate limit, one pending, timeouts, answers, task precedence."""

from __future__ import annotations

import pytest

from app.learning.rewards import Validation
from app.moderation.moderator import (
    ActionModerator,
    Answer,
    Candidate,
    ModerationError,
    Origin,
    Pending,
    Resolution,
)

STATE = (0.5,) * 20


def social(action_type: str = "time", style: str = "positive") -> Candidate:
    return Candidate(action_type, style, action_type, Origin.LEARNER, STATE, "why")


def task(action_type: str = "run", style: str = "neutral") -> Candidate:
    return Candidate(action_type, style, action_type, Origin.PROGRAMME, STATE, "schedule", 1)


class TestRelease:
    def test_a_suggestion_goes_to_the_tablet_and_waits_there(self):
        m = ActionModerator(min_interval_s=10, timeout_s=6)
        m.offer(social(), now=0)
        (pending,) = m.release(0, speaking=False)
        assert isinstance(pending, Pending)
        assert (pending.created_at, pending.expires_at) == (0, 6)
        m.offer(social("reward"), now=1)
        assert m.release(1, speaking=False) == []  # one pending at a time

    def test_suggestions_are_at_least_the_minimum_interval_apart(self):
        m = ActionModerator(min_interval_s=10, timeout_s=2)
        m.offer(social(), now=0)
        first = m.release(0, speaking=False)[0]
        m.answer(first.id, Answer.ACCEPT, now=1)
        m.offer(social(), now=5)
        assert m.release(5, speaking=False) == []  # 5 s after the last: too soon
        m.offer(social(), now=10)
        assert len(m.release(10, speaking=False)) == 1

    def test_nothing_is_suggested_while_the_robot_speaks(self):
        m = ActionModerator()
        m.offer(social(), now=0)
        assert m.release(0, speaking=True) == []
        assert len(m.release(0.5, speaking=False)) == 1

    def test_a_stale_suggestion_is_dropped(self):
        m = ActionModerator()
        m.offer(social(), now=0)
        assert m.release(2.5, speaking=True) == []
        assert m.release(3, speaking=False) == []  # offered 3 s ago, for another state

    def test_the_queue_is_ordered_by_action_type(self):
        m = ActionModerator()
        m.offer(social("social", "positive"), now=0)
        m.offer(social("check_user", "sympathetic"), now=0)
        (pending,) = m.release(0, speaking=False)
        assert pending.candidate.action_type == "check_user"

    def test_a_task_action_takes_over_from_a_pending_suggestion(self):
        m = ActionModerator()
        m.offer(social(), now=0)
        suggested = m.release(0, speaking=False)[0]
        m.offer(task(), now=1)
        withdrawn, run = m.release(1, speaking=True)  # tasks go even while the robot speaks
        assert isinstance(withdrawn, Resolution)
        assert (withdrawn.outcome, withdrawn.validation, withdrawn.execute) == (
            "withdrawn",
            None,
            False,
        )
        assert isinstance(run, Pending) and run.candidate.action_type == "run"
        with pytest.raises(ModerationError, match="already withdrawn"):
            m.answer(suggested.id, Answer.ACCEPT, now=2)

    def test_autonomous_runs_suggestions_without_a_pending_card(self):
        m = ActionModerator(autonomous=True)
        m.offer(social(), now=0)
        (resolution,) = m.release(0, speaking=False)
        assert (resolution.outcome, resolution.execute, resolution.validation) == (
            "autonomous",
            True,
            None,
        )


class TestAnswers:
    def _pending(self, m: ActionModerator, candidate: Candidate) -> Pending:
        m.offer(candidate, now=0)
        item = m.release(0, speaking=False)[0]
        assert isinstance(item, Pending)
        return item

    @pytest.mark.parametrize(
        ("answer", "validation", "execute"),
        [
            (Answer.ACCEPT, Validation.ACCEPTED, True),
            (Answer.REFUSE, Validation.REFUSED, False),
            (Answer.NOT_NOW, Validation.NOT_NOW, False),
        ],
    )
    def test_each_answer(self, answer, validation, execute):
        m = ActionModerator()
        resolution = m.answer(self._pending(m, social()).id, answer, now=1)
        assert (resolution.validation, resolution.execute) == (validation, execute)
        assert m.pending is None

    def test_no_answer_until_the_timeout_is_passive_acceptance(self):
        m = ActionModerator(timeout_s=6)
        pending = self._pending(m, social())
        assert m.expire(5.5) is None
        resolution = m.expire(6)
        assert resolution is not None
        assert (resolution.validation, resolution.execute) == (Validation.PASSIVE_ACCEPTED, True)
        with pytest.raises(ModerationError, match="already passive_accepted"):
            m.answer(pending.id, Answer.ACCEPT, now=7)

    def test_a_retried_answer_is_recognised(self):
        m = ActionModerator()
        pending = self._pending(m, social())
        m.answer(pending.id, Answer.ACCEPT, now=1)
        with pytest.raises(ModerationError) as error:
            m.answer(pending.id, Answer.ACCEPT, now=1.2)
        assert error.value.code == "already_resolved"

    def test_a_refused_run_still_runs_on_time(self):
        m = ActionModerator()
        resolution = m.answer(self._pending(m, task()).id, Answer.REFUSE, now=1)
        assert (resolution.validation, resolution.execute) == (Validation.REFUSED, True)

    def test_a_run_cannot_be_put_off(self):
        m = ActionModerator()
        pending = self._pending(m, task())
        with pytest.raises(ModerationError, match="keeps its time"):
            m.answer(pending.id, Answer.NOT_NOW, now=1)
        assert m.pending == pending  # still there to accept

    def test_a_run_accepted_in_another_style_is_an_exemplar_of_that_style(self):
        m = ActionModerator()
        resolution = m.answer(
            self._pending(m, task()).id, Answer.ACCEPT, now=1, style="challenging"
        )
        assert resolution.candidate.style == "challenging"
        assert resolution.validation is Validation.EXPERT_INITIATED

    def test_an_unknown_id_is_refused(self):
        with pytest.raises(ModerationError) as error:
            ActionModerator().answer("s9", Answer.ACCEPT, now=0)
        assert error.value.code == "unknown_suggestion"
