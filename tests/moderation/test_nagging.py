"""Issue 23, item 2: the robot nags. Two moderator rules for live sessions, off by default (the
paper's moderator, which the simulations replicate): a check-in rests after it ran, and
suggestions that time out in a row lengthen the gap before the next."""

from __future__ import annotations

from app.moderation.moderator import MAX_DOUBLINGS, ActionModerator, Answer, Candidate, Origin

STATE = (0.5,) * 20


def learner(action_type: str = "time", style: str = "positive") -> Candidate:
    return Candidate(action_type, style, action_type, Origin.LEARNER, STATE, "why")


def instructor(action_type: str = "check_user", style: str = "sympathetic") -> Candidate:
    return Candidate(action_type, style, action_type, Origin.INSTRUCTOR, STATE, "instructor")


def suggested(m: ActionModerator, candidate: Candidate, now: float) -> bool:
    m.offer(candidate, now)
    return bool(m.release(now, speaking=False))


class TestACheckInRests:
    def test_no_learner_check_in_for_two_minutes_after_one_ran(self) -> None:
        m = ActionModerator(min_interval_s=10, timeout_s=6, rest_s={"check_user": 120})
        m.initiate(instructor(), now=100)  # the instructor asked how they feel at 100 s
        assert not suggested(m, learner("check_user", "sympathetic"), 110)
        assert not suggested(m, learner("check_user", "sympathetic"), 219.5)  # 100 + 120 = 220
        assert suggested(m, learner("check_user", "sympathetic"), 220)

    def test_an_answered_check_in_rests_from_its_answer(self) -> None:
        # The trace of issue 23: asked at 132 s, answered at 141 s, asked again at 143 s.
        m = ActionModerator(min_interval_s=10, timeout_s=10, rest_s={"check_user": 120})
        assert suggested(m, learner("check_user", "sympathetic"), 132)
        assert m.pending is not None
        m.answer(m.pending.id, Answer.ACCEPT, 141)
        assert not suggested(m, learner("check_user", "sympathetic"), 143)
        assert not suggested(m, learner("check_user", "sympathetic"), 157)
        assert suggested(m, learner("check_user", "sympathetic"), 261)  # 141 + 120

    def test_other_action_types_are_not_held_back(self) -> None:
        m = ActionModerator(min_interval_s=10, timeout_s=6, rest_s={"check_user": 120})
        m.initiate(instructor(), now=100)
        assert suggested(m, learner("time"), 110)

    def test_off_by_default_as_in_the_paper(self) -> None:
        m = ActionModerator(min_interval_s=10, timeout_s=6)
        m.initiate(instructor(), now=100)
        assert suggested(m, learner("check_user", "sympathetic"), 110)


class TestTimeoutsLengthenTheGap:
    def test_each_timeout_in_a_row_doubles_the_gap_up_to_eight_times(self) -> None:
        m = ActionModerator(min_interval_s=10, timeout_s=6, max_doublings=MAX_DOUBLINGS)
        assert MAX_DOUBLINGS == 3
        at = 0.0
        # 10 s, then 20, 40, 80, and 80 again: 10 x 2^min(k, 3) after k timeouts in a row
        for gap in (20, 40, 80, 80):
            assert suggested(m, learner(), at)
            assert m.expire(at + 6) is not None  # nobody answered: passive acceptance
            assert not suggested(m, learner(), at + gap - 0.5)
            at += gap
        assert suggested(m, learner(), at)

    def test_an_answer_brings_the_gap_back_to_the_minimum(self) -> None:
        m = ActionModerator(min_interval_s=10, timeout_s=6, max_doublings=MAX_DOUBLINGS)
        assert suggested(m, learner(), 0)
        m.expire(6)
        assert suggested(m, learner(), 20)  # after one timeout: 20 s
        assert m.pending is not None
        m.answer(m.pending.id, Answer.REFUSE, 22)
        assert suggested(m, learner(), 30)  # answered: 10 s again

    def test_off_by_default_as_in_the_paper(self) -> None:
        m = ActionModerator(min_interval_s=10, timeout_s=6)
        assert suggested(m, learner(), 0)
        m.expire(6)
        assert suggested(m, learner(), 10)
