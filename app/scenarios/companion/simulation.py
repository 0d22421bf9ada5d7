"""Simulated users for the activity companion: C1, C2 and C3 compared on the same people.

A user has a true liking for each activity (0-5); their survey is that liking rounded, with the
error a questionnaire carries (sd 0.5). When they choose, they mostly choose what they like; an
activity they dislike they often stop part way (the less they like it, the sooner and likelier);
asked for a rating they answer their liking, rounded, with some noise (sd 0.6).
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from app.learning.preferences import PreferenceQ
from app.scenarios.companion.catalogue import ACTIVITIES, BY_NAME
from app.scenarios.companion.evaluation import Rated, evaluate
from app.scenarios.companion.session import (
    Companion,
    CompanionSettings,
    Event,
    FeedbackCondition,
)

STEP_S = 1.0


@dataclass
class SimulatedUser:
    liking: dict[str, float]
    survey: dict[str, int]
    rng: random.Random

    def choose(self, menu: dict[str, list[dict[str, str]]]) -> str:
        names = [a["name"] for group in menu.values() for a in group]
        weights = [math.exp(self.liking[n]) for n in names]  # mostly what they like
        return self.rng.choices(names, weights=weights)[0]

    def stops_after(self, activity: str, seconds: float) -> float | None:
        """When, into the activity, they stop it; None if they let it run."""
        dislike = 1 - self.liking[activity] / 5
        if self.rng.random() < dislike**2:
            return seconds * self.rng.uniform(0.1, 0.6) * (1 - dislike / 2)
        return None

    def rating(self, activity: str) -> int:
        return max(0, min(5, round(self.liking[activity] + self.rng.gauss(0, 0.6))))


def make_user(seed: int) -> SimulatedUser:
    rng = random.Random(f"companion-user:{seed}")
    liking = {a.name: rng.uniform(0.5, 5.0) for a in ACTIVITIES}
    liking["sad"] = rng.uniform(0.0, 2.0)  # the two the paper expected people to dislike
    liking["noise"] = rng.uniform(0.0, 1.5)
    survey = {a: max(0, min(5, round(v + rng.gauss(0, 0.5)))) for a, v in liking.items()}
    return SimulatedUser(liking, survey, random.Random(f"companion-acts:{seed}"))


def run_user(
    user: SimulatedUser,
    *,
    condition: FeedbackCondition,
    sessions: int,
    history_s: dict[str, list[float]],
    seed: int,
    settings: CompanionSettings | None = None,
) -> dict[str, Any]:
    learner = PreferenceQ([a.name for a in ACTIVITIES])
    recent: dict[str, list[int]] = {}
    total_s = 0.0
    for n in range(sessions):
        c = Companion(
            condition=condition,
            learner=learner,
            history_s=history_s,
            recent=recent,
            settings=settings or CompanionSettings(),
            seed=seed * 1000 + n,
        )
        now = 0.0
        events = c.start(now)
        stop_at: float | None = None
        while not c.done:
            for kind, payload in events:
                if kind == "menu_opened":
                    events_pick = c.pick(now + 3.0, user.choose(payload["categories"]))
                    now += 3.0
                    events = events_pick
                    break
                if kind == "activity_started":
                    after = user.stops_after(payload["activity"], payload["seconds"])
                    stop_at = None if after is None else now + after
                if kind == "rating_requested":
                    now += 4.0
                    events = c.rate(now, user.rating(payload["activity"]))
                    break
            else:
                now += STEP_S
                if stop_at is not None and now >= stop_at and c.turn == "running":
                    stop_at = None
                    c.request_stop(now, source="kiosk")
                    events = c.confirm_stop(now + 2.0, stop=True)
                    now += 2.0
                else:
                    events = c.tick(now)
        total_s += c.summary(now)["seconds"]
    return {
        "condition": condition.value,
        "survey": user.survey,
        "q": learner.q,
        "updates": learner.updates,
        "seconds": total_s,
    }


def compare(
    *,
    users: int,
    sessions: int,
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """C1, C2 and C3, each over the same `users` simulated people, `sessions` sessions each."""
    runs: list[dict[str, Any]] = []
    history: dict[FeedbackCondition, dict[str, list[float]]] = {c: {} for c in FeedbackCondition}
    for n in range(users):
        if progress is not None:
            progress(n, users)
        for condition in FeedbackCondition:
            user = make_user(seed * 100_003 + n)
            runs.append(
                run_user(
                    user,
                    condition=condition,
                    sessions=sessions,
                    history_s=history[condition],
                    seed=seed * 100_003 + n,
                )
            )
    report = evaluate([Rated(user=str(n), **run) for n, run in enumerate(runs)])
    report |= {"users_per_condition": users, "sessions_per_user": sessions, "seed": seed}
    return report


__all__ = ["BY_NAME", "Event", "compare", "make_user", "run_user"]
