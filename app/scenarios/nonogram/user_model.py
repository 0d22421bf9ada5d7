"""The user model of paper 001 (Section 3.1): task indicators and the rules built on them.

TimeLastMove is how long the user took over their latest move; TimeLastSetOfMoves how long the
last N moves took; CorrectMove whether the latest move agrees with the solution. The rules read
them, plus the time since the latest move (a user who has stopped moving is the clearest sign of
difficulty and shows in no indicator until they move again).
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Rules:
    """Thresholds the researcher sets: T seconds for a move, N moves for a set."""

    move_s: float = 20.0  # T: a single move (or a pause) longer than this is difficulty
    set_n: int = 5  # N: how many moves make a set
    set_s: float = 45.0  # a set of N moves taking longer than this is difficulty
    mistakes: int = 1  # this many wrong moves among the last N is difficulty
    calm_s: float = 20.0  # after the robot acts, give the user this long before acting again


@dataclass(frozen=True)
class Move:
    at: float
    correct: bool


@dataclass
class UserModel:
    """One puzzle's moves, as the indicators and rules see them."""

    rules: Rules = field(default_factory=Rules)
    started_at: float = 0.0
    moves: list[Move] = field(default_factory=list)
    last_support_at: float | None = None

    def start(self, now: float) -> None:
        self.started_at, self.moves, self.last_support_at = now, [], None

    def record(self, *, at: float, correct: bool) -> None:
        self.moves.append(Move(at, correct))

    def time_last_move(self) -> float | None:
        """TimeLastMove: the time the latest move took (from the move before, or the start)."""
        if not self.moves:
            return None
        before = self.moves[-2].at if len(self.moves) > 1 else self.started_at
        return self.moves[-1].at - before

    def time_last_set_of_moves(self) -> float | None:
        """TimeLastSetOfMoves: the time the last N moves took; None before there are N."""
        n = self.rules.set_n
        if len(self.moves) < n:
            return None
        before = self.moves[-n - 1].at if len(self.moves) > n else self.started_at
        return self.moves[-1].at - before

    def correct_move(self) -> bool | None:
        """CorrectMove: whether the latest move was right; None before the first."""
        return self.moves[-1].correct if self.moves else None

    def idle(self, now: float) -> float:
        return now - (self.moves[-1].at if self.moves else self.started_at)

    def difficulty(self, now: float) -> str | None:
        """Which rule says the user is in difficulty now, if any: the robot should act."""
        rules = self.rules
        since = self.moves[-1].at if self.moves else self.started_at
        if self.last_support_at is not None:
            if now - self.last_support_at < rules.calm_s:
                return None
            # Evidence from before the robot last acted has been answered already.
            since = max(since, self.last_support_at)
        if now - since > rules.move_s:
            return "no_move"
        recent = [m for m in self.moves[-rules.set_n :] if m.at > (self.last_support_at or -1.0)]
        if not recent or recent[-1].at != now:
            return None  # the move rules judge a move as it is made
        if sum(not m.correct for m in recent) >= rules.mistakes and not recent[-1].correct:
            return "mistake"
        last = self.time_last_move()
        if last is not None and last > rules.move_s:
            return "slow_move"
        set_time = self.time_last_set_of_moves()
        if set_time is not None and len(recent) == rules.set_n and set_time > rules.set_s:
            return "slow_set"
        return None

    def supported(self, now: float) -> None:
        self.last_support_at = now
