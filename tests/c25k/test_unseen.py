"""Issue 33, item 1: a learner suggestion that no instructor could see never runs by timeout.

The paper's passive acceptance (a timeout runs the suggestion, reward 0) reads silence as
consent; with two runners on one tablet, 6 of 9 suggestions for the one not shown ran. Here
the coach's machine on a simulated clock, the moderator, and the record of screens; the tablet
and two live sessions are in tests/browser/test_instructors_day.py.
"""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from app.learning.rewards import Validation
from app.moderation.moderator import ActionModerator, Answer, ModerationError
from app.moderation.screens import LEASE_S, MAX_SCREENS, SEEN_S, Screens
from app.robot.vocabulary import EYE_COLOUR, SAY
from app.scenarios.c25k.coaching import Coaching
from app.sessions.engine import EngineSettings
from tests.c25k.conftest import START, Shared, coaching, kinds, tick
from tests.moderation.test_moderator import social, task

LIVE = EngineSettings(unseen_never_runs=True)


@dataclass
class Beats:
    """The lease's monotonic clock, moved by hand."""

    at: float = 1000.0

    def __call__(self) -> float:
        return self.at


def live() -> Coaching:
    run = coaching()
    run.shared = Shared(settings=LIVE)
    return run


def decisions_of(run: Coaching, start: float, end: float) -> list[tuple[dict, tuple, list]]:
    """Tick from `start` to `end` (2 Hz); each decision with its examples and the commands."""
    found = []
    at = start
    while at <= end:
        batch = tick(run, at)
        found += [(p, e, batch.commands) for k, p, e in batch.events if k == "decision"]
        at += 0.5
    return found


class TestScreens:
    def test_a_session_nobody_shows_is_not_seen(self):
        assert Screens().seen(50.0) is False

    def test_seen_after_two_seconds_on_a_visible_screen(self):
        screens = Screens(lease_clock=Beats())
        screens.show("tablet-1", visible=True, now=10.0)
        assert screens.seen(10.0 + SEEN_S - 0.5) is False  # 1.5 s: not yet read
        assert screens.seen(10.0 + SEEN_S) is True

    def test_a_hidden_page_or_another_tab_is_unseen_at_once(self):
        screens = Screens(lease_clock=Beats())
        screens.show("tablet-1", visible=True, now=10.0)
        screens.show("tablet-1", visible=False, now=20.0)
        assert screens.seen(20.0) is False
        screens.show("tablet-1", visible=True, now=21.0)  # back: two seconds to see again
        assert screens.seen(22.5) is False and screens.seen(23.0) is True

    def test_a_tablet_that_stops_beating_lapses_and_starts_afresh(self):
        beats = Beats()
        screens = Screens(lease_clock=beats)
        screens.show("tablet-1", visible=True, now=10.0)
        beats.at += LEASE_S
        assert screens.seen(30.0) is True  # the lease's last instant
        beats.at += 0.1
        assert screens.seen(30.0) is False  # 5.1 s of silence: a closed lid, a dropped socket
        screens.show("tablet-1", visible=True, now=31.0)
        assert screens.seen(32.0) is False  # a new showing, not the old one renewed
        assert screens.seen(33.0) is True

    def test_another_tablet_keeps_it_seen_and_the_count_is_bounded(self):
        beats = Beats()
        screens = Screens(lease_clock=beats)
        screens.show("tablet-1", visible=True, now=0.0)
        screens.show("tablet-2", visible=True, now=0.0)
        screens.show("tablet-1", visible=False, now=5.0)
        assert screens.seen(5.0) is True
        for i in range(40):
            beats.at += 0.01
            screens.show(f"tab-{i:04}", visible=True, now=6.0)
        assert len(screens.shown) == MAX_SCREENS


class TestModerator:
    def test_an_unseen_learner_suggestion_neither_runs_nor_teaches(self):
        m = ActionModerator(timeout_s=6, max_doublings=3)
        m.offer(social(), now=0)
        (pending,) = m.release(0, speaking=False)
        resolution = m.expire(6, seen=False)
        assert resolution is not None
        assert (resolution.outcome, resolution.validation, resolution.execute) == (
            "unseen",
            None,
            False,
        )
        assert m.unanswered == 0  # the instructor was not asked: the gap is not doubled
        with pytest.raises(ModerationError, match="already unseen"):
            m.answer(pending.id, Answer.ACCEPT, now=7)

    def test_an_unseen_run_still_runs_on_time_and_teaches_nothing(self):
        m = ActionModerator(timeout_s=6)
        m.offer(task(), now=0)
        m.release(0, speaking=False)
        resolution = m.expire(6, seen=False)
        assert resolution is not None
        assert (resolution.outcome, resolution.validation, resolution.execute) == (
            "unseen",
            None,
            True,
        )

    def test_a_seen_timeout_is_the_papers_passive_acceptance(self):
        m = ActionModerator(timeout_s=6)
        m.offer(social(), now=0)
        m.release(0, speaking=False)
        resolution = m.expire(6, seen=True)
        assert resolution is not None
        assert (resolution.validation, resolution.execute) == (Validation.PASSIVE_ACCEPTED, True)


class TestCoaching:
    def test_the_warm_up_cue_nobody_saw_runs_and_teaches_nothing(self):
        run = live()
        (decision, examples, commands), *_ = decisions_of(run, START + 0.5, START + 6.5)
        assert (decision["outcome"], decision["reward"], list(examples)) == ("unseen", None, [])
        assert [name for name, _ in commands] == [EYE_COLOUR, SAY]  # the programme keeps time
        assert run.stats.instances == 0

    def test_a_learner_suggestion_off_screen_does_not_run_and_on_screen_passes(self):
        run = live()
        tick(run, START + 0.5)  # the warm-up's walk waits: it times out unseen at 106.5
        run.initiate(START + 5.0, "time", "positive")  # an exemplar: +1, similarity near 1
        instances = run.stats.instances
        executed = run.stats.executed
        found = decisions_of(run, START + 5.5, START + 40.0)
        unseen = [d for d, _, _ in found if d["origin"] == "learner"]
        assert unseen and {d["outcome"] for d in unseen} == {"unseen"}
        assert all(not e and not c for d, e, c in found if d["origin"] == "learner")
        cues = sum(d["origin"] == "programme" for d, _, _ in found)  # the walk ran, in time
        assert (run.stats.instances, run.stats.executed) == (instances, executed + cues)
        # The instructor shows this runner: the next one is seen for its 6 s and passes.
        run.screens.show("tablet-1", visible=True, now=START + 40.0)
        later = [d for d, _, _ in decisions_of(run, START + 40.5, START + 80.0)]
        assert "passive_accepted" in {d["outcome"] for d in later if d["origin"] == "learner"}

    def test_without_screens_every_timeout_is_passive_as_in_the_paper(self):
        run = coaching()  # EngineSettings' default: simulations replicate the paper
        (decision, _, _), *_ = decisions_of(run, START + 0.5, START + 6.5)
        assert decision["outcome"] == "passive_accepted"


class TestGridAnswersTheSuggestion:
    """Item 4: the instructor tapped Check In on the grid while the learner suggested it; the
    suggestion timed out two seconds later and the robot asked again."""

    def _pending_time(self) -> Coaching:
        run = coaching()
        tick(run, START + 0.5)
        run.initiate(START + 5.0, "time", "positive")
        at = START + 5.5
        while (
            run.moderator.pending is None
            or run.moderator.pending.candidate.origin.value != "learner"
        ):
            tick(run, at)
            at += 0.5
        assert run.moderator.pending.candidate.action_type == "time"
        self.at = at
        return run

    def test_initiating_what_is_suggested_accepts_it(self):
        run = self._pending_time()
        pending = run.moderator.pending
        batch = run.initiate(self.at, "time", "positive")
        decision = next(p for k, p, _ in batch.events if k == "decision")
        assert (decision["id"], decision["outcome"], decision["reward"]) == (
            pending.id,
            "accepted",
            1,
        )
        assert kinds(batch).count("action_executed") == 1  # once, not twice
        assert run.moderator.pending is None
        assert all(
            d["outcome"] != "passive_accepted"
            for d, _, _ in decisions_of(run, self.at, self.at + 8)
        )

    def test_initiating_something_else_ends_it_untaught(self):
        run = self._pending_time()
        pending = run.moderator.pending
        batch = run.initiate(self.at, "reward", "positive")
        outcomes = [
            (p["id"], p["outcome"], p["trained"]) for k, p, _ in batch.events if k == "decision"
        ]
        assert outcomes == [(pending.id, "withdrawn", False), (None, "initiated", True)]
        with pytest.raises(ModerationError, match="already withdrawn"):
            run.answer(self.at + 1, pending.id, Answer.ACCEPT)
