"""Nonogram rules (paper 001, Section 2.1), the line solver and the shipped puzzle set."""

from __future__ import annotations

import itertools
import random

import pytest

from app.scenarios.nonogram.puzzles import (
    EMPTY,
    FILLED,
    LEVELS,
    PER_LEVEL,
    UNKNOWN,
    Contradiction,
    catalogue,
    clue_of,
    find,
    line_solve,
    line_state,
    solve_line,
)

U, F, E = UNKNOWN, FILLED, EMPTY


def brute_force_line(clue: tuple[int, ...], cells: tuple[int, ...]) -> tuple[int, ...]:
    """Every filling of the line that keeps the known cells and gives the clue; what they share."""
    fits = [
        option
        for option in itertools.product((False, True), repeat=len(cells))
        if clue_of(option) == clue
        and all(k == U or (k == F) == o for k, o in zip(cells, option, strict=True))
    ]
    if not fits:
        raise Contradiction("none")
    return tuple(
        F if all(o[i] for o in fits) else E if not any(o[i] for o in fits) else U
        for i in range(len(cells))
    )


class TestRules:
    def test_clues_are_the_black_runs_in_order(self) -> None:
        assert clue_of([True, True, False, True, False, False, True, True, True]) == (2, 1, 3)
        assert clue_of([False] * 4) == ()

    def test_a_line_that_the_clue_fills_is_forced(self) -> None:
        # 3 + gap + 1 = 5 cells: the whole line is decided (rules 2 and 3)
        assert solve_line((3, 1), (U,) * 5) == (F, F, F, E, F)

    def test_the_overlap_of_a_long_run_is_forced(self) -> None:
        # a run of 4 in 6 cells covers cells 2 and 3 wherever it lies
        assert solve_line((4,), (U,) * 6) == (U, U, F, F, U, U)

    def test_known_cells_push_the_runs(self) -> None:
        assert solve_line((2,), (U, U, U, E, F, U)) == (E, E, E, E, F, F)

    def test_an_impossible_line_is_a_contradiction(self) -> None:
        with pytest.raises(Contradiction):
            solve_line((2, 2), (U, U, U, U))  # needs 5 cells
        with pytest.raises(Contradiction):
            solve_line((1,), (F, E, F))  # two runs where the clue has one

    def test_the_line_solver_agrees_with_brute_force(self) -> None:
        rng = random.Random(4)
        for _ in range(400):
            n = rng.randint(1, 9)
            truth = tuple(rng.random() < 0.5 for _ in range(n))
            clue = clue_of(truth)
            cells = tuple(
                (F if t else E) if rng.random() < 0.3 else U for t in truth
            )  # known cells consistent with a solution
            if rng.random() < 0.2:  # sometimes a cell the user got wrong
                i = rng.randrange(n)
                cells = (*cells[:i], F if cells[i] != F else E, *cells[i + 1 :])
            try:
                expected = brute_force_line(clue, cells)
            except Contradiction:
                with pytest.raises(Contradiction):
                    solve_line(clue, cells)
                continue
            assert solve_line(clue, cells) == expected, (clue, cells)

    def test_line_states(self) -> None:
        assert line_state((2, 1), (F, F, E, F)) == "done"
        assert line_state((2, 1), (F, F, U, F)) == "done"
        assert line_state((2, 1), (F, U, U, U)) == "open"
        assert line_state((2, 1), (F, F, F, U)) == "broken"  # a run of 3: rule 2


class TestUniqueness:
    def test_a_line_solved_grid_is_the_only_solution(self) -> None:
        # brute force over every 4x4 grid: where the line solver finishes, no other grid fits
        rng = random.Random(9)
        checked = 0
        for _ in range(30):
            truth = tuple(tuple(rng.random() < 0.55 for _ in range(4)) for _ in range(4))
            rows = [clue_of(r) for r in truth]
            cols = [clue_of(c) for c in zip(*truth, strict=True)]
            solved = line_solve(rows, cols)
            lines = list(itertools.product((False, True), repeat=4))
            per_row = [[line for line in lines if clue_of(line) == clue] for clue in rows]
            matches = [
                grid
                for grid in itertools.product(*per_row)
                if [clue_of(c) for c in zip(*grid, strict=True)] == cols
            ]
            if solved.grid is not None:
                checked += 1
                assert len(matches) == 1
                assert tuple(tuple(v == F for v in row) for row in solved.grid) == matches[0]
            else:
                assert truth in matches  # stuck: a guess would be needed, maybe several fit
        assert checked >= 10

    @pytest.mark.parametrize("level", list(LEVELS))
    def test_every_shipped_puzzle_is_uniquely_line_solvable(self, level: str) -> None:
        size, _ = LEVELS[level]
        puzzles = catalogue()[level]
        assert len(puzzles) == PER_LEVEL
        assert len({p.solution for p in puzzles}) == PER_LEVEL  # no puzzle twice
        for puzzle in puzzles:
            assert (puzzle.height, puzzle.width) == (size, size)
            solved = line_solve(puzzle.rows, puzzle.columns)
            assert solved.grid is not None
            assert tuple(tuple(v == F for v in row) for row in solved.grid) == puzzle.solution

    def test_the_kiosk_never_sees_the_solution(self) -> None:
        public = catalogue()["easy"][0].public()
        assert set(public) == {"id", "level", "height", "width", "rows", "columns"}

    def test_puzzles_are_found_by_id(self) -> None:
        assert find("hard-3") == catalogue()["hard"][3]
        with pytest.raises(KeyError):
            find("giant-1")
