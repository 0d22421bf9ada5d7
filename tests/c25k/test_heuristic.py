"""The heuristic controller's rules (H condition): PRE checks, speed down, praise, reminders."""

from __future__ import annotations

from app.scenarios.c25k.heuristic import HeuristicController, Moment


def moment(**overrides) -> Moment:
    values = {
        "segment_kind": "run",
        "segment_seconds": 300,
        "elapsed_in_segment": 10,
        "session_elapsed": 60,
        "heart_rate": 0.6,
        "relative_speed": 0.2,
    }
    values.update(overrides)
    return Moment(**values)


class TestHeuristic:
    def test_a_pre_check_every_five_minutes(self):
        h = HeuristicController()
        assert h.decide(moment(session_elapsed=299), 1) is None
        assert h.decide(moment(session_elapsed=300), 1) == ("check_user", "sympathetic")
        assert h.decide(moment(session_elapsed=301), 1) is None

    def test_a_high_heart_rate_on_a_run_slows_them_down(self):
        assert HeuristicController().decide(moment(heart_rate=0.9), 1) == (
            "performance",
            "sympathetic",
        )

    def test_praise_near_the_end_of_a_run_once(self):
        h = HeuristicController()
        assert h.decide(moment(elapsed_in_segment=285), 3) == ("reward", "positive")
        assert h.decide(moment(elapsed_in_segment=290), 3) is None

    def test_a_half_way_reminder_only_on_runs_of_two_minutes_or_more(self):
        h = HeuristicController()
        assert h.decide(moment(elapsed_in_segment=150), 1) == ("time", "positive")
        assert h.decide(moment(segment_seconds=60, elapsed_in_segment=30), 2) is None

    def test_a_good_pace_is_told_to_keep_going_and_walks_are_left_alone(self):
        assert HeuristicController().decide(moment(relative_speed=0.4), 1) == (
            "performance",
            "positive",
        )
        assert HeuristicController().decide(moment(segment_kind="walk"), 1) is None

    def test_it_never_uses_humour_or_speed_up(self):
        h = HeuristicController()
        chosen = set()
        for t in range(0, 1800, 5):
            for hr in (0.5, 0.9):
                got = h.decide(
                    moment(
                        session_elapsed=t,
                        elapsed_in_segment=t % 300,
                        heart_rate=hr,
                        relative_speed=0.45,
                    ),
                    t // 300,
                )
                if got:
                    chosen.add(got)
        assert ("social", "positive") not in chosen and ("performance", "challenging") not in chosen
        assert chosen <= {
            ("check_user", "sympathetic"),
            ("performance", "sympathetic"),
            ("reward", "positive"),
            ("time", "positive"),
            ("performance", "positive"),
        }
