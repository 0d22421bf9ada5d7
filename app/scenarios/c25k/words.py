"""Why a suggestion was made, in the instructor's words (issue 23, item 4).

The learner's own line ("style: positive scores 1.00 > threshold 0.80 (closest example #11 ...)")
stays on the card one tap away; this says the same in words: what the instructor chose before,
how alike that moment was to this one, and what this moment is. A suggestion above the threshold
has a closest example with a positive reward, so "you chose" is what happened there: the
instructor initiated it or accepted it (Algorithm 1). The timing learner adds how many of the
nearest moments were ones the instructor acted in.
"""

from __future__ import annotations

from app.learning.dual import Decision
from app.learning.timing import TimingExplanation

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


def why(
    decision: Decision, *, name: str, kind: str, into_s: float, heart_rate: float | None
) -> str | None:
    """One or two sentences for the card, or None when the learner gives nothing to go on."""
    if decision.action is None:
        return None
    action = decision.action.name
    chosen = NAMES.get(action, action.replace("_", " "))
    now = moment(name, kind=kind, into_s=into_s, heart_rate=heart_rate)
    why_action = decision.action_why
    closest = next((e for e in why_action.evidence if e.label == why_action.best), None)
    if closest is not None and closest.reward > 0:
        alike = round(closest.similarity * 100)
        text = f"You chose {chosen} in a moment {alike} % like this one. Now {now}."
    else:
        text = f"You chose {chosen} in moments like this one. Now {now}."
    if isinstance(why_action, TimingExplanation) and why_action.has_when:
        acted, quiet, not_now = why_action.moments
        text += f" In {acted} of the {acted + quiet + not_now} most alike moments, you acted."
    return text
