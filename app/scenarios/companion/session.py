"""One entertainment session of paper 002 (Section 4.3), as a pure state machine.

Each turn the user (half the time) picks an activity from the kiosk's category menu, or the robot
picks one by Boltzmann selection over the learned Q-values (temperature 5) with the less-visited
bonus, and announces it. The user may stop an activity (a kiosk button or a touch on the robot)
and confirm. When it ends, the condition decides whether the robot asks for a rating: C1 always,
C2 never, C3 half the time; the reward updates that activity's Q-value (Eq. 3). Sessions last at
least 20 minutes and end after the activity running at that point.

Methods take the time and return the events to log as `(type, payload)` pairs.
"""

from __future__ import annotations

import enum
import random
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from app.kit.errors import DomainError
from app.learning.preferences import (
    PreferenceQ,
    combined_reward,
    implicit_reward,
    typical_time,
)
from app.scenarios.companion.catalogue import ACTIVITIES, BY_NAME, CATEGORIES, Item, draw

Event = tuple[str, dict[str, Any]]


class FeedbackCondition(enum.StrEnum):
    """Paper 002, Section 4.2."""

    EXPLICIT = "explicit"  # C1: always asked; only the rating counts
    IMPLICIT = "implicit"  # C2: never asked; only the interaction metrics count
    COMBINED = "combined"  # C3: asked half the time; Eq. 6


class CompanionError(DomainError):
    """A refusal with its code (app/kit/errors.py)."""


@dataclass(frozen=True)
class CompanionSettings:
    session_s: float = 20 * 60.0  # at least 20 minutes, then the running activity finishes
    user_picks: float = 0.5  # the chance that the user chooses the next activity
    ask_combined: float = 0.5  # C3's chance of asking for a rating
    temperature: float = 5.0
    bonus: float = 1.0  # the less-visited bonus (see app.learning.preferences)
    alpha: float = 0.5
    menu_s: float = 60.0  # a menu left untouched this long: the robot chooses
    confirm_s: float = 30.0  # a stop not confirmed in this time: the activity carries on
    rating_s: float = 60.0  # a rating not given in this time: no explicit feedback
    time_scale: float = 1.0  # < 1 shortens every activity (demos on a real clock)


@dataclass
class Running:
    activity: str
    by: str  # user or robot
    items: list[Item]
    started_at: float
    seconds: float  # how long it runs if not stopped
    paused_at: float | None = None
    paused_s: float = 0.0
    shown: int = 0  # photos shown so far


@dataclass
class Companion:
    condition: FeedbackCondition
    learner: PreferenceQ
    history_s: dict[str, list[float]]  # execution times of each activity over all users
    recent: dict[str, list[int]]  # items each activity showed this user lately
    settings: CompanionSettings = field(default_factory=CompanionSettings)
    seed: int = 0
    rng: random.Random = field(init=False)
    np_rng: np.random.Generator = field(init=False)
    started_at: float = 0.0
    turn: str | None = None  # menu, running, confirm, rating
    turn_since: float = 0.0
    running: Running | None = None
    finished: dict[str, Any] | None = None  # the activity awaiting its rating
    done: bool = False
    activities: list[dict[str, Any]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.rng = random.Random(self.seed)
        self.np_rng = np.random.default_rng(self.seed)

    # -- turns ----------------------------------------------------------------------------

    def start(self, now: float) -> list[Event]:
        self.started_at = now
        return self._next_turn(now)

    def _next_turn(self, now: float) -> list[Event]:
        if now - self.started_at >= self.settings.session_s:
            self.done = True
            self.turn = None
            return [("companion_finished", self.summary(now))]
        self.turn_since = now
        if self.rng.random() < self.settings.user_picks:
            self.turn = "menu"
            menu = {c: [self._public(a) for a in ACTIVITIES if a.category == c] for c in CATEGORIES}
            return [("menu_opened", {"categories": menu, "timeout_s": self.settings.menu_s})]
        return self._robot_picks(now, reason="robot_turn")

    @staticmethod
    def _public(a: Any) -> dict[str, str]:
        return {"name": a.name, "category": a.category, "label": a.label}

    def _robot_picks(self, now: float, *, reason: str) -> list[Event]:
        p = self.learner.selection(self.settings.temperature, self.settings.bonus)
        activity = str(self.np_rng.choice(list(p), p=list(p.values())))
        label = BY_NAME[activity].label
        announced: Event = (
            "activity_announced",
            {
                "activity": activity,
                "label": label,
                "by": "robot",
                "reason": reason,
                "probability": p[activity],
                "probabilities": p,
                "text": f"Next, let's {BY_NAME[activity].do}.",
            },
        )
        return [announced, *self._begin(now, activity, by="robot")]

    def pick(self, now: float, activity: str) -> list[Event]:
        """The user's choice from the menu."""
        if self.turn != "menu":
            raise CompanionError("not_your_turn", "the menu is not open")
        if activity not in BY_NAME:
            raise CompanionError("unknown_activity", f"no activity {activity!r}")
        label = BY_NAME[activity].label
        chosen: Event = (
            "activity_announced",
            {"activity": activity, "label": label, "by": "user", "text": f"Good choice: {label}."},
        )
        return [chosen, *self._begin(now, activity, by="user")]

    def _begin(self, now: float, activity: str, *, by: str) -> list[Event]:
        recent = self.recent.setdefault(activity, [])
        items = draw(activity, recent=recent, rng=self.rng)
        recent.extend(i.number for i in items)
        seconds = sum(i.seconds for i in items) * self.settings.time_scale
        self.running = Running(activity, by, items, now, seconds)
        self.turn, self.turn_since = "running", now
        a = BY_NAME[activity]
        return [
            (
                "activity_started",
                {
                    "activity": activity,
                    "category": a.category,
                    "label": a.label,
                    "by": by,
                    "items": [i.public() for i in items],
                    "seconds": seconds,
                    "item_s": seconds / len(items),
                },
            )
        ]

    # -- stopping -------------------------------------------------------------------------

    def request_stop(self, now: float, *, source: str) -> list[Event]:
        """A touch on the robot's shoulder or the kiosk's stop button: pause and ask."""
        if self.turn != "running" or self.running is None:
            raise CompanionError("nothing_running", "no activity is running")
        self.running.paused_at = now
        self.turn, self.turn_since = "confirm", now
        doing = BY_NAME[self.running.activity].doing
        return [
            (
                "activity_paused",
                {"activity": self.running.activity, "source": source, "text": f"Stop {doing}?"},
            )
        ]

    def confirm_stop(self, now: float, *, stop: bool) -> list[Event]:
        if self.turn != "confirm" or self.running is None:
            raise CompanionError("nothing_to_confirm", "no stop is waiting for confirmation")
        if stop:
            return self._finish(now, completed=False)
        return self._resume(now)

    def _resume(self, now: float) -> list[Event]:
        assert self.running is not None and self.running.paused_at is not None
        self.running.paused_s += now - self.running.paused_at
        self.running.paused_at = None
        self.turn = "running"
        return [("activity_resumed", {"activity": self.running.activity})]

    # -- the end of an activity, and feedback ---------------------------------------------

    def _executed(self, now: float) -> float:
        r = self.running
        assert r is not None
        end = r.paused_at if r.paused_at is not None else now
        return end - r.started_at - r.paused_s

    def _finish(self, now: float, *, completed: bool) -> list[Event]:
        r = self.running
        assert r is not None
        execution_s = round(min(self._executed(now), r.seconds), 3)
        history = self.history_s.setdefault(r.activity, [])
        et = typical_time(execution_s, history)
        history.append(execution_s)
        self.finished = {
            "activity": r.activity,
            "by": r.by,
            "completed": completed,
            "execution_s": execution_s,
            "typical_time": et,
        }
        self.running = None
        events: list[Event] = [("activity_finished", dict(self.finished))]
        if self._ask():
            self.turn, self.turn_since = "rating", now
            question = f"How much did you like {BY_NAME[self.finished['activity']].doing}?"
            events.append(("rating_requested", {"activity": r.activity, "text": question}))
            return events
        return events + self._learn(now, explicit=None, asked=False)

    def _ask(self) -> bool:
        if self.condition is FeedbackCondition.EXPLICIT:
            return True
        if self.condition is FeedbackCondition.IMPLICIT:
            return False
        return self.rng.random() < self.settings.ask_combined

    def rate(self, now: float, rating: int) -> list[Event]:
        """The answer to "how much did you like...?", 0 to 5 (Eq. 4)."""
        if self.turn != "rating":
            raise CompanionError("not_asked", "no rating was asked for")
        if isinstance(rating, bool) or not isinstance(rating, int) or not 0 <= rating <= 5:
            raise CompanionError(
                "invalid_rating", f"a rating is a whole number 0-5, got {rating!r}"
            )
        return self._learn(now, explicit=rating, asked=True)

    def _learn(self, now: float, *, explicit: int | None, asked: bool) -> list[Event]:
        f = self.finished
        assert f is not None
        implicit = implicit_reward(f["by"] == "user", f["completed"], f["typical_time"])
        if self.condition is FeedbackCondition.EXPLICIT:
            reward = None if explicit is None else float(explicit)
        elif self.condition is FeedbackCondition.IMPLICIT:
            reward = implicit
        else:
            reward = combined_reward(implicit, explicit)
        before = self.learner.q[f["activity"]]
        after = before if reward is None else self.learner.update(f["activity"], reward)
        record = {
            **f,
            "asked": asked,
            "explicit": explicit,
            "implicit": implicit,
            "reward": reward,
            "q_before": before,
            "q_after": after,
            "updates": self.learner.updates[f["activity"]],
        }
        self.activities.append(record)
        self.finished = None
        return [("q_updated", record), *self._next_turn(now)]

    # -- time -----------------------------------------------------------------------------

    def tick(self, now: float) -> list[Event]:
        """Timers: photos changing, the end of an activity, menus, stops and ratings left alone."""
        s = self.settings
        waited = now - self.turn_since
        if self.done or self.turn is None:
            return []
        if self.turn == "menu" and waited >= s.menu_s:
            return self._robot_picks(now, reason="menu_timeout")
        if self.turn == "confirm" and waited >= s.confirm_s:
            return self._resume(now)
        if self.turn == "rating" and waited >= s.rating_s:
            return [("rating_timeout", {}), *self._learn(now, explicit=None, asked=True)]
        if self.turn != "running" or self.running is None:
            return []
        r = self.running
        executed = self._executed(now)
        events: list[Event] = []
        per_item = r.seconds / len(r.items)
        while r.shown < len(r.items) and executed >= r.shown * per_item:
            events.append(("item_shown", {"index": r.shown, **r.items[r.shown].public()}))
            r.shown += 1
        if executed >= r.seconds:
            events += self._finish(now, completed=True)
        return events

    def view(self, now: float) -> dict[str, Any]:
        view: dict[str, Any] = {
            "turn": self.turn,
            "done": self.done,
            "elapsed_s": now - self.started_at,
        }
        if self.running is not None:
            r = self.running
            view["running"] = {
                "activity": r.activity,
                "label": BY_NAME[r.activity].label,
                "category": BY_NAME[r.activity].category,
                "items": [i.public() for i in r.items],
                "executed_s": self._executed(now),
                "seconds": r.seconds,
                "paused": r.paused_at is not None,
            }
        if self.turn == "menu":
            view["menu"] = {
                c: [self._public(a) for a in ACTIVITIES if a.category == c] for c in CATEGORIES
            }
        if self.turn == "rating" and self.finished is not None:
            view["rating_for"] = self.finished["activity"]
        return view

    def summary(self, now: float) -> dict[str, Any]:
        return {
            "condition": self.condition.value,
            "seconds": round(now - self.started_at, 3),
            "activities": len(self.activities),
            "by_user": sum(a["by"] == "user" for a in self.activities),
            "aborted": sum(not a["completed"] for a in self.activities),
            "q": self.learner.q,
            "updates": dict(self.learner.updates),
        }
