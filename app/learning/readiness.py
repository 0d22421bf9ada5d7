"""Is it safe to switch to autonomous? Rolling acceptance, and the learner's rate against the
instructor's own, for the tablet (issue 16). Counts only; no I/O.

- acceptance: of the last `ANSWERS` learner suggestions the instructor answered or let run,
  the share accepted (a passive acceptance counts as half: nobody objected, nobody agreed);
- the instructor's rate: actions it initiated or accepted per minute, over the last `WINDOW_S`;
- the projected rate: ticks where the learner would act, at most one per `min_interval_s` (as
  the moderator would let them through unsupervised), per minute over the same window.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Any

ANSWERS = 20  # answers in the rolling acceptance: about ten minutes of teaching
WINDOW_S = 600.0  # ten minutes: several runs and walks


@dataclass
class Readiness:
    min_interval_s: float = 10.0
    started_at: float = 0.0
    _answers: deque[float] = field(default_factory=lambda: deque(maxlen=ANSWERS))
    _own: deque[float] = field(default_factory=deque)
    _projected: deque[float] = field(default_factory=deque)
    _last_projected: float | None = None

    def answered(self, outcome: str) -> None:
        """The instructor's answer to a learner suggestion (or its timing out)."""
        share = {"accepted": 1.0, "restyled": 0.0, "passive_accepted": 0.5}.get(outcome, 0.0)
        self._answers.append(share)

    def own(self, now: float) -> None:
        """An action the instructor initiated or accepted."""
        self._own.append(now)

    def would_act(self, now: float, acts: bool) -> None:
        """This tick's learner decision, as if nobody supervised it."""
        gap = self.min_interval_s
        if acts and (self._last_projected is None or now - self._last_projected >= gap):
            self._last_projected = now
            self._projected.append(now)

    def snapshot(self, now: float) -> dict[str, Any]:
        for times in (self._own, self._projected):
            while times and now - times[0] > WINDOW_S:
                times.popleft()
        minutes = max(min(WINDOW_S, now - self.started_at), 1.0) / 60
        answers = len(self._answers)
        return {
            "acceptance": round(sum(self._answers) / answers, 3) if answers else None,
            "answers": answers,
            "instructor_per_min": round(len(self._own) / minutes, 2),
            "projected_per_min": round(len(self._projected) / minutes, 2),
            "window_s": round(min(WINDOW_S, now - self.started_at), 1),
        }
