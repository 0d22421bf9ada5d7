"""A suggestion's "why" in the instructor's words (issues 16 and 23): the ranges of the tree
learner's leaf said in C25K's terms ("in a run, halfway or further in, 30 s or more after the
robot last acted"), with how often the instructor chose this there, for the tablet's card. The
learner's own figures stay in `why`, one tap away.

Only the C25K scenario knows what its features mean, so the phrasing lives here; the learner
hands over its path as (feature, low, high, missing) ranges.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from app.learning.dual import Decision
from app.learning.tree import Condition, TreeExplanation, edge

Range = tuple[float, float, bool | None]  # low, high, missing (None: not asked)


def _pct(v: float) -> str:
    return f"{round(100 * v)}"


def _span(lo: float, hi: float, unit: Callable[[float], str], suffix: str) -> str:
    """ "45-60%", "30 s or more", "under 1.7x resting" for [lo, hi)."""
    if lo > 0 and hi < 1:
        return f"{unit(lo)}-{unit(hi)}{suffix}"
    if lo > 0:
        return f"{unit(lo)}{suffix} or more"
    return f"under {unit(hi)}{suffix}"


def _within(v: float, lo: float, hi: float) -> bool:
    """A range from the tree holds `lo` ≤ v < `hi`, with no upper bound at 1."""
    return lo <= v and (v < hi or hi >= 1)


def _segment(lo: float, hi: float) -> str:
    parts = (("the warm-up", 0.0), ("a walk", 0.5), ("a run", 1.0))
    kinds = [k for k, v in parts if _within(v, lo, hi)]
    return "in " + " or ".join(kinds) if kinds else "in this part of the session"


def _seconds(v: float) -> str:
    return f"{round(60 * v)}"


def _feeling(lo: float, hi: float) -> str:
    feelings = (("not great", 0.0), ("OK", 0.5), ("good", 1.0))
    answers = [w for w, v in feelings if _within(v, lo, hi)]
    return "feeling " + " or ".join(answers) if answers else "has said how they feel"


def _plain(name: str) -> Callable[[float, float], str]:
    def say(lo: float, hi: float) -> str:
        return f"{name} {_span(lo, hi, lambda v: f'{v:.2f}', '')}"

    return say


def _times_resting(v: float) -> str:
    return f"{2 * v:.1f}"


def _of_twice(v: float) -> str:
    return _pct(2 * v)


PHRASES: dict[str, Callable[[float, float], str]] = {
    "task_action_type": _segment,
    "session_progress": lambda lo, hi: _span(lo, hi, _pct, "%") + " through the session",
    "programme_progress": lambda lo, hi: _span(lo, hi, _pct, "%") + " through the programme",
    "action_progress": lambda lo, hi: _span(lo, hi, _pct, "%") + " into the segment",
    "action_duration": lambda lo, hi: (
        "a segment over 3 minutes" if lo > 0 else "a segment of 3 minutes or less"
    ),
    "time_since_last_action": lambda lo, hi: (
        _span(lo, hi, _seconds, " s") + " since the robot last acted"
    ),
    "relative_speed_average": lambda lo, hi: (
        _span(lo, hi, _of_twice, "%") + " of their average speed"
    ),
    "relative_speed_best": lambda lo, hi: _span(lo, hi, _of_twice, "%") + " of their best speed",
    "heart_rate": lambda lo, hi: "heart rate " + _span(lo, hi, _times_resting, "x resting"),
    "motivation": _feeling,
    "lip_pull": lambda lo, hi: "smiling" if lo > 0 else "not smiling",
    "mouth_open": lambda lo, hi: "mouth open (breathing hard)" if lo > 0 else "mouth closed",
}
MISSING = {
    "motivation": "not yet said how they feel",
    "lip_pull": "no face reading",
    "mouth_open": "no face reading",
    "heart_rate": "no heart-rate reading",
}
ACTION_TYPES = {
    "check_user": "a check-in",
    "social": "a social remark",
    "performance": "a cue about pace",
    "reward": "praise",
    "time": "a cue about time",
    "animation": "an animation",
    "get_closer": "stepping closer",
    "back_off": "backing off",
}
SHOWN = 4  # conditions the card names, the tree's first (its most telling) first


def ranges(path: Sequence[Condition]) -> dict[int, Range]:
    """Each feature the path asks about: its range (low, high) and whether it is missing."""
    out: dict[int, Range] = {}
    for c in path:
        lo, hi, missing = out.get(c.feature, (0.0, 1.0, None))
        if c.threshold == 0:
            missing = c.below
        elif c.below:
            hi = min(hi, edge(c.threshold))
        else:
            lo, missing = max(lo, edge(c.threshold)), False
        out[c.feature] = (lo, hi, missing)
    return out


def describe(decision: Decision, names: Sequence[str], *, person: str) -> str:
    """ "Now for Jo: in a run; 30 s or more since the robot last acted; 45-60% into the
    segment. In moments like this you chose a social remark 14 times and let it pass twice.
    You leave about 30 s between actions." """
    why = decision.action_why
    chosen = ACTION_TYPES.get(decision.action_type or "", "this")
    if not isinstance(why, TreeExplanation) or not why.path:
        return f"The moments you taught that look most like this one had {chosen}."
    parts = []
    for f, (lo, hi, missing) in ranges(why.path).items():
        name = names[f]
        if missing:
            parts.append(MISSING.get(name, f"no {name.replace('_', ' ')}"))
        elif lo > 0 or hi < 1:  # not only "present"
            parts.append(PHRASES.get(name, _plain(name.replace("_", " ")))(lo, hi))
    parts = list(dict.fromkeys(parts))  # in the order the learner asked, once each
    more = len(parts) - SHOWN
    where = "; ".join(parts[:SHOWN]) + (f" (and {more} more)" if more > 0 else "")
    waited = round(why.leaf_still)
    passed = " and never let one pass" if waited == 0 else f" and let it pass {_times(waited)}"
    text = f"Now for {person}: {where}. In moments like this you chose {chosen}"
    text += f" {_times(why.leaf_acted)}{passed}."
    if why.gap is not None and why.gap > 0:
        text += f" You leave about {_seconds(why.gap)} s between actions."
    return text


def _times(weight: float) -> str:
    n = round(weight)
    return {1: "once", 2: "twice"}.get(n, f"{n} times")
