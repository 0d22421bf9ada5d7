"""Simulated solvers for the nonogram tutor: Exp3 against random selection, over many seeds.

A solver fills the solution's black cells one at a time, in a random order, with exponential
gaps around their own pace; now and then they fill a wrong cell (and clear it a few moves later)
or stall for a while. Each solver answers the four support categories differently: after a
support, their pace is multiplied by their response to its category for the next few moves. One
category helps each of them most, a different one from person to person, which is the premise of
paper 001 ("people differ in their preference for social support").
"""

from __future__ import annotations

import math
import random
import statistics
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from app.scenarios.nonogram import support
from app.scenarios.nonogram.puzzles import EMPTY, FILLED
from app.scenarios.nonogram.tutor import Event, Tutor, TutorCondition, TutorSettings

STEP_S = 0.5  # the tutor's check runs at the session loop's 2 Hz


@dataclass
class Solver:
    pace_s: float  # mean seconds per move, alone
    error_rate: float  # chance that a move fills a wrong cell
    stall_rate: float  # chance of stalling before a move
    stall_s: float  # how long a stall lasts
    response: dict[str, float]  # pace multiplier after each category (< 1 helps)
    effect_moves: int = 8  # how many moves a support's effect lasts
    rng: random.Random = field(default_factory=random.Random)
    multiplier: float = 1.0
    effect_left: int = 0
    wrong: list[tuple[int, int]] = field(default_factory=list)

    @property
    def best(self) -> str:
        return min(self.response, key=lambda c: self.response[c])

    def supported(self, category: str) -> None:
        self.multiplier, self.effect_left = self.response[category], self.effect_moves

    def gap(self) -> float:
        gap = self.rng.expovariate(1.0 / (self.pace_s * self.multiplier))
        if self.rng.random() < self.stall_rate:
            gap += self.stall_s
        return gap

    def next_move(self, tutor: Tutor) -> tuple[int, int, str]:
        if self.effect_left:
            self.effect_left -= 1
            if not self.effect_left:
                self.multiplier = 1.0
        board, solution = tutor.board, tutor.puzzle.solution
        self.wrong = [(r, c) for r, c in self.wrong if board[r][c] == FILLED]
        if self.wrong and self.rng.random() < 0.4:
            r, c = self.wrong.pop(0)
            return r, c, "clear"
        cells = [(r, c) for r, row in enumerate(solution) for c, b in enumerate(row)]
        if self.rng.random() < self.error_rate:
            blanks = [(r, c) for r, c in cells if not solution[r][c] and board[r][c] != FILLED]
            if blanks:
                r, c = self.rng.choice(blanks)
                self.wrong.append((r, c))
                return r, c, "fill"
        todo = [(r, c) for r, c in cells if solution[r][c] and board[r][c] != FILLED]
        if not todo:  # only wrong cells are left to clear
            r, c = self.wrong.pop(0)
            return r, c, "clear"
        r, c = self.rng.choice(todo)
        return r, c, "fill"


def make_solver(seed: int) -> Solver:
    """A person: their pace, slips and stalls, and which support helps them most."""
    rng = random.Random(f"solver:{seed}")
    best = rng.choice(support.CATEGORIES)
    response = {c: rng.uniform(0.95, 1.25) for c in support.CATEGORIES}
    response[best] = rng.uniform(0.45, 0.65)
    return Solver(
        pace_s=rng.uniform(2.5, 5.0),
        error_rate=rng.uniform(0.04, 0.12),
        stall_rate=rng.uniform(0.02, 0.06),
        stall_s=rng.uniform(20.0, 40.0),
        response=response,
        rng=random.Random(f"moves:{seed}"),
    )


def _apply(events: list[Event], solver: Solver) -> None:
    for kind, payload in events:
        if kind == "support_given":
            solver.supported(payload["category"])


def run_protocol(
    *, condition: TutorCondition, seed: int, settings: TutorSettings | None = None
) -> dict[str, Any]:
    """One simulated participant through the whole protocol; the tutor's summary and choices."""
    solver = make_solver(seed)
    tutor = Tutor(condition=condition, settings=settings, seed=seed)
    now = 0.0
    tutor.start(now)
    given: list[str] = []
    best = support.CATEGORIES.index(solver.best)
    curve: list[float] = []  # Exp3's probability of this person's best category, puzzle by puzzle
    due = now + solver.gap()
    while not tutor.done:
        now += STEP_S
        events = tutor.tick(now)
        if now >= due:
            r, c, mark = solver.next_move(tutor)
            if mark == "fill" and tutor.board[r][c] == EMPTY:
                mark = "fill"
            events += tutor.move(now, row=r, column=c, mark=mark)
            due = now + solver.gap()
        _apply(events, solver)
        given += [p["category"] for k, p in events if k == "support_given"]
        if any(k == "puzzle_solved" and p["phase"] == "interaction" for k, p in events):
            curve.append(tutor.learner.probabilities()[best])
    summary = tutor.summary()
    interaction = [p["seconds"] for p in summary["puzzles"] if p["phase"] == "interaction"]
    return {
        "seed": seed,
        "condition": condition.value,
        "best": solver.best,
        "given": given,
        "interaction_s": sum(interaction),
        "p_best": summary["probabilities"][best],
        "p_best_by_puzzle": curve,
        **summary,
    }


def compare(
    *,
    seeds: int,
    settings: TutorSettings | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """Both conditions over the same simulated people: convergence, regret, improvement."""
    people: list[dict[str, Any]] = []
    for seed in range(seeds):
        if progress is not None:
            progress(seed, seeds)
        personalised = run_protocol(
            condition=TutorCondition.PERSONALISED, seed=seed, settings=settings
        )
        random_ = run_protocol(condition=TutorCondition.RANDOM, seed=seed, settings=settings)
        people.append({"personalised": personalised, "random": random_})

    def best_share(run: dict[str, Any], last: int) -> float | None:
        tail = run["given"][-last:]
        return None if not tail else sum(c == run["best"] for c in tail) / len(tail)

    report: dict[str, Any] = {
        "seeds": seeds,
        "interaction_puzzles": len(people[0]["personalised"]["puzzles"]) - 2,
    }
    for name in ("personalised", "random"):
        runs = [p[name] for p in people]
        shares = [s for s in (best_share(r, 10) for r in runs) if s is not None]
        report[name] = {
            "supports_per_person": statistics.fmean(len(r["given"]) for r in runs),
            "exp3_rounds": statistics.fmean(r["rounds"] for r in runs),
            "p_best_final": statistics.fmean(r["p_best"] for r in runs),
            "best_share_last_10": statistics.fmean(shares) if shares else math.nan,
            "interaction_s": statistics.fmean(r["interaction_s"] for r in runs),
            "improvement_s": statistics.fmean(r["improvement_s"] for r in runs),
            "p_best_by_puzzle": [
                round(statistics.fmean(values), 4)
                for values in zip(*(r["p_best_by_puzzle"] for r in runs), strict=True)
            ],
        }
    saved = [p["random"]["interaction_s"] - p["personalised"]["interaction_s"] for p in people]
    report["time_saved_vs_random_s"] = {
        "mean": statistics.fmean(saved),
        "median": statistics.median(saved),
        "faster_share": sum(s > 0 for s in saved) / len(saved),
    }
    report["converged_share"] = sum(
        p["personalised"]["p_best"] == max(p["personalised"]["probabilities"]) for p in people
    ) / len(people)
    return report
