"""Which supervised ticks count as the instructor choosing to do nothing (issue 16).

A tick is idle when nothing is pending at the tablet and the robot is not speaking. One idle
tick in `every` is held for `hold_s`; if the instructor acts in that time (initiates, accepts,
refuses, or a suggestion runs), the held ticks are dropped (they were the moments just before a
choice, the instructor's reaction time), else each is released as a quiet tick to learn from.
Counting ticks rather than drawing them keeps it deterministic; at 2 Hz and `every` = 20 it
keeps one idle tick in ten seconds, about 160 a 30-minute session against its tens of actions.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

EVERY = 20  # idle ticks per sample: one every 10 s at 2 Hz
HOLD_S = 2.0  # an instructor's reaction time; longer hides the quiet just before a moment


@dataclass
class QuietSampler:
    every: int = EVERY
    hold_s: float = HOLD_S
    _idle: int = 0
    _held: deque[tuple[float, tuple[float | None, ...]]] = field(default_factory=deque)

    def tick(
        self, now: float, state: tuple[float | None, ...], *, idle: bool
    ) -> list[tuple[float | None, ...]]:
        """Count this tick; the held quiet states whose hold is over, to be learned now."""
        if idle and state:
            self._idle += 1
            if self._idle % self.every == 0:
                self._held.append((now, state))
        released = []
        while self._held and now - self._held[0][0] >= self.hold_s:
            released.append(self._held.popleft()[1])
        return released

    def acted(self) -> None:
        """The instructor made a choice: the ticks held before it were not quiet."""
        self._held.clear()
