"""Nonograms (paper 001, Section 2.1): clues, the three rules, a line solver and a generator.

A puzzle ships only if the line solver solves it from its clues alone. Line solving makes only
forced deductions, so a puzzle it completes has exactly one solution, and a person can solve it
without guessing.
"""

from __future__ import annotations

import functools
import random
from collections.abc import Sequence
from dataclasses import dataclass

UNKNOWN, FILLED, EMPTY = 0, 1, 2

Line = tuple[int, ...]
Clue = tuple[int, ...]


def clue_of(cells: Sequence[bool]) -> Clue:
    """The lengths of the black runs of a solved line, in order (rule 2)."""
    runs: list[int] = []
    length = 0
    for filled in cells:
        if filled:
            length += 1
        elif length:
            runs.append(length)
            length = 0
    if length:
        runs.append(length)
    return tuple(runs)


class Contradiction(ValueError):
    """No arrangement of the clue's runs fits the cells already known."""


@functools.lru_cache(maxsize=65536)
def solve_line(clue: Clue, cells: Line) -> Line:
    """Every cell forced by `clue` given the known `cells` (rules 1-3), the rest left UNKNOWN.

    A dynamic programme over (cell, run): `fits[i][j]` says whether cells i.. can hold runs j..;
    a cell is forced filled (or empty) when every arrangement that fits fills (or empties) it.
    """
    n, k = len(cells), len(clue)
    fits = [[False] * (k + 1) for _ in range(n + 2)]
    fits[n][k] = fits[n + 1][k] = True
    for i in range(n - 1, -1, -1):
        for j in range(k, -1, -1):
            ok = cells[i] != FILLED and fits[i + 1][j]  # leave cell i empty
            if not ok and j < k:
                end = i + clue[j]
                ok = (
                    end <= n
                    and all(cells[c] != EMPTY for c in range(i, end))
                    and (end == n or cells[end] != FILLED)
                    and fits[end + 1][j + 1]
                )
            fits[i][j] = ok
    if not fits[0][0]:
        raise Contradiction(f"clue {clue} cannot fit {cells}")
    # Walk forward over the reachable (cell, run) pairs, noting what each cell can be.
    can_fill, can_empty = [False] * n, [False] * n
    reach = [[False] * (k + 1) for _ in range(n + 2)]
    reach[0][0] = True
    for i in range(n):
        for j in range(k + 1):
            if not reach[i][j]:
                continue
            if cells[i] != FILLED and fits[i + 1][j]:
                can_empty[i] = True
                reach[i + 1][j] = True
            if j < k:
                end = i + clue[j]
                if (
                    end <= n
                    and all(cells[c] != EMPTY for c in range(i, end))
                    and (end == n or cells[end] != FILLED)
                    and fits[end + 1][j + 1]
                ):
                    for c in range(i, end):
                        can_fill[c] = True
                    if end < n:
                        can_empty[end] = True
                    reach[min(end + 1, n)][j + 1] = True
    return tuple(
        FILLED if f and not e else EMPTY if e and not f else UNKNOWN
        for f, e in zip(can_fill, can_empty, strict=True)
    )


@dataclass(frozen=True)
class Solved:
    grid: tuple[Line, ...] | None  # None: the line solver got stuck (a guess would be needed)
    passes: int  # sweeps over every row and column: a measure of difficulty


def line_solve(rows: Sequence[Clue], columns: Sequence[Clue]) -> Solved:
    """Sweep rows and columns with `solve_line` until nothing changes."""
    height, width = len(rows), len(columns)
    grid = [[UNKNOWN] * width for _ in range(height)]
    passes = 0
    changed = True
    while changed:
        changed = False
        passes += 1
        for r in range(height):
            new = solve_line(tuple(rows[r]), tuple(grid[r]))
            if list(new) != grid[r] and any(v != UNKNOWN for v in new):
                merged = [n if n != UNKNOWN else o for n, o in zip(new, grid[r], strict=True)]
                changed |= merged != grid[r]
                grid[r] = merged
        for c in range(width):
            column = tuple(grid[r][c] for r in range(height))
            new = solve_line(tuple(columns[c]), column)
            for r in range(height):
                if new[r] != UNKNOWN and grid[r][c] != new[r]:
                    grid[r][c] = new[r]
                    changed = True
    if any(UNKNOWN in row for row in grid):
        return Solved(None, passes)
    return Solved(tuple(tuple(row) for row in grid), passes)


@dataclass(frozen=True)
class Puzzle:
    id: str
    level: str
    solution: tuple[tuple[bool, ...], ...]
    passes: int = 0

    @property
    def height(self) -> int:
        return len(self.solution)

    @property
    def width(self) -> int:
        return len(self.solution[0])

    @property
    def cells(self) -> int:
        return self.height * self.width

    @property
    def rows(self) -> tuple[Clue, ...]:
        return tuple(clue_of(row) for row in self.solution)

    @property
    def columns(self) -> tuple[Clue, ...]:
        return tuple(clue_of(col) for col in zip(*self.solution, strict=True))

    def public(self) -> dict[str, object]:
        """What the kiosk sees: the size and the clues, never the solution."""
        return {
            "id": self.id,
            "level": self.level,
            "height": self.height,
            "width": self.width,
            "rows": [list(c) for c in self.rows],
            "columns": [list(c) for c in self.columns],
        }


# Size and how much of the grid is black, per level; denser grids line-solve more easily.
LEVELS: dict[str, tuple[int, float]] = {"easy": (5, 0.6), "medium": (8, 0.58), "hard": (10, 0.55)}


def generate(level: str, *, seed: int) -> Puzzle:
    """A random grid of the level's size and density, drawn until the line solver solves it."""
    size, density = LEVELS[level]
    rng = random.Random(f"{level}:{seed}")
    while True:
        solution = tuple(tuple(rng.random() < density for _ in range(size)) for _ in range(size))
        if not all(any(row) for row in solution) or not all(
            any(c) for c in zip(*solution, strict=True)
        ):
            continue  # a blank row or column is no puzzle at all
        puzzle = Puzzle(f"{level}-{seed}", level, solution)
        solved = line_solve(puzzle.rows, puzzle.columns)
        if solved.grid is not None:
            return Puzzle(puzzle.id, level, solution, passes=solved.passes)


PER_LEVEL = 40


@functools.cache
def catalogue() -> dict[str, list[Puzzle]]:
    """The shipped puzzle set: PER_LEVEL puzzles per level, the same on every machine."""
    return {level: [generate(level, seed=s) for s in range(PER_LEVEL)] for level in LEVELS}


def find(puzzle_id: str) -> Puzzle:
    level, _, number = puzzle_id.partition("-")
    if level not in LEVELS or not number.isdigit():
        raise KeyError(puzzle_id)
    if int(number) < PER_LEVEL:
        return catalogue()[level][int(number)]
    return generate(level, seed=int(number))


def line_state(clue: Clue, cells: Line) -> str:
    """How a row or column stands against its clue: 'done' when its black runs are exactly the
    clue, 'broken' when no arrangement can satisfy the clue any more (rules 2 and 3), else
    'open'. Cells marked empty and unknown cells count alike for 'done'."""
    if clue_of([c == FILLED for c in cells]) == clue:
        return "done"
    try:
        solve_line(clue, cells)
    except Contradiction:
        return "broken"
    return "open"
