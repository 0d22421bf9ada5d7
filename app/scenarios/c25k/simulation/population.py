"""A population of instructors nobody tuned for (issue 32): `insitu simulate --population N`.

`draw(n, seed=S)` draws instructor n of population S the ways real instructors differ:

- 2 to 7 rules, first match wins, over any of Table III's features, in five families: *timing*
  (a window of `action_progress` in the warm-up, a walk or a run; `session_progress`,
  `programme_progress`, `action_duration`), *physiology* (heart-rate and speed thresholds),
  *PRE* (no answer yet, or a low or high one), *face* (AU12, AU25/26) and *traits* (the eight of
  the user record, as a "for whom" qualifier on another rule). Each rule does one of Table II's
  social-support pairings.
- A gap of 15 to 90 s after the robot's last action, a reaction time, silences and mistakes.
- What rule files are not: the gap drifts over the weeks (up to ±15 % a week), an occasional
  initiative off every rule (up to about two a session), and, for half of them, a rule dropped
  or one added after week 2.

Thresholds sit where the simulated people's features actually go (`people.py`): running heart
rate reads 0.75-1.0, walking 0.6-0.75; relative speed about 0.5 ± 0.05; AU12 / 5 about 0.1-0.4.
Same `(n, seed)`, same instructor.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, replace
from typing import Any

from app.scenarios.c25k.actions import PAIRINGS, TASK_TYPES
from app.scenarios.c25k.simulation.expert import ExpertPolicy, Rule

FAMILIES = ("timing", "physiology", "pre", "face", "traits")
FAMILY = {
    **dict.fromkeys(
        (
            "task_action_type",
            "session_progress",
            "programme_progress",
            "action_progress",
            "action_duration",
            "time_since_last_action",
        ),
        "timing",
    ),
    **dict.fromkeys(("relative_speed_average", "relative_speed_best", "heart_rate"), "physiology"),
    "motivation": "pre",
    **dict.fromkeys(("lip_pull", "mouth_open"), "face"),
    **dict.fromkeys(
        (
            "elaboration_self",
            "elaboration_expert",
            "activity_level",
            "extroversion",
            "agreeableness",
            "conscientiousness",
            "emotional_stability",
            "openness",
        ),
        "traits",
    ),
}
TRAITS = tuple(name for name, family in FAMILY.items() if family == "traits")
SEGMENTS = {"warm-up": 0.0, "walk": 0.5, "run": 1.0}  # task_action_type
SOCIAL = tuple(pair for pair in PAIRINGS if pair[0] not in TASK_TYPES)  # what a rule may do
ASK = ("check_user", "sympathetic")  # "how are you feeling?"
GAP_S = (15.0, 90.0)
CHANGE_AFTER_WEEK = 2


@dataclass(frozen=True)
class Instructor:
    """A drawn instructor: its base policy and the ways it is not a rule file."""

    policy: ExpertPolicy
    drift_per_week: float  # the gap times (1 + drift) each week after the first
    off_rule_per_min: float  # initiatives off every rule, per minute of idle time
    change: str | None  # "dropped" or "added": its last rule, after week 2
    off_rule: tuple[tuple[str, str], ...]  # what an off-rule initiative does

    @property
    def name(self) -> str:
        return self.policy.name

    def for_week(self, week: int) -> ExpertPolicy:
        """The policy it follows in programme week `week` (1-based)."""
        gap = self.policy.min_gap_s * (1 + self.drift_per_week) ** max(week - 1, 0)
        rules = self.policy.rules
        later = week > CHANGE_AFTER_WEEK
        if (self.change == "dropped" and later) or (self.change == "added" and not later):
            rules = rules[:-1]  # the last rule: gone from week 3, or there only from week 3
        return replace(self.policy, rules=rules, min_gap_s=round(min(max(gap, 10.0), 120.0), 1))

    def describe(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "rules": [{"when": r.when, "do": list(r.do)} for r in self.policy.rules],
            "min_gap_s": self.policy.min_gap_s,
            "reaction_s": list(self.policy.reaction_s),
            "silence": self.policy.silence,
            "mistakes": self.policy.mistakes,
            "drift_per_week": self.drift_per_week,
            "off_rule_per_min": self.off_rule_per_min,
            "change": self.change,
        }


def _window(rng: random.Random, *, width: tuple[float, float]) -> tuple[float, float]:
    w = rng.uniform(*width)
    start = rng.uniform(0.0, 1.0 - w)
    return round(start, 2), round(start + w, 2)


def _above(rng: random.Random, low: float, high: float) -> tuple[float, float]:
    return round(rng.uniform(low, high), 2), 1.0


def _below(rng: random.Random, low: float, high: float) -> tuple[float, float]:
    return 0.0, round(rng.uniform(low, high), 2)


def _segment(rng: random.Random) -> dict[str, tuple[float, float] | None]:
    kind = SEGMENTS[rng.choice(tuple(SEGMENTS))]
    return {"task_action_type": (kind, kind)}


def _condition(rng: random.Random, family: str) -> dict[str, tuple[float, float] | None]:
    """The heart of one rule, from one feature family."""
    if family == "timing":
        kind = rng.random()
        if kind < 0.7:  # a window within a segment: "half-way through a run"
            return {**_segment(rng), "action_progress": _window(rng, width=(0.1, 0.25))}
        if kind < 0.85:  # a window of the session: "a quarter of the way in"
            return {"session_progress": _window(rng, width=(0.05, 0.2))}
        if kind < 0.93:  # long runs only, from the middle weeks
            return {"task_action_type": (1.0, 1.0), "action_duration": (0.5, 1.0)}
        return {
            **_segment(rng),
            "programme_progress": _above(rng, 0.1, 0.5),
            "action_progress": _window(rng, width=(0.15, 0.3)),
        }
    if family == "physiology":
        feature = rng.choice(
            ("heart_rate", "heart_rate", "relative_speed_average", "relative_speed_best")
        )
        if feature == "heart_rate":
            if rng.random() < 0.6:
                return {"task_action_type": (1.0, 1.0), "heart_rate": _above(rng, 0.82, 0.92)}
            return {"task_action_type": (0.5, 0.5), "heart_rate": _below(rng, 0.62, 0.72)}
        slow = rng.random() < 0.5
        bound = _below(rng, 0.42, 0.48) if slow else _above(rng, 0.52, 0.58)
        if feature == "relative_speed_best":  # the best is higher than the average: lower reading
            bound = _below(rng, 0.36, 0.44) if slow else _above(rng, 0.46, 0.52)
        return {"task_action_type": (1.0, 1.0), feature: bound}
    if family == "pre":
        kind = rng.random()
        if kind < 0.5:  # not asked yet, once the session is under way (`_rules`: mostly ask)
            return {"motivation": None, "session_progress": _above(rng, 0.05, 0.3)}
        low = kind < 0.8
        return {
            **_segment(rng),
            "motivation": (0.0, 0.5) if low else (1.0, 1.0),
            "action_progress": _window(rng, width=(0.15, 0.35)),
        }
    if family == "face":
        if rng.random() < 0.5:
            return {"task_action_type": (1.0, 1.0), "mouth_open": _above(rng, 0.36, 0.5)}
        smiling = rng.random() < 0.5
        bound = _above(rng, 0.3, 0.38) if smiling else _below(rng, 0.16, 0.26)
        return {
            **_segment(rng),
            "lip_pull": bound,
            "action_progress": _window(rng, width=(0.2, 0.4)),
        }
    raise ValueError(f"no feature family {family!r}")


def _trait(rng: random.Random) -> dict[str, tuple[float, float] | None]:
    trait = rng.choice(TRAITS)
    return {trait: _above(rng, 0.45, 0.6) if rng.random() < 0.5 else _below(rng, 0.4, 0.55)}


def _rules(rng: random.Random, count: int) -> list[Rule]:
    """`count` rules; every family but traits is a rule's heart, traits qualify one (for whom),
    and a qualified rule is often followed by the same moment for everybody else."""
    rules: list[Rule] = []
    while len(rules) < count:
        family = rng.choice(FAMILIES[:4])
        when = _condition(rng, family)
        if rng.random() < 0.4:
            qualified = {**when, **_trait(rng)}
            rules.append(Rule(qualified, rng.choice(SOCIAL)))
            if len(rules) < count and rng.random() < 0.6:  # the others at that moment
                rules.append(Rule(when, rng.choice(SOCIAL)))
            continue
        asks = when.get("motivation", ()) is None and rng.random() < 0.7
        rules.append(Rule(when, ASK if asks else rng.choice(SOCIAL)))
    return rules


def draw(n: int, *, seed: int) -> Instructor:
    """Instructor `n` of population `seed`."""
    rng = random.Random(f"instructor:{seed}:{n}")
    rules = _rules(rng, rng.randint(2, 7))
    low = rng.uniform(0.5, 2.0)
    policy = ExpertPolicy(
        name=f"p{seed}-{n:02d}",
        description=f"drawn instructor {n} of population {seed}",
        rules=tuple(rules),
        reaction_s=(round(low, 2), round(low + rng.uniform(0.5, 2.5), 2)),
        silence=round(rng.uniform(0.0, 0.15), 3),
        mistakes=round(rng.uniform(0.0, 0.06), 3),
        min_gap_s=round(rng.uniform(*GAP_S), 1),
    )
    change = rng.choice((None, "dropped", "added")) if len(rules) > 2 else None
    return Instructor(
        policy=policy,
        drift_per_week=round(rng.uniform(-0.15, 0.15), 3),
        off_rule_per_min=round(rng.uniform(0.0, 0.07), 3),
        change=change,
        off_rule=SOCIAL,
    )


def population(size: int, *, seed: int) -> list[Instructor]:
    return [draw(n, seed=seed) for n in range(size)]


def families(instructor: Instructor) -> set[str]:
    """The feature families its rules read."""
    return {FAMILY[name] for rule in instructor.policy.rules for name in rule.when}
