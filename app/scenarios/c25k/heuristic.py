"""The heuristic controller of the H condition (paper 000, Section III.A).

Expert-style rules co-designed with the instructor, limited to what the paper says the
heuristics could use safely: time reminders, praise, PRE checks and gentle speed feedback
(never humour or speed up: no universal rule for them, and speed up can be unsafe). At most one
action every 30 s, the rate the paper matched to its heuristic system.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from app.programme.manager import Position

HEART_RATE, RELATIVE_SPEED = 8, 6  # the Table III positions the rules read
HEURISTIC_INTERVAL_S = 30.0
PRE_EVERY_S = 5 * 60
MIN_RUN_FOR_REMINDER_S = 120  # a half-way reminder on a 1-minute run is just noise
PRAISE_BEFORE_END_S = 20
HIGH_HEART_RATE = 0.85  # of twice resting: about 1.7 x resting
SLOW = 0.35  # relative to twice the average: well under the usual pace


@dataclass(frozen=True, slots=True)
class Moment:
    segment_kind: str
    segment_seconds: float
    elapsed_in_segment: float
    session_elapsed: float
    heart_rate: float | None  # Table III feature
    relative_speed: float | None  # Table III feature (average)


def moment_at(position: Position, *, elapsed: float, state: Sequence[float | None]) -> Moment:
    """What the rules see of the session now: the segment, the time and two Table III features."""
    segment = position.segment
    return Moment(
        segment.kind,
        segment.seconds,
        position.elapsed_in_segment,
        elapsed,
        state[HEART_RATE],
        state[RELATIVE_SPEED],
    )


@dataclass
class HeuristicController:
    _last_pre: float = 0.0
    _reminded: set[int] | None = None
    _praised: set[int] | None = None

    def decide(self, moment: Moment, segment_index: int) -> tuple[str, str] | None:
        """The {action type, style} the rules call for now, if any."""
        reminded = self._reminded = self._reminded or set()
        praised = self._praised = self._praised or set()
        if moment.session_elapsed - self._last_pre >= PRE_EVERY_S:
            self._last_pre = moment.session_elapsed
            return ("check_user", "sympathetic")
        if moment.segment_kind != "run":
            return None
        if moment.heart_rate is not None and moment.heart_rate >= HIGH_HEART_RATE:
            return ("performance", "sympathetic")  # speed down
        remaining = moment.segment_seconds - moment.elapsed_in_segment
        if remaining <= PRAISE_BEFORE_END_S and segment_index not in praised:
            praised.add(segment_index)
            return ("reward", "positive")
        # Half-way, and not so late that praise is what is due.
        halfway = moment.elapsed_in_segment >= moment.segment_seconds / 2
        if (
            moment.segment_seconds >= MIN_RUN_FOR_REMINDER_S
            and halfway
            and remaining > PRAISE_BEFORE_END_S
            and segment_index not in reminded
        ):
            reminded.add(segment_index)
            return ("time", "positive")
        if moment.relative_speed is not None and moment.relative_speed >= SLOW:
            return ("performance", "positive")  # maintain
        return None
