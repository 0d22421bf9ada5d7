"""Simulated participants: a user record, a physiology, and responses to what the robot does.

- The record: the eight Table III traits (Big Five and the rest, drawn per person), a fitness
  in [0, 1] and a resting heart rate.
- The physiology: heart rate follows effort with a 30 s time constant, towards a target that
  rises with the run's length, with fatigue and with low fitness; speed is the person's walking
  or running pace, lowered by fatigue. Fatigue builds on runs (faster for the less fit) and
  eases on walks; across sessions fitness grows a little with every completed run.
- Responses: each concrete action moves speed, heart rate or mood for a minute, by the person's
  traits: a challenge or "speed up" lifts an extrovert and unsettles the less stable, sympathy
  calms the less stable, humour lifts the agreeable, praise lifts everybody a little. Mood and
  fatigue give the answer to "how are you feeling?".
- The face, as OpenFace would see it from a treadmill camera: AU12 (lip corner puller) follows
  mood and jumps with a joke (for the agreeable), praise or an animation, fading over
  `SMILE_S`; AU25/AU26 (lips part, jaw drop) open with effort (heart rate above resting) and
  with a laugh. Each has frame noise, and frames drop out in bursts, more often the faster the
  treadmill runs (the blur the paper saw, Section III.B.1): after 5 s of dropped frames the
  features are missing to the learner.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field

from app.participants.models import UNIT_FEATURES
from app.sensors.simulated import FaceFrame, Reading

TIME_CONSTANT_S = 30.0
EFFECT_S = 60.0  # how long a response to the robot lasts
SMILE_S = 15.0  # a smile or a laugh fades with this time constant
AU_NOISE = 0.3  # frame-to-frame noise of an AU intensity (OpenFace's 0-5 scale)
STAY_DROPPED = 0.9  # a dropout lasts 5 s on average at 2 Hz: often long enough to go stale


@dataclass
class Effect:
    until: float
    speed_kmh: float = 0.0
    heart_rate: float = 0.0  # fraction of resting
    mood: float = 0.0
    smile: float = 0.0  # AU12 bump at the start, fading with SMILE_S
    start: float = 0.0


@dataclass
class SimulatedPerson:
    traits: dict[str, float]
    fitness: float
    resting_heart_rate: int
    seed: int
    mood: float = 0.6
    fatigue: float = 0.0
    effects: list[Effect] = field(default_factory=list)
    asked_at: float | None = None  # when the robot last asked "how are you feeling?"
    _hr: float | None = None
    _last: float | None = None
    _dropped: bool = False
    _rng: random.Random = field(init=False)
    _face_rng: random.Random = field(init=False)

    def __post_init__(self) -> None:
        self._rng = random.Random(f"person:{self.seed}")
        self._face_rng = random.Random(f"face:{self.seed}")

    def start_session(self, *, seed: int) -> None:
        self._rng = random.Random(f"person:{self.seed}:{seed}")
        self._face_rng = random.Random(f"face:{self.seed}:{seed}")  # apart: same heart rates
        self._dropped = False
        self.fatigue, self.effects, self._last = 0.0, [], None
        self._hr = self.resting_heart_rate * 1.1
        self.mood = min(
            1.0,
            max(0.0, 0.45 + 0.3 * self.traits["emotional_stability"] + self._rng.gauss(0, 0.08)),
        )

    def end_session(self, *, completed: bool) -> None:
        if completed:
            self.fitness = min(1.0, self.fitness + 0.01)

    def _active(self, now: float) -> list[Effect]:
        if self.effects:  # most ticks have none: no list remade for them
            self.effects = [e for e in self.effects if e.until > now]
        return self.effects

    def read(self, now: float, *, kind: str, elapsed_in_segment: float) -> Reading:
        dt = 0.0 if self._last is None else max(now - self._last, 0.0)
        self._last = now
        running = kind == "run"
        if running:
            self.fatigue = min(1.0, self.fatigue + dt / 60 * 0.06 * (1.3 - self.fitness))
        else:
            self.fatigue = max(0.0, self.fatigue - dt / 60 * 0.05)
        effects = self._active(now)
        r = self.resting_heart_rate
        if running:
            rise = 0.55 + 0.35 * (1 - self.fitness) + 0.3 * self.fatigue
            rise += min(elapsed_in_segment / 60, 5) * 0.02
            pace = (6.5 + 3.0 * self.fitness) * (1 - 0.1 * self.fatigue)
        elif kind == "warmup":
            rise, pace = 0.25, (4.6 + 1.0 * self.fitness)
        else:
            rise, pace = 0.35 + 0.2 * self.fatigue, (4.8 + 1.2 * self.fitness)
        if effects:  # (with none, both sums add 0)
            rise += sum(e.heart_rate for e in effects)
            pace += sum(e.speed_kmh for e in effects) * (1.0 if running else 0.3)
        target = r * (1 + rise)
        hr = r * 1.1 if self._hr is None else self._hr
        self._hr = hr + (target - hr) * (1 - math.exp(-dt / TIME_CONSTANT_S))
        speed = max(pace + self._rng.gauss(0, 0.12), 0.0)
        return Reading(
            round(self._hr + self._rng.gauss(0, 1.5), 1),
            round(speed, 2),
            self._face(now, effects, effort=self._hr / r - 1, speed_kmh=speed),
        )

    def _face(
        self, now: float, effects: list[Effect], *, effort: float, speed_kmh: float
    ) -> FaceFrame:
        rng = self._face_rng
        smile = (
            sum(e.smile * math.exp(-(now - e.start) / SMILE_S) for e in effects) if effects else 0
        )
        # Dropouts come in bursts; a fast treadmill shakes the camera (1 % a tick standing
        # still, about 6 % at 10 km/h).
        enter = 0.01 + 0.005 * speed_kmh
        self._dropped = rng.random() < (STAY_DROPPED if self._dropped else enter)
        au = self._au
        laugh = 0.5 * smile
        return FaceFrame(
            au12=au(0.3 + 1.5 * self.mood + smile),
            au25=au(0.4 + 2.0 * max(effort, 0.0) + laugh),
            au26=au(0.2 + 1.2 * max(effort, 0.0) + laugh),
            confidence=round(
                rng.uniform(0.2, 0.6) if self._dropped else rng.uniform(0.85, 0.98), 2
            ),
            success=not self._dropped,
        )

    def _au(self, value: float) -> float:
        """An action unit's intensity as a frame reads it: with noise, on OpenFace's 0-5."""
        return round(min(max(value + self._face_rng.gauss(0, AU_NOISE), 0.0), 5.0), 2)

    def respond(self, action: str, style: str, now: float) -> None:
        """What the robot's action does to this person for the next minute."""
        t = self.traits
        extro, stable, agree = t["extroversion"], t["emotional_stability"], t["agreeableness"]
        effect = Effect(until=now + EFFECT_S, start=now)
        if action in ("speed_up", "challenge"):
            effect.speed_kmh = 0.8 * extro - 0.6 * (1 - stable)
            effect.mood = 0.15 * (extro - 0.5) - 0.15 * (0.5 - stable)
            effect.heart_rate = 0.05
        elif action in ("speed_down", "sympathise"):
            effect.speed_kmh = -0.3
            effect.heart_rate = -0.08
            effect.mood = 0.2 * (1 - stable)
        elif action == "humour":
            effect.mood = 0.2 * agree - 0.05
            effect.speed_kmh = 0.2 * agree
            effect.smile = 2.5 * agree
        elif action in ("praise", "maintain"):
            effect.mood, effect.speed_kmh = 0.06, 0.15
            effect.smile = 0.6
        elif action == "animation":
            effect.mood = 0.1 * t["openness"]
            effect.smile = 1.0 * t["openness"]
        elif action == "check_pre":
            self.asked_at = now
        self.mood = min(1.0, max(0.0, self.mood + effect.mood))
        self.effects.append(effect)

    def pre_answer(self) -> str:
        if self.mood > 0.6 and self.fatigue < 0.5:
            return "good"
        if self.mood < 0.35 or self.fatigue > 0.8:
            return "not_great"
        return "ok"


def make_person(n: int, *, seed: int) -> SimulatedPerson:
    """Person n of a population: traits spread so that some are clearly extrovert, some clearly
    less stable, as the expert policies tell them apart."""
    rng = random.Random(f"population:{seed}:{n}")
    traits = {name: round(rng.uniform(0.1, 0.9), 2) for name in UNIT_FEATURES}
    # Alternate the traits the shipped experts read, so every population has both kinds.
    if n % 2 == 0:
        traits["extroversion"], traits["emotional_stability"] = (
            round(rng.uniform(0.65, 0.9), 2),
            round(rng.uniform(0.55, 0.9), 2),
        )
    else:
        traits["extroversion"], traits["emotional_stability"] = (
            round(rng.uniform(0.1, 0.45), 2),
            round(rng.uniform(0.1, 0.4), 2),
        )
    return SimulatedPerson(
        traits=traits,
        fitness=round(rng.uniform(0.2, 0.8), 2),
        resting_heart_rate=rng.randint(55, 80),
        seed=seed * 1000 + n,
    )
