"""The programme manager: where a session is in its run, and when each task action is due.

A task action (run or walk) introduces the next segment and counts down into it, so it is due
`lead_s` before the transition (paper 000, Table II: "introducing the length of the next run
and counting down into the transition"). The warm-up walk is announced as the session starts.
"""

from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass
from itertools import accumulate

from app.programme.plan import Segment

# The robot says "next is a run for 5 minutes" 15 s ahead: time to say it, and for the instructor
# to style it; the countdown into the segment is said apart (COUNTDOWN below).
DEFAULT_LEAD_S = 15.0


@dataclass(frozen=True, slots=True)
class Position:
    index: int
    segment: Segment
    elapsed_in_segment: float
    session_elapsed: float
    next_segment: Segment | None


@dataclass(frozen=True, slots=True)
class Cue:
    """A task action the programme calls for: the segment it introduces and when."""

    index: int  # the segment introduced
    action_type: str  # run | walk (warm-up and cool-down are walks)
    seconds: int
    due: float  # session time at which it is due


# "Three, two, one, run!" at a word a second, so that "run" (or "walk") lands on the change of
# segment (issue 23, item 3: it was said with the task cue, up to 15 s early).
COUNTDOWN = ("Three", "two", "one")


@dataclass(frozen=True, slots=True)
class CountWord:
    """One word of the countdown into a segment: what the robot says, what the kiosk shows."""

    said: str
    shown: str
    at: float  # session seconds


def task_type(kind: str) -> str:
    return "run" if kind == "run" else "walk"


class ProgrammeManager:
    def __init__(self, segments: list[Segment], *, lead_s: float = DEFAULT_LEAD_S) -> None:
        if not segments:
            raise ValueError("a programme run needs at least one segment")
        self.segments = segments
        self.starts = [0, *accumulate(s.seconds for s in segments)][:-1]
        self.duration = sum(s.seconds for s in segments)
        self.cues = [
            Cue(i, task_type(s.kind), s.seconds, max(0.0, start - (lead_s if i else 0.0)))
            for i, (s, start) in enumerate(zip(segments, self.starts, strict=True))
        ]
        self._next_cue = 0
        self.countdown: list[CountWord] = []
        for start, s in zip(self.starts[1:], segments[1:], strict=True):
            words = [*COUNTDOWN, f"{task_type(s.kind)}!"]
            for k, word in enumerate(words):
                shown = ", ".join(words[: k + 1]) + ("" if k == len(COUNTDOWN) else "…")
                self.countdown.append(CountWord(word, shown, start - len(COUNTDOWN) + k))
        self._next_word = 0

    def position(self, elapsed: float) -> Position:
        """Which segment the session is in at `elapsed` seconds (the last one past the end)."""
        index = min(bisect_right(self.starts, elapsed) - 1, len(self.segments) - 1)
        nxt = self.segments[index + 1] if index + 1 < len(self.segments) else None
        return Position(index, self.segments[index], elapsed - self.starts[index], elapsed, nxt)

    def due(self, elapsed: float) -> list[Cue]:
        """The cues that have come due since the last call, each once, in order."""
        fired = []
        while self._next_cue < len(self.cues) and self.cues[self._next_cue].due <= elapsed:
            fired.append(self.cues[self._next_cue])
            self._next_cue += 1
        return fired

    def counting(self, elapsed: float) -> list[CountWord]:
        """The countdown words that have come due since the last call, each once, in order."""
        fired = []
        while (
            self._next_word < len(self.countdown) and self.countdown[self._next_word].at <= elapsed
        ):
            fired.append(self.countdown[self._next_word])
            self._next_word += 1
        return fired

    def finished(self, elapsed: float) -> bool:
        return elapsed >= self.duration
