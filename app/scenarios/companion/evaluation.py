"""Paper 002's evaluation (Section 4.6): how close the learned Q-values come to the survey.

Per user: RMSE and Spearman's rho between their initial survey ratings and the Q-values learned,
over all 15 activities and per category; per condition, the mean over its users (as the paper's
Tables 2 and 3 report). Then whether the condition changed engagement (one-way ANOVA on each
user's interaction time) or how often activities were updated (Kruskal-Wallis per category).
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from scipy import stats

from app.scenarios.companion.catalogue import CATEGORIES, in_category


def rmse(observed: Sequence[float], predicted: Sequence[float]) -> float:
    o, p = np.asarray(observed, dtype=float), np.asarray(predicted, dtype=float)
    return float(np.sqrt(np.mean((o - p) ** 2)))


def spearman(
    observed: Sequence[float], predicted: Sequence[float]
) -> tuple[float | None, float | None]:
    """Spearman's rho and its two-sided p; None where a side is constant (rho is undefined)."""
    if len(set(observed)) < 2 or len(set(predicted)) < 2:
        return None, None
    result = stats.spearmanr(observed, predicted)
    return float(result.statistic), float(result.pvalue)


def user_scores(survey: Mapping[str, float], q: Mapping[str, float]) -> dict[str, dict[str, Any]]:
    """RMSE and Spearman for one user, over all activities and per category."""
    groups = {"all": [a for a in survey if a in q]}
    groups |= {c: [a for a in in_category(c) if a in survey and a in q] for c in CATEGORIES}
    scores: dict[str, dict[str, Any]] = {}
    for name, names in groups.items():
        o = [float(survey[a]) for a in names]
        p = [float(q[a]) for a in names]
        rho, p_value = spearman(o, p)
        scores[name] = {
            "rmse": rmse(o, p) if names else None,
            "spearman": rho,
            "spearman_p": p_value,
        }
    return scores


def _mean(values: Sequence[float | None]) -> float | None:
    known = [v for v in values if v is not None and math.isfinite(v)]
    return statistics.fmean(known) if known else None


def by_condition(users: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Each user is `{"condition", "survey", "q", "updates", "seconds"}`; the paper's tables."""
    conditions = sorted({u["condition"] for u in users})
    report: dict[str, Any] = {"conditions": {}}
    for c in conditions:
        mine = [u for u in users if u["condition"] == c]
        scored = [user_scores(u["survey"], u["q"]) for u in mine]
        report["conditions"][c] = {
            "users": len(mine),
            **{
                group: {
                    "rmse": _mean([s[group]["rmse"] for s in scored]),
                    "spearman": _mean([s[group]["spearman"] for s in scored]),
                }
                for group in ("all", *CATEGORIES)
            },
            "mean_seconds": _mean([u["seconds"] for u in mine]),
        }
    samples = [[float(u["seconds"]) for u in users if u["condition"] == c] for c in conditions]
    if len(samples) >= 2 and all(len(s) >= 2 for s in samples):
        f = stats.f_oneway(*samples)
        report["engagement_anova"] = {"f": float(f.statistic), "p": float(f.pvalue)}
        report["updates_kruskal"] = {}
        for category in CATEGORIES:
            groups = [
                [
                    float(u["updates"].get(a, 0))
                    for u in users
                    if u["condition"] == c
                    for a in in_category(category)
                ]
                for c in conditions
            ]
            if len({v for g in groups for v in g}) < 2:
                report["updates_kruskal"][category] = None  # every count equal: nothing to test
                continue
            h = stats.kruskal(*groups)
            report["updates_kruskal"][category] = {"h": float(h.statistic), "p": float(h.pvalue)}
    return report
