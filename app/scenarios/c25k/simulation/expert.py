"""Simulated instructors, as data: `seeds/experts/<name>.json` holds a policy of rules.

Each rule says when to act (state features of Table III by name, each within an inclusive
range, or `null` for a feature that must be missing) and what to do (`[action type, style]`);
the first rule that holds wins, and nothing is done within `min_gap_s` of the robot's last
action. Rules that read personality features make the policy differ *for whom*. Around the
policy: a reaction time drawn from `reaction_s`, a chance of `silence` (the suggestion times out)
and of `mistakes` (the opposite answer). Add an expert by adding a file.
"""

from __future__ import annotations

import json
import random
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from app.moderation.moderator import Answer
from app.scenarios.c25k.state import C25K_SCHEMA
from app.settings import ROOT

EXPERTS = ROOT / "seeds" / "experts"
INDEX = {name: i for i, name in enumerate(C25K_SCHEMA.names)}
SINCE_LAST = INDEX["time_since_last_action"]


@dataclass(frozen=True)
class Rule:
    when: dict[str, tuple[float, float] | None]
    do: tuple[str, str]

    def holds(self, state: Sequence[float | None]) -> bool:
        for name, bounds in self.when.items():
            value = state[INDEX[name]]
            if bounds is None:
                if value is not None:
                    return False
            elif value is None or not bounds[0] <= value <= bounds[1]:
                return False
        return True


@dataclass(frozen=True)
class ExpertPolicy:
    name: str
    description: str
    rules: tuple[Rule, ...]
    reaction_s: tuple[float, float]
    silence: float
    mistakes: float
    min_gap_s: float

    @classmethod
    def from_data(cls, data: dict[str, Any]) -> ExpertPolicy:
        rules = []
        for rule in data["rules"]:
            unknown = set(rule["when"]) - set(INDEX)
            if unknown:
                raise ValueError(f"expert {data['name']}: unknown features {sorted(unknown)}")
            when = {
                k: None if v is None else (float(v[0]), float(v[1]))
                for k, v in rule["when"].items()
            }
            rules.append(Rule(when, (rule["do"][0], rule["do"][1])))
        low, high = data["reaction_s"]
        return cls(
            name=data["name"],
            description=data["description"],
            rules=tuple(rules),
            reaction_s=(float(low), float(high)),
            silence=float(data["silence"]),
            mistakes=float(data["mistakes"]),
            min_gap_s=float(data["min_gap_s"]),
        )

    def wanted(
        self, state: Sequence[float | None], *, slack_s: float = 0.0
    ) -> tuple[str, str] | None:
        """What this instructor would have the robot do in this state, if anything; `slack_s`
        reads its gap that much shorter (the metrics' window, so that a learner acting just
        before the gap is not out of every moment: its own action restarts the gap)."""
        if not state:
            return None
        since = state[SINCE_LAST]
        if since is not None and since < (self.min_gap_s - slack_s) / 60:
            return None
        return next((r.do for r in self.rules if r.holds(state)), None)


def available() -> list[str]:
    return sorted(p.stem for p in EXPERTS.glob("*.json"))


def load(name: str) -> ExpertPolicy:
    path = EXPERTS / f"{name}.json"
    if not path.exists():
        raise ValueError(f"no expert {name!r}; the shipped ones: {', '.join(available())}")
    return ExpertPolicy.from_data(json.loads(path.read_text()))


class ScriptedInstructor:
    """An expert policy acting at the tablet: its reaction time, silences and mistakes."""

    def __init__(
        self,
        policy: ExpertPolicy | None = None,
        *,
        seed: int,
        off_rule_per_min: float = 0.0,
        off_rule: Sequence[tuple[str, str]] = (),
    ) -> None:
        self.policy = policy or load("coach")
        self._rng = random.Random(seed)
        self.reaction_s = self._draw()
        # Its own draws, apart: an instructor without initiatives off its rules answers as before
        self.off_rule_per_min, self.off_rule = off_rule_per_min, tuple(off_rule)
        self._initiative = random.Random(f"off-rule:{seed}")

    def _draw(self) -> float:
        return self._rng.uniform(*self.policy.reaction_s)

    def wanted(
        self, state: Sequence[float | None], *, slack_s: float = 0.0
    ) -> tuple[str, str] | None:
        return self.policy.wanted(state, slack_s=slack_s)

    def initiate(self, state: Sequence[float | None], *, every_s: float) -> tuple[str, str] | None:
        """What it initiates now, asked every `every_s` while idle: what its rules want, or
        now and then (`off_rule_per_min`) something off every rule, once its gap has passed."""
        wanted = self.wanted(state)
        if wanted is not None or not self.off_rule_per_min or not self.off_rule:
            return wanted
        since = state[SINCE_LAST] if state else None
        if since is not None and since < self.policy.min_gap_s / 60:
            return None
        if self._initiative.random() < self.off_rule_per_min * every_s / 60:
            return self._initiative.choice(self.off_rule)
        return None

    def answer(
        self, *, action_type: str, style: str, task: bool, state: Sequence[float | None]
    ) -> Answer | None:
        """Accept what it would have done, refuse the rest, say "not now" when it would have
        done nothing; None: no answer (the suggestion times out)."""
        self.reaction_s = self._draw()
        if self._rng.random() < self.policy.silence:
            return None
        if task:
            return Answer.ACCEPT
        wanted = self.wanted(state)
        if wanted == (action_type, style):
            answer = Answer.ACCEPT
        else:
            answer = Answer.NOT_NOW if wanted is None else Answer.REFUSE
        if self._rng.random() < self.policy.mistakes:
            answer = Answer.REFUSE if answer is Answer.ACCEPT else Answer.ACCEPT
        return answer
