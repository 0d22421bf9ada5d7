"""Paper 002's evaluation (Section 4.6): how close the learned Q-values come to the survey.

Two ways to summarise a condition, both given and both labelled:

- `pooled`, the paper's (Tables 2 and 3, recomputed from its appendix): every (survey, Q) pair of
  the condition's users together, one RMSE and one Spearman's rho over them, over all 15
  activities and per category.
- `per_user`: each user's RMSE and rho first, then their mean over the condition's users (a user
  whose ratings in a category are all equal has no rho there and is left out of that mean).

Then whether the condition changed engagement (one-way ANOVA on each user's interaction time) or
how often activities were updated (Kruskal-Wallis per category). Spearman's p is exact below 10
points (app/kit/exact.py); every figure says its method.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import stats

from app.kit.exact import spearman
from app.scenarios.companion.catalogue import CATEGORIES, in_category

GROUPS = ("all", *CATEGORIES)
NO_RATINGS = "none: no ratings"  # a category none of the users rated
NONE_RATED = {"spearman_method": NO_RATINGS, "n": 0}
METHODS = {
    "pooled": "paper 002 (Tables 2 and 3): all (survey, Q) pairs of a condition's users together",
    "per_user": "each user's RMSE and Spearman's rho, then their mean over the condition's users",
    "rmse": "root mean squared error between survey rating and learned Q-value",
}


@dataclass(frozen=True)
class Rated:
    """One user's survey and learned Q-values; updates and seconds when the log has them."""

    user: str
    condition: str
    survey: Mapping[str, float]
    q: Mapping[str, float]
    updates: Mapping[str, int] = field(default_factory=dict)
    seconds: float | None = None


def rmse(observed: Sequence[float], predicted: Sequence[float]) -> float:
    o, p = np.asarray(observed, dtype=float), np.asarray(predicted, dtype=float)
    return float(np.sqrt(np.mean((o - p) ** 2)))


def _pairs(user: Rated, group: str) -> list[tuple[float, float]]:
    names = list(user.survey) if group == "all" else in_category(group)
    return [
        (float(user.survey[a]), float(user.q[a])) for a in names if a in user.survey and a in user.q
    ]


def score(pairs: Sequence[tuple[float, float]]) -> dict[str, Any]:
    """RMSE and Spearman's rho (with p and its method) over (survey, Q) pairs."""
    if not pairs:  # not a test that could not run: there was nothing to test
        return {"rmse": None, "spearman": None, "spearman_p": None, **NONE_RATED}
    o, p = [a for a, _ in pairs], [b for _, b in pairs]
    rho = spearman(o, p)
    return {
        "rmse": rmse(o, p),
        "spearman": rho.rho,
        "spearman_p": rho.p_value,
        "spearman_method": rho.method,
        "n": len(pairs),
    }


def user_scores(survey: Mapping[str, float], q: Mapping[str, float]) -> dict[str, dict[str, Any]]:
    """RMSE and Spearman for one user, over all activities and per category."""
    user = Rated("", "", survey, q)
    return {group: score(_pairs(user, group)) for group in GROUPS}


def _mean(values: Sequence[float | None]) -> float | None:
    known = [v for v in values if v is not None and math.isfinite(v)]
    return statistics.fmean(known) if known else None


def pooled(users: Sequence[Rated]) -> dict[str, dict[str, Any]]:
    """Per condition and group, one score over every pair of the condition's users."""
    return {
        c: {g: score([x for u in users if u.condition == c for x in _pairs(u, g)]) for g in GROUPS}
        for c in _conditions(users)
    }


def per_user(users: Sequence[Rated]) -> dict[str, dict[str, Any]]:
    """Per condition and group, the mean of the users' own scores."""
    report: dict[str, dict[str, Any]] = {}
    for c in _conditions(users):
        scored = [user_scores(u.survey, u.q) for u in users if u.condition == c]
        report[c] = {}
        for g in GROUPS:
            rmses = [s[g]["rmse"] for s in scored if s[g]["rmse"] is not None]
            rhos = [s[g]["spearman"] for s in scored if s[g]["spearman"] is not None]
            report[c][g] = {
                "rmse": _mean(rmses),
                "spearman": _mean(rhos),
                "spearman_p": None,  # a mean of correlations has no p of its own
                "n": len(rmses),  # users with a score in this group
                "spearman_users": len(rhos),  # of them, those whose rho is defined
            }
    return report


def _conditions(users: Sequence[Rated]) -> list[str]:
    return sorted({u.condition for u in users})


def tests(users: Sequence[Rated]) -> dict[str, Any]:
    """Engagement (ANOVA on time with the robot) and updates (Kruskal-Wallis per category)."""
    conditions = _conditions(users)
    timed = [u for u in users if u.seconds is not None]
    samples = [[float(u.seconds or 0) for u in timed if u.condition == c] for c in conditions]
    found: dict[str, Any] = {"engagement_anova": None, "updates_kruskal": None}
    if len(samples) < 2 or not all(len(s) >= 2 for s in samples):
        return found  # no times (an imported file) or a condition with fewer than 2 users
    f = stats.f_oneway(*samples)
    found["engagement_anova"] = {
        "f": float(f.statistic),
        "p": float(f.pvalue),
        "method": "one-way ANOVA on each user's seconds with the robot (SciPy f_oneway)",
        "mean_seconds": {c: statistics.fmean(s) for c, s in zip(conditions, samples, strict=True)},
    }
    kruskal: dict[str, Any] = {}
    for category in CATEGORIES:
        groups = [
            [
                float(u.updates.get(a, 0))
                for u in timed
                if u.condition == c
                for a in in_category(category)
            ]
            for c in conditions
        ]
        if len({v for g in groups for v in g}) < 2:
            kruskal[category] = None  # every count equal: nothing to test
            continue
        h = stats.kruskal(*groups)
        kruskal[category] = {
            "h": float(h.statistic),
            "p": float(h.pvalue),
            "method": "Kruskal-Wallis H on the update counts of the category's activities",
        }
    found["updates_kruskal"] = kruskal
    return found


def evaluate(users: Sequence[Rated]) -> dict[str, Any]:
    """The whole evaluation: pooled (the paper's), per user, and the tests, with their methods."""
    return {
        "methods": METHODS,
        "users": {c: sum(u.condition == c for u in users) for c in _conditions(users)},
        "pooled": pooled(users),
        "per_user": per_user(users),
        "tests": tests(users),
    }
