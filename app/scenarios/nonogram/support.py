"""Supportive behaviour (paper 001, Section 3.2): four categories, the decision tree that checks a
chosen category fits the moment, and the utterance and act that carry it out.

The tree is a table of conditions per category, each with the reason it gives for doing nothing,
so that a study can read (and change) why the robot stayed quiet.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from app.scenarios.nonogram.puzzles import FILLED, Puzzle

# Exp3's arms, in the paper's order (actions 1-4 of Section 3.2; Cutrona's categories).
CATEGORIES = ("information", "tangible", "esteem", "emotional")
REPEAT_S = 60.0  # esteem or comfort said again within a minute sounds hollow


@dataclass(frozen=True)
class Moment:
    """What the decision tree knows when Exp3 has chosen a category."""

    rule: str  # which user-model rule fired: no_move, mistake, slow_move, slow_set
    puzzles_solved: int  # puzzles this person has finished, alone or with the robot
    moves: int  # moves in this puzzle so far
    mistakes: int  # wrong moves in this puzzle so far
    progress: float  # fraction of the solution's black cells filled
    given: dict[str, int]  # supports of each category given in this puzzle
    since_last: dict[str, float]  # seconds since each category was last given, this session
    next_cell: tuple[int, int] | None  # the cell tangible support would complete
    max_tangible: int = 3


Check = Callable[[Moment], bool]

# Per category, in order: (does nothing when this holds, the reason logged).
TREE: dict[str, list[tuple[Check, str]]] = {
    "information": [
        (
            lambda m: m.rule == "mistake" and m.puzzles_solved >= 2 and m.mistakes <= 1,
            "an experienced player's first mistake: a slip, not the rules",
        ),
        (lambda m: m.given.get("information", 0) >= 2, "the rules were explained twice already"),
    ],
    "tangible": [
        (lambda m: m.next_cell is None, "no cell left to complete"),
        (
            lambda m: m.given.get("tangible", 0) >= m.max_tangible,
            "the robot has completed enough of this puzzle",
        ),
        (lambda m: m.progress >= 0.9, "nearly solved: the last cells are theirs"),
    ],
    "esteem": [
        (lambda m: m.since_last.get("esteem", 1e9) < REPEAT_S, "esteem support a moment ago"),
    ],
    "emotional": [
        (lambda m: m.since_last.get("emotional", 1e9) < REPEAT_S, "emotional support a moment ago"),
    ],
}


def appropriate(category: str, moment: Moment) -> tuple[bool, str | None]:
    """Whether the chosen category fits the moment; if not, why the robot does nothing."""
    for holds, reason in TREE[category]:
        if holds(moment):
            return False, reason
    return True, None


def next_cell(puzzle: Puzzle, board: list[list[int]]) -> tuple[int, int] | None:
    """The cell tangible support completes: the first black cell of the solution, in reading
    order, that is not filled yet (a cell wrongly filled is the user's to notice)."""
    for r, row in enumerate(puzzle.solution):
        for c, black in enumerate(row):
            if black and board[r][c] != FILLED:
                return r, c
    return None
