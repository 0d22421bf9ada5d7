"""Why a suggestion was made, in the instructor's words (issue 23, item 4; issue 16).

The learner's own line stays on the card one tap away; this says the same in words: what the
instructor chose before, in which moments, and what this moment is. For the `tree` learner
(the default) the moments are its leaf's conditions, said in C25K's terms ("in a run; 30 s or
more since the robot last acted; 45-60% into the segment") with how often the instructor chose
this there and let it pass, and the gap it keeps between actions. For the nearest-example
learners (`knn`, `timing`) it is the closest example: a suggestion above the threshold has a
closest example with a positive reward, so "you chose" is what happened there (Algorithm 1).
Only the C25K scenario knows what its features mean, so the phrasing lives here.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from app.learning.dual import Decision
from app.learning.timing import TimingExplanation
from app.learning.tree import Condition, TreeExplanation, edge
from app.scenarios.c25k.actions import PAIRINGS
from app.scenarios.c25k.state import C25K_SCHEMA

KINDS = {"warmup": "the warm-up", "cooldown": "the cool-down", "run": "a run", "walk": "a walk"}
NAMES = {
    "check_pre": "a check-in",
    "speed_down": "speed down",
    "speed_up": "speed up",
    "time": "the time left",
    "humour": "a joke",
    "challenge": "a challenge",
    "sympathise": "sympathy",
    "maintain": "keep the pace",
    "animation": "an animation",
    "get_closer": "coming closer",
    "back_off": "backing off",
}


def _clock(seconds: float) -> str:
    s = max(0, round(seconds))
    return f"{s // 60}:{s % 60:02d}"


def moment(name: str, *, kind: str, into_s: float, heart_rate: float | None) -> str:
    """This moment as the instructor sees it on the tablet."""
    text = f"{name}: {_clock(into_s)} into {KINDS.get(kind, kind)}"
    if heart_rate is not None:
        text += f", {round(heart_rate)} bpm"
    return text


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
SHOWN = 3  # conditions the card names, the tree's first (its most telling) first
# Action types whose styles give different actions (Table II): "a cue about pace" is keep the
# pace, speed up or speed down. The learner counts the type, so the words name the action the
# robot will do first and say the count is of the type (the card said "You chose a cue about
# pace" for a "speed up", and the instructor had chosen only "keep the pace").


def _lumped() -> frozenset[str]:
    actions: dict[str, set[str]] = {}
    for (action_type, _), acts in PAIRINGS.items():
        actions.setdefault(action_type, set()).update(acts)
    return frozenset(t for t, acts in actions.items() if len(acts) > 1)


LUMPED = _lumped()  # social and performance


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


def conditions(why: TreeExplanation, features: Sequence[str]) -> str:
    """The leaf's ranges in C25K's terms, the first `SHOWN` of them (the tree's first split is
    its most telling), "; "-separated."""
    parts = []
    for f, (lo, hi, missing) in ranges(why.path).items():
        name = features[f]
        if missing:
            parts.append(MISSING.get(name, f"no {name.replace('_', ' ')}"))
        elif lo > 0 or hi < 1:  # not only "present"
            parts.append(PHRASES.get(name, _plain(name.replace("_", " ")))(lo, hi))
    parts = list(dict.fromkeys(parts))  # in the order the learner asked, once each
    more = len(parts) - SHOWN
    return "; ".join(parts[:SHOWN]) + (f" (and {more} more)" if more > 0 else "")


def why(
    decision: Decision,
    *,
    name: str,
    kind: str,
    into_s: float,
    heart_rate: float | None,
    features: Sequence[str] = C25K_SCHEMA.active,
) -> str | None:
    """One to three sentences for the card, or None when the learner gives nothing to go on."""
    if decision.action is None:
        return None
    action = decision.action.name
    chosen = NAMES.get(action, action.replace("_", " "))
    action_type = decision.action_type or decision.action.action_type
    kind_of = ACTION_TYPES.get(action_type, chosen)
    # A type of several actions: what the robot will do first, then what the instructor chose,
    # the type of any kind (the learner's evidence is the type's, not the action's).
    lead = ""
    if action_type in LUMPED:
        lead, chosen = f"{chosen_action(action)}. ", f"{kind_of} of any kind"
        kind_of = chosen
    now = moment(name, kind=kind, into_s=into_s, heart_rate=heart_rate)
    why_action = decision.action_why
    if isinstance(why_action, TreeExplanation) and why_action.path:
        waited = round(why_action.leaf_still)
        passed = " and never let one pass" if waited == 0 else f" and let it pass {_times(waited)}"
        # What it will do and what was chosen come first: the card shows two lines and the
        # rest is one tap away.
        acted = round(why_action.leaf_acted)
        # Where it was only let pass (a passive acceptance weighs less than a choice), "You
        # chose it 0 times" read as nonsense beside "let it pass once".
        chose = f"You chose {kind_of} {_times(acted)}" if acted else f"You never chose {kind_of}"
        if not acted and waited:
            passed = f" but let it pass {_times(waited)}"
        text = f"{lead}{chose}{passed} in moments like this: {conditions(why_action, features)}."
        text += f" Now {now}."
        if why_action.gap is not None and why_action.gap > 0:
            text += f" You leave about {_seconds(why_action.gap)} s between actions."
        return text
    closest = next((e for e in why_action.evidence if e.label == why_action.best), None)
    if closest is not None and closest.reward > 0:
        alike = round(closest.similarity * 100)
        text = f"{lead}You chose {chosen} in a moment {alike} % like this one. Now {now}."
    else:
        text = f"{lead}You chose {chosen} in moments like this one. Now {now}."
    if isinstance(why_action, TimingExplanation) and why_action.has_when:
        acted, quiet, not_now = why_action.moments
        text += f" In {acted} of the {acted + quiet + not_now} most alike moments, you acted."
    return text


def chosen_action(action: str) -> str:
    """The action the robot will do, as a sentence's start: "Speed up", "A joke"."""
    words = NAMES.get(action, action.replace("_", " "))
    return words[:1].upper() + words[1:]


def _times(weight: float) -> str:
    n = round(weight)
    return {1: "once", 2: "twice"}.get(n, f"{n} times")
