"""Quiet ticks and readiness (issue 16): what the session counts for the learner of *when*."""

from __future__ import annotations

from app.learning.quiet import QuietSampler
from app.learning.readiness import Readiness

STATE = (0.5,) * 20


class TestQuietSampler:
    def test_one_idle_tick_in_every_is_held_then_released(self):
        sampler = QuietSampler(every=3, hold_s=1.0)
        released = []
        for tick in range(8):  # 2 Hz
            now = tick * 0.5
            released.append(len(sampler.tick(now, (now,), idle=True)))
        # Idle ticks 3 and 6 (t = 1.0 and 2.5) are held; each comes out 1 s later.
        assert released == [0, 0, 0, 0, 1, 0, 0, 1]

    def test_busy_ticks_do_not_count_and_an_action_drops_what_is_held(self):
        sampler = QuietSampler(every=2, hold_s=1.0)
        assert sampler.tick(0.0, STATE, idle=False) == []
        assert sampler.tick(0.5, STATE, idle=True) == []
        assert sampler.tick(1.0, STATE, idle=True) == []  # the second idle tick: held
        sampler.acted()  # the instructor acted 0.5 s later: it was not quiet
        assert sampler.tick(2.5, STATE, idle=False) == []


class TestReadiness:
    def test_acceptance_and_the_two_rates(self):
        r = Readiness(min_interval_s=10.0, started_at=0.0)
        for outcome in ("accepted", "refused", "passive_accepted", "not_now"):
            r.answered(outcome)
        r.own(0.0)
        r.own(30.0)
        for t, acts in ((0.0, True), (5.0, True), (12.0, True), (13.0, False)):
            r.would_act(t, acts)
        snap = r.snapshot(120.0)
        # (1 + 0 + ½ + 0) / 4; two actions and two projected (5 s is within the 10 s limit)
        # over two minutes.
        assert snap == {
            "acceptance": 0.375,
            "answers": 4,
            "instructor_per_min": 1.0,
            "projected_per_min": 1.0,
            "window_s": 120.0,
        }

    def test_nothing_answered_yet(self):
        snap = Readiness().snapshot(30.0)
        assert snap["acceptance"] is None and snap["answers"] == 0
