"""Simulated solvers for the nonogram tutor: the policies against random selection and an
oracle, over many seeds.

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
from dataclasses import dataclass, field, replace
from typing import Any

from app.learning.thompson import Prior, population_prior
from app.scenarios.nonogram import support
from app.scenarios.nonogram.policies import Learner, Policy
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


class Oracle:
    """A tutor that knows each person's best category and always gives it: the limit."""

    def __init__(self, arm: int, k: int = len(support.CATEGORIES)) -> None:
        self.arm, self.k, self.rounds = arm, k, 0

    def probabilities(self) -> list[float]:
        return [float(i == self.arm) for i in range(self.k)]

    def choose(self) -> int:
        return self.arm

    def update(self, arm: int, reward: float, *, p: float | None = None) -> None:
        self.rounds += 1

    def state(self) -> dict[str, Any]:
        return {"arm": self.arm, "rounds": self.rounds}


def _apply(events: list[Event], solver: Solver) -> None:
    for kind, payload in events:
        if kind == "support_given":
            solver.supported(payload["category"])


def run_protocol(
    *,
    condition: TutorCondition,
    seed: int,
    settings: TutorSettings | None = None,
    prior: Prior | None = None,
    oracle: bool = False,
) -> dict[str, Any]:
    """One simulated participant through the whole protocol; the tutor's summary and choices."""
    solver = make_solver(seed)
    learner: Learner | None = None
    if oracle:
        learner = Oracle(support.CATEGORIES.index(solver.best))
    tutor = Tutor(condition=condition, settings=settings, seed=seed, learner=learner, prior=prior)
    now = 0.0
    tutor.start(now)
    given: list[str] = []
    rewarded: list[tuple[int, float]] = []  # what an empirical-Bayes prior learns from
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
        rewarded += [(p["arm"], p["reward"]) for k, p in events if k == "support_rewarded"]
        if any(k == "puzzle_solved" and p["phase"] == "interaction" for k, p in events):
            curve.append(tutor.learner.probabilities()[best])
    summary = tutor.summary()
    interaction = [p["seconds"] for p in summary["puzzles"] if p["phase"] == "interaction"]
    return {
        "seed": seed,
        "condition": condition.value,
        "best": solver.best,
        "given": given,
        "rewarded": rewarded,
        "interaction_s": sum(interaction),
        "p_best": summary["probabilities"][best],
        "p_best_by_puzzle": curve,
        **summary,
    }


def compare(
    *,
    seeds: int,
    settings: TutorSettings | None = None,
    policies: tuple[Policy, ...] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """Each policy, random selection and the oracle over the same simulated people.

    People come one after another, as to a lab: a Thompson tutor's prior is estimated from the
    rewards of everyone its policy tutored before (empirical Bayes), never from the person now.
    The report's `personalised`, `converged_share` and `time_saved_vs_random_s` are the first
    policy's (the settings' policy unless `policies` says otherwise); `policies` has them all.
    """
    settings = settings or TutorSettings()
    chosen = policies or (settings.policy,)
    runs: dict[str, list[dict[str, Any]]] = {p.value: [] for p in chosen}
    runs["random"], runs["oracle"] = [], []
    for seed in range(seeds):
        if progress is not None:
            progress(seed, seeds)
        for policy in chosen:
            before = [r["rewarded"] for r in runs[policy.value]]
            prior = population_prior(len(support.CATEGORIES), before)
            runs[policy.value].append(
                run_protocol(
                    condition=TutorCondition.PERSONALISED,
                    seed=seed,
                    settings=replace(settings, policy=policy),
                    prior=prior,
                )
            )
        runs["random"].append(
            run_protocol(condition=TutorCondition.RANDOM, seed=seed, settings=settings)
        )
        runs["oracle"].append(
            run_protocol(
                condition=TutorCondition.PERSONALISED, seed=seed, settings=settings, oracle=True
            )
        )
    table = {name: _figures(group, runs["random"]) for name, group in runs.items()}
    first = table[chosen[0].value]
    report: dict[str, Any] = {
        "seeds": seeds,
        "interaction_puzzles": len(runs["random"][0]["puzzles"]) - 2,
        "policy": chosen[0].value,
        "personalised": first,
        "random": table["random"],
        "oracle": table["oracle"],
        "policies": table,
        "time_saved_vs_random_s": first["time_saved_vs_random_s"],
        "converged_share": first["ranked_first_share"],
    }
    return report


def _figures(runs: list[dict[str, Any]], random_runs: list[dict[str, Any]]) -> dict[str, Any]:
    def best_share(run: dict[str, Any], last: int) -> float | None:
        tail = run["given"][-last:]
        return None if not tail else sum(c == run["best"] for c in tail) / len(tail)

    shares = [s for s in (best_share(r, 10) for r in runs) if s is not None]
    saved = [
        b["interaction_s"] - a["interaction_s"] for a, b in zip(runs, random_runs, strict=True)
    ]
    return {
        "supports_per_person": statistics.fmean(len(r["given"]) for r in runs),
        "exp3_rounds": statistics.fmean(r["rounds"] for r in runs),  # rounds learned (any policy)
        "p_best_final": statistics.fmean(r["p_best"] for r in runs),
        "ranked_first_share": sum(r["p_best"] == max(r["probabilities"]) for r in runs) / len(runs),
        "best_share_last_10": statistics.fmean(shares) if shares else math.nan,
        "interaction_s": statistics.fmean(r["interaction_s"] for r in runs),
        "improvement_s": statistics.fmean(r["improvement_s"] for r in runs),
        "p_best_by_puzzle": [
            round(statistics.fmean(values), 4)
            for values in zip(*(r["p_best_by_puzzle"] for r in runs), strict=True)
        ],
        "time_saved_vs_random_s": {
            "mean": statistics.fmean(saved),
            "median": statistics.median(saved),
            "faster_share": sum(s > 0 for s in saved) / len(saved),
        },
    }


def table(report: dict[str, Any]) -> str:
    """The policies, random selection and the oracle side by side, as a markdown table."""
    oracle_saved = report["oracle"]["time_saved_vs_random_s"]["mean"]
    lines = [
        f"{report['seeds']} simulated people, {report['interaction_puzzles']} interaction puzzles",
        "| policy | rounds | p(best) after | best ranked first | time saved vs random "
        "| share of the oracle's saving |",
        "|---|---|---|---|---|---|",
    ]
    for name, row in report["policies"].items():
        saved = row["time_saved_vs_random_s"]["mean"]
        share = saved / oracle_saved if oracle_saved else float("nan")
        lines.append(
            f"| {name} | {row['exp3_rounds']:.1f} | {row['p_best_final']:.3f} "
            f"| {row['ranked_first_share']:.0%} | {saved:.1f} s | {share:.0%} |"
        )
    return "\n".join(lines)
