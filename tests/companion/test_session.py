"""A companion session (paper 002, Sections 4.3-4.4) on its own: turns, stops, feedback, Q."""

from __future__ import annotations

import pytest

from app.learning.preferences import PreferenceQ
from app.scenarios.companion.catalogue import ACTIVITIES, NO_REPEAT, PHOTO_ITEMS, draw
from app.scenarios.companion.session import (
    Companion,
    CompanionError,
    CompanionSettings,
    FeedbackCondition,
)

NAMES = [a.name for a in ACTIVITIES]


def companion(condition: FeedbackCondition, **settings: float) -> Companion:
    return Companion(
        condition=condition,
        learner=PreferenceQ(NAMES),
        history_s={},
        recent={},
        settings=CompanionSettings(**settings),  # type: ignore[arg-type]
        seed=3,
    )


def run_to_end(c: Companion, now: float) -> tuple[float, list[tuple[str, dict]]]:
    events: list[tuple[str, dict]] = []
    while c.turn == "running":
        now += 1.0
        events += c.tick(now)
    return now, events


class TestCatalogue:
    def test_fifteen_activities_in_three_categories(self) -> None:
        assert len(ACTIVITIES) == 15
        assert [
            sum(a.category == c for a in ACTIVITIES) for c in ("photos", "videos", "music")
        ] == [4, 5, 6]

    def test_photos_show_eight_items_and_the_last_five_do_not_come_back(self) -> None:
        import random

        recent: list[int] = []
        rng = random.Random(0)
        for _ in range(30):
            items = draw("animals", recent=recent, rng=rng)
            assert len(items) == PHOTO_ITEMS
            assert not {i.number for i in items} & set(recent[-NO_REPEAT:])
            recent += [i.number for i in items]
        song = draw("latin", recent=[], rng=rng)
        assert len(song) == 1 and 150 <= song[0].seconds <= 210  # about three minutes


class TestTurns:
    def test_user_and_robot_each_choose_about_half_the_turns(self) -> None:
        users = 0
        for seed in range(400):
            c = Companion(
                condition=FeedbackCondition.IMPLICIT,
                learner=PreferenceQ(NAMES),
                history_s={},
                recent={},
                seed=seed,
            )
            c.start(0.0)
            users += c.turn == "menu"
        assert 160 <= users <= 240  # 0.5 +- about 4 standard deviations over 400 turns

    def test_the_robot_announces_its_boltzmann_choice(self) -> None:
        c = companion(FeedbackCondition.IMPLICIT, user_picks=0.0)
        events = c.start(0.0)
        kinds = [k for k, _ in events]
        assert kinds == ["activity_announced", "activity_started"]
        announced = events[0][1]
        assert announced["by"] == "robot"
        assert announced["probabilities"] == pytest.approx(dict.fromkeys(NAMES, 1 / 15))

    def test_a_menu_left_alone_is_the_robots_turn(self) -> None:
        c = companion(FeedbackCondition.IMPLICIT, user_picks=1.0)
        c.start(0.0)
        assert c.turn == "menu"
        assert c.tick(59.0) == []
        events = c.tick(60.0)
        assert events[0][1]["reason"] == "menu_timeout"

    def test_a_user_pick_must_be_a_known_activity_on_an_open_menu(self) -> None:
        c = companion(FeedbackCondition.IMPLICIT, user_picks=1.0)
        c.start(0.0)
        with pytest.raises(CompanionError):
            c.pick(1.0, "opera")
        c.pick(1.0, "cooking")
        with pytest.raises(CompanionError):
            c.pick(2.0, "cooking")


class TestFeedback:
    def test_c2_never_asks_and_learns_eq_5(self) -> None:
        c = companion(FeedbackCondition.IMPLICIT, user_picks=1.0)
        c.start(0.0)
        c.pick(0.0, "animals")  # 8 photos, 40 s
        _, events = run_to_end(c, 0.0)
        kinds = [k for k, _ in events]
        assert kinds.count("item_shown") == 8
        assert "rating_requested" not in kinds
        update = next(p for k, p in events if k == "q_updated")
        # US = 1 (the user chose), AR = 1 (completed), ET = 1 (no history yet): 2 + 2 + 1 = 5
        assert update["implicit"] == 5.0 and update["reward"] == 5.0
        assert update["q_after"] == 5.0  # 5 + 0.5 (5 - 5)

    def test_c1_always_asks_and_learns_the_rating_alone(self) -> None:
        c = companion(FeedbackCondition.EXPLICIT, user_picks=1.0)
        c.start(0.0)
        c.pick(0.0, "noise")
        now, events = run_to_end(c, 0.0)
        assert events[-1][0] == "rating_requested"
        assert events[-1][1]["text"] == "How much did you like listening to some noise?"
        update = next(p for k, p in c.rate(now + 2, 1) if k == "q_updated")
        assert update["reward"] == 1.0
        assert update["q_after"] == 3.0  # 5 + 0.5 (1 - 5)

    def test_c3_averages_a_rating_with_the_implicit_reward(self) -> None:
        c = companion(FeedbackCondition.COMBINED, user_picks=1.0, ask_combined=1.0)
        c.start(0.0)
        c.pick(0.0, "sad")
        c.tick(1.0)
        c.request_stop(10.0, source="kiosk")
        events = c.confirm_stop(12.0, stop=True)
        finished = next(p for k, p in events if k == "activity_finished")
        assert finished["completed"] is False and finished["execution_s"] == 10.0
        update = next(p for k, p in c.rate(14.0, 2) if k == "q_updated")
        # implicit: US 1, AR 0 (stopped), ET 1 (no history) = 3; Eq. 6: (2 + 3) / 2 = 2.5
        assert update["implicit"] == 3.0
        assert update["reward"] == 2.5
        assert update["q_after"] == 3.75  # 5 + 0.5 (2.5 - 5)

    def test_c3_without_asking_is_the_implicit_reward(self) -> None:
        c = companion(FeedbackCondition.COMBINED, user_picks=0.0, ask_combined=0.0)
        activity = c.start(0.0)[0][1]["activity"]
        events: list[tuple[str, dict]] = []
        now = 0.0
        while not any(k == "q_updated" for k, _ in events):
            now += 1.0
            events += c.tick(now)
        update = next(p for k, p in events if k == "q_updated")
        assert update["activity"] == activity and update["asked"] is False
        assert update["reward"] == 3.0  # US 0 (the robot chose), AR 1, ET 1
        assert update["q_after"] == 4.0  # 5 + 0.5 (3 - 5)

    def test_execution_time_outside_one_sd_of_all_users_is_not_typical(self) -> None:
        c = companion(FeedbackCondition.IMPLICIT, user_picks=1.0)
        c.history_s["animals"] = [40.0, 40.0, 38.0, 42.0]  # mu 40, sigma 1.41
        c.start(0.0)
        c.pick(0.0, "animals")
        c.tick(0.0)
        c.request_stop(20.0, source="robot_touch")
        events = c.confirm_stop(21.0, stop=True)
        update = next(p for k, p in events if k == "q_updated")
        assert update["typical_time"] is False
        assert update["implicit"] == 2.0  # US 1, AR 0, ET 0

    def test_a_rating_not_given_leaves_c1_unchanged(self) -> None:
        c = companion(FeedbackCondition.EXPLICIT, user_picks=1.0)
        c.start(0.0)
        c.pick(0.0, "animals")
        now, _ = run_to_end(c, 0.0)
        events = c.tick(now + 60.0)
        assert events[0][0] == "rating_timeout"
        update = next(p for k, p in events if k == "q_updated")
        assert update["reward"] is None and c.learner.updates["animals"] == 0

    @pytest.mark.parametrize("rating", [-1, 6, 2.5, True])
    def test_ratings_are_whole_numbers_zero_to_five(self, rating: object) -> None:
        c = companion(FeedbackCondition.EXPLICIT, user_picks=1.0)
        c.start(0.0)
        c.pick(0.0, "animals")
        now, _ = run_to_end(c, 0.0)
        with pytest.raises(CompanionError):
            c.rate(now, rating)  # type: ignore[arg-type]
        assert c.turn == "rating"


class TestStopping:
    def test_a_stop_not_confirmed_carries_on_and_the_pause_does_not_count(self) -> None:
        c = companion(FeedbackCondition.IMPLICIT, user_picks=1.0)
        c.start(0.0)
        c.pick(0.0, "animals")
        c.tick(0.0)
        c.request_stop(10.0, source="kiosk")
        assert c.tick(39.0) == []
        assert [k for k, _ in c.tick(40.0)] == ["activity_resumed"]
        # 10 s before the pause, 30 s paused: the 40 s of photos end at 70 s, not 40 s
        assert not any(k == "activity_finished" for k, _ in c.tick(69.0))
        assert any(k == "activity_finished" for k, _ in c.tick(70.0))

    def test_nothing_to_stop_between_activities(self) -> None:
        c = companion(FeedbackCondition.IMPLICIT, user_picks=1.0)
        c.start(0.0)
        with pytest.raises(CompanionError):
            c.request_stop(1.0, source="kiosk")


class TestSessionLength:
    def test_the_session_ends_after_the_activity_running_at_twenty_minutes(self) -> None:
        c = companion(FeedbackCondition.IMPLICIT, user_picks=0.0)
        events = c.start(0.0)
        now = 0.0
        last_start = 0.0
        while not c.done:
            now += 1.0
            for kind, _ in (step := c.tick(now)):
                if kind == "activity_started":
                    last_start = now
            events += step
        assert now >= 20 * 60
        assert last_start < 20 * 60  # nothing started after the 20 minutes
        summary = events[-1][1]
        assert events[-1][0] == "companion_finished"
        assert summary["activities"] == sum(k == "q_updated" for k, _ in events)


class TestWords:
    """What the robot says reads as a sentence (issue 33, item 13)."""

    def test_a_video_is_watched_and_noise_listened_to(self) -> None:
        from app.scenarios.companion.catalogue import BY_NAME

        assert BY_NAME["comedy"].doing == "watching a comedy sketch"
        assert BY_NAME["noise"].do == "listen to some noise"
        assert BY_NAME["animals"].doing == "looking at photos of animals"

    def test_the_robot_announces_and_asks_in_whole_sentences(self) -> None:
        c = companion(FeedbackCondition.EXPLICIT, user_picks=0.0)
        events = c.start(0.0)
        announced = next(p for k, p in events if k == "activity_announced")
        assert announced["text"].startswith("Next, let's ")
        assert "enjoy" not in announced["text"]
