"""One participant's tutoring protocol (paper 001, Section 4.2), as a pure state machine.

A pre-interaction puzzle alone, the interaction puzzles with the robot (seven by default), and a
post-interaction puzzle alone. During the interaction the user model watches every move and the
time since it; when a rule says the user is in difficulty, the personalised condition draws a
support category from Exp3 and the random condition draws one uniformly; the decision tree then
lets the robot act or keeps it quiet.

The policy is Exp3 (the paper's) or Thompson sampling (issue 25, the default); see policies.py.
Reward (the paper's task performance, the time taken to solve): when a puzzle is solved, each
support given in it is credited with the pace the user kept after it, against twice their own
pace in the pre-interaction puzzle: `r = max(0, 1 - pace / (2 * baseline))`, so keeping one's
own pace earns 0.5 and speeding up earns more. Crediting each support with the stretch it
started keeps one fast puzzle from rewarding every category tried in it.

Methods return the events to log, as `(type, payload)` pairs; the runner commits them, then
tells the kiosk and the robot.
"""

from __future__ import annotations

import enum
import random
from dataclasses import dataclass, field
from typing import Any

from app.kit.errors import DomainError
from app.learning.thompson import Prior
from app.scenarios.nonogram import support
from app.scenarios.nonogram.policies import (
    Learner,
    Policy,
    credit,
    make_learner,
    median_gap,
)
from app.scenarios.nonogram.puzzles import EMPTY, FILLED, UNKNOWN, Puzzle, catalogue, line_state
from app.scenarios.nonogram.user_model import Rules, UserModel

Event = tuple[str, dict[str, Any]]
MARKS = {"fill": FILLED, "empty": EMPTY, "clear": UNKNOWN}


class TutorCondition(enum.StrEnum):
    """Paper 001, Section 4.2: group A (personalised, Exp3) and group B (random)."""

    PERSONALISED = "personalised"
    RANDOM = "random"


class Phase(enum.StrEnum):
    PRE = "pre"
    INTERACTION = "interaction"
    POST = "post"


class TutorError(DomainError):
    """A refusal with its code (app/kit/errors.py)."""


@dataclass(frozen=True)
class TutorSettings:
    pre_level: str = "medium"  # the paper: one middle-level puzzle alone before
    interaction: tuple[str, ...] = ("medium",) * 7  # seven with the robot
    post_level: str = "medium"  # and one alone after
    policy: Policy = Policy.THOMPSON
    gamma: float = 0.1  # Exp3's
    horizon: int = 200  # T: Exp3 learns for this many rounds, then keeps its distribution
    rules: Rules = field(default_factory=Rules)
    max_tangible: int = 3


@dataclass
class Given:
    """A support the robot gave, waiting for its reward at the end of the puzzle."""

    arm: int
    probability: float
    at: float
    correct_moves_before: int


def plan(settings: TutorSettings, rng: random.Random) -> list[tuple[Phase, Puzzle]]:
    """The puzzles, drawn without repeats from the shipped set."""
    levels = [settings.pre_level, *settings.interaction, settings.post_level]
    phases = [Phase.PRE, *[Phase.INTERACTION] * len(settings.interaction), Phase.POST]
    pools = {level: rng.sample(catalogue()[level], len(catalogue()[level])) for level in levels}
    chosen: list[tuple[Phase, Puzzle]] = []
    for phase, level in zip(phases, levels, strict=True):
        if not pools[level]:
            raise TutorError("too_many_puzzles", f"the set holds too few {level} puzzles")
        chosen.append((phase, pools[level].pop()))
    return chosen


class Tutor:
    def __init__(
        self,
        *,
        condition: TutorCondition,
        settings: TutorSettings | None = None,
        seed: int = 0,
        learner: Learner | None = None,
        prior: Prior | None = None,
    ) -> None:
        self.condition = condition
        self.settings = settings or TutorSettings()
        self.rng = random.Random(seed)
        self.learner: Learner = learner or make_learner(
            self.settings.policy,
            k=len(support.CATEGORIES),
            gamma=self.settings.gamma,
            seed=seed,
            prior=prior,
        )
        self.plan = plan(self.settings, self.rng)
        self.index = -1
        self.model = UserModel(self.settings.rules)
        self.board: list[list[int]] = []
        self.history: list[tuple[int, int, int]] = []  # (row, column, previous mark) for undo
        self.moves = self.mistakes = self.correct_moves = 0
        self.given: list[Given] = []
        self.move_times: list[float] = []  # the user's moves in this puzzle, for rewards
        self.baseline_gap: float | None = None  # median gap of the pre-interaction puzzle
        self.given_count: dict[str, int] = {}
        self.last_given: dict[str, float] = {}
        self.solved: list[dict[str, Any]] = []
        self.done = False

    # -- where the protocol is ------------------------------------------------------------

    @property
    def phase(self) -> Phase:
        return self.plan[self.index][0]

    @property
    def puzzle(self) -> Puzzle:
        return self.plan[self.index][1]

    @property
    def baseline_pace(self) -> float | None:
        """Seconds per correct move in the pre-interaction puzzle."""
        pre = next((s for s in self.solved if s["phase"] == Phase.PRE.value), None)
        return None if pre is None else pre["seconds"] / max(pre["correct_moves"], 1)

    def view(self) -> dict[str, Any]:
        """The kiosk's picture of the puzzle: clues, board and each line's state; no solution."""
        p = self.puzzle
        return {
            "phase": self.phase.value,
            "index": self.index + 1,
            "of": len(self.plan),
            "puzzle": p.public(),
            "board": [row[:] for row in self.board],
            "rows_state": [line_state(p.rows[r], tuple(self.board[r])) for r in range(p.height)],
            "columns_state": [
                line_state(p.columns[c], tuple(row[c] for row in self.board))
                for c in range(p.width)
            ],
        }

    # -- the protocol ---------------------------------------------------------------------

    def start(self, now: float) -> list[Event]:
        return self._next_puzzle(now)

    def _next_puzzle(self, now: float) -> list[Event]:
        self.index += 1
        if self.index >= len(self.plan):
            self.done = True
            return [("tutor_finished", self.summary())]
        p = self.puzzle
        self.board = [[UNKNOWN] * p.width for _ in range(p.height)]
        self.history = []
        self.moves = self.mistakes = self.correct_moves = 0
        self.given, self.given_count, self.move_times = [], {}, []
        self.model.start(now)
        return [("puzzle_started", self.view())]

    def move(
        self, now: float, *, row: int, column: int, mark: str, by: str = "user"
    ) -> list[Event]:
        """A cell filled, marked empty or cleared; correct when it agrees with the solution."""
        self._check_live()
        p = self.puzzle
        if mark not in MARKS:
            raise TutorError("invalid_move", f"mark must be one of {sorted(MARKS)}, got {mark!r}")
        if not (0 <= row < p.height and 0 <= column < p.width):
            raise TutorError(
                "invalid_move", f"cell ({row}, {column}) is outside the {p.height}x{p.width} grid"
            )
        value = MARKS[mark]
        before = self.board[row][column]
        if value == before:
            raise TutorError("invalid_move", f"cell ({row}, {column}) is already {mark}")
        black = p.solution[row][column]
        if value == UNKNOWN:
            correct = before == (EMPTY if black else FILLED)  # clearing a wrong mark is right
        else:
            correct = (value == FILLED) == black
        self.board[row][column] = value
        self.history.append((row, column, before))
        return self._moved(now, row=row, column=column, mark=mark, correct=correct, by=by)

    def undo(self, now: float) -> list[Event]:
        """Take back the latest move of this puzzle (the robot's included)."""
        self._check_live()
        if not self.history:
            raise TutorError("nothing_to_undo", "no move to undo in this puzzle")
        row, column, before = self.history.pop()
        black = self.puzzle.solution[row][column]
        correct = before == UNKNOWN or (before == FILLED) == black
        self.board[row][column] = before
        mark = {v: k for k, v in MARKS.items()}[before]
        return self._moved(now, row=row, column=column, mark=mark, correct=correct, by="undo")

    def _moved(
        self, now: float, *, row: int, column: int, mark: str, correct: bool, by: str
    ) -> list[Event]:
        p = self.puzzle
        seconds = round(self.model.idle(now), 3)
        if by != "robot":
            self.move_times.append(now)
            self.moves += 1
            self.mistakes += not correct
            self.correct_moves += correct
            self.model.record(at=now, correct=correct)
        events: list[Event] = [
            (
                "move",
                {
                    "row": row,
                    "column": column,
                    "mark": mark,
                    "by": by,
                    "correct": correct,
                    "seconds": seconds,
                    "row_state": line_state(p.rows[row], tuple(self.board[row])),
                    "column_state": line_state(
                        p.columns[column], tuple(r[column] for r in self.board)
                    ),
                },
            )
        ]
        if self._is_solved():
            events.extend(self._finish_puzzle(now))
        elif by != "robot" and self.phase is Phase.INTERACTION:
            events.extend(self._maybe_support(now))
        return events

    def tick(self, now: float) -> list[Event]:
        """The user model's check while nobody moves (a pause is difficulty too)."""
        if self.done or self.index < 0 or self.phase is not Phase.INTERACTION:
            return []
        return self._maybe_support(now)

    def _is_solved(self) -> bool:
        return all(
            (cell == FILLED) == black
            for board_row, row in zip(self.board, self.puzzle.solution, strict=True)
            for cell, black in zip(board_row, row, strict=True)
        )

    def _check_live(self) -> None:
        if self.done or self.index < 0:
            raise TutorError("not_running", "no puzzle is open")

    # -- support --------------------------------------------------------------------------

    def _indicators(self, now: float) -> dict[str, Any]:
        m = self.model
        return {
            "time_last_move": m.time_last_move(),
            "time_last_set_of_moves": m.time_last_set_of_moves(),
            "correct_move": m.correct_move(),
            "idle_s": round(m.idle(now), 3),
        }

    def _maybe_support(self, now: float) -> list[Event]:
        rule = self.model.difficulty(now)
        if rule is None:
            return []
        self.model.supported(now)  # whatever happens next, this difficulty has been handled
        probabilities = self.learner.probabilities()
        if self.condition is TutorCondition.PERSONALISED:
            arm = self.learner.choose()
        else:
            arm = self.rng.randrange(len(support.CATEGORIES))
        category = support.CATEGORIES[arm]
        p_used = (
            probabilities[arm]
            if self.condition is TutorCondition.PERSONALISED
            else 1 / len(support.CATEGORIES)
        )
        events: list[Event] = [
            ("difficulty", {"rule": rule, **self._indicators(now)}),
        ]
        cell = support.next_cell(self.puzzle, self.board)
        moment = support.Moment(
            rule=rule,
            puzzles_solved=len(self.solved),
            moves=self.moves,
            mistakes=self.mistakes,
            progress=self._progress(),
            given=dict(self.given_count),
            since_last={c: now - t for c, t in self.last_given.items()},
            next_cell=cell,
            max_tangible=self.settings.max_tangible,
        )
        fits, reason = support.appropriate(category, moment)
        chosen = {
            "category": category,
            "arm": arm,
            "probability": p_used,
            "probabilities": probabilities,
            "condition": self.condition.value,
            "rule": rule,
        }
        if not fits:
            return [*events, ("support_declined", {**chosen, "reason": reason})]
        self.given.append(Given(arm, p_used, now, self.correct_moves))
        self.given_count[category] = self.given_count.get(category, 0) + 1
        self.last_given[category] = now
        values = {}
        if category == "tangible" and cell is not None:
            values = {"row": str(cell[0] + 1), "column": str(cell[1] + 1)}
        events.append(("support_given", {**chosen, "cell": cell, "values": values}))
        if category == "tangible" and cell is not None:
            events.extend(self.move(now, row=cell[0], column=cell[1], mark="fill", by="robot"))
        return events

    def _progress(self) -> float:
        black = [
            (r, c) for r, row in enumerate(self.puzzle.solution) for c, b in enumerate(row) if b
        ]
        return sum(self.board[r][c] == FILLED for r, c in black) / len(black)

    def _finish_puzzle(self, now: float) -> list[Event]:
        seconds = now - self.model.started_at
        record = {
            "phase": self.phase.value,
            "index": self.index + 1,
            "puzzle_id": self.puzzle.id,
            "level": self.puzzle.level,
            "cells": self.puzzle.cells,
            "seconds": round(seconds, 3),
            "moves": self.moves,
            "correct_moves": self.correct_moves,
            "mistakes": self.mistakes,
            "supports": len(self.given),
        }
        self.solved.append(record)
        if self.phase is Phase.PRE:
            self.baseline_gap = median_gap(self.move_times, start=self.model.started_at)
        events: list[Event] = [("puzzle_solved", record)]
        events.extend(self._rewards(now))
        events.extend(self._next_puzzle(now))
        return events

    def _rewards(self, now: float) -> list[Event]:
        pace_baseline = self.baseline_pace
        if not self.given or pace_baseline is None or self.baseline_gap is None:
            return []
        events: list[Event] = []
        ends = [g.at for g in self.given[1:]] + [now]
        moves_at_end = [g.correct_moves_before for g in self.given[1:]] + [self.correct_moves]
        for g, end, moves_end in zip(self.given, ends, moves_at_end, strict=True):
            reward, pace, baseline = credit(
                self.settings.policy,
                at=g.at,
                end=end,
                correct_moves=moves_end - g.correct_moves_before,
                moves=self.move_times,
                baseline_pace_s=pace_baseline,
                baseline_gap_s=self.baseline_gap,
            )
            learned = (
                self.condition is TutorCondition.PERSONALISED
                and self.learner.rounds < self.settings.horizon
            )
            if learned:
                self.learner.update(g.arm, reward, p=g.probability)
            events.append(
                (
                    "support_rewarded",
                    {
                        "category": support.CATEGORIES[g.arm],
                        "arm": g.arm,
                        "probability": g.probability,
                        "reward": round(reward, 6),
                        "pace_s": round(pace, 3),
                        "baseline_pace_s": round(baseline, 3),
                        "learned": learned,
                        "policy": self.settings.policy.value,
                        "probabilities": self.learner.probabilities(),
                    },
                )
            )
        return events

    def summary(self) -> dict[str, Any]:
        by_phase = {
            phase.value: [s["seconds"] for s in self.solved if s["phase"] == phase.value]
            for phase in Phase
        }
        pre, post = by_phase["pre"], by_phase["post"]
        return {
            "condition": self.condition.value,
            "puzzles": self.solved,
            "pre_s": pre[0] if pre else None,
            "post_s": post[0] if post else None,
            "improvement_s": round(pre[0] - post[0], 3) if pre and post else None,
            "policy": self.settings.policy.value,
            "probabilities": self.learner.probabilities(),
            "rounds": self.learner.rounds,
        }
