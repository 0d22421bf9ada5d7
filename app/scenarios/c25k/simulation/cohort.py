"""`insitu simulate --population N`: a learner over N drawn instructors, each against the
expert in the learner's seat on the same people and seeds, and the spread of the figures.

Each instructor is two runs (`OUT/<instructor>/<learner>/` and `OUT/<instructor>/expert/`), one
process each, `jobs` at a time. Per instructor, as issue 32's table reads them: precision,
recall, the autonomous rate and the last supervised round's acceptance, the learner's and the
seat's. Over the population: the median, the 10th percentile (the nearest rank at or below) and
the worst of each, and how many instructors' rates are within ±15 % of their seat's.
"""

from __future__ import annotations

import json
import statistics
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from app.scenarios.c25k.simulation.compare import against_seat, row
from app.scenarios.c25k.simulation.oracle import NAME as ORACLE
from app.scenarios.c25k.simulation.population import population

RATE_BAND = 0.15  # "rate within ±15 % of the seat"


def _one(job: tuple[int, int, str, dict[str, Any]]) -> tuple[int, str, dict[str, Any]]:
    """One instructor's run with one learner, in a worker process."""
    from app.scenarios.c25k.simulation.run import run

    n, population_seed, learner, options = job
    instructor = population(n + 1, seed=population_seed)[n]
    out = Path(options.pop("out")) / instructor.name / learner
    report = run(classifier=learner, out=out, instructor=instructor, quiet=True, **options)
    return n, learner, row(report) | {"last_acceptance": _last(report["acceptance_by_round"])}


def _last(rounds: Sequence[float]) -> float | None:
    return rounds[-1] if rounds else None


def _ratio(a: float | None, b: float | None) -> float | None:
    return None if a is None or not b else round(a / b, 3)


def figures(learner: dict[str, Any], seat: dict[str, Any]) -> dict[str, Any]:
    """One instructor's line: the learner's figures and its seat's."""
    against_seat([learner, seat])
    return {
        "precision": learner["precision"],
        "seat_precision": seat["precision"],
        "recall": learner["recall"],
        "seat_recall": seat["recall"],
        "recall_minus_seat": None
        if learner["recall"] is None or seat["recall"] is None
        else round(learner["recall"] - seat["recall"], 4),
        "rate_vs_seat": learner["rate_vs_seat"],
        "acceptance": learner["last_acceptance"],
        "seat_acceptance": seat["last_acceptance"],
        "acceptance_vs_seat": _ratio(learner["last_acceptance"], seat["last_acceptance"]),
    }


def spread(values: Sequence[float | None], *, worst: str = "low") -> dict[str, float | None]:
    """Median, 10th percentile and worst; `worst`: "low", or "far" (farthest from 1)."""
    known = sorted(v for v in values if v is not None)
    if not known:
        return {"median": None, "p10": None, "worst": None, "n": 0}
    bad = min(known) if worst == "low" else max(known, key=lambda v: abs(v - 1))
    return {
        "median": round(statistics.median(known), 4),
        "p10": round(known[int(0.1 * (len(known) - 1))], 4),
        "worst": round(bad, 4),
        "n": len(known),
    }


ROWS = (
    ("precision", "precision", "low"),
    ("seat_precision", "precision, expert in seat", "low"),
    ("recall", "recall", "low"),
    ("seat_recall", "recall, expert in seat", "low"),
    ("recall_minus_seat", "recall − seat's", "low"),
    ("rate_vs_seat", "rate / seat's", "far"),
    ("acceptance", "acceptance, last supervised round", "low"),
    ("seat_acceptance", "acceptance, expert in seat", "low"),
    ("acceptance_vs_seat", "acceptance / seat's", "low"),
)


def summary(lines: Sequence[dict[str, Any]]) -> dict[str, Any]:
    rates = [line["rate_vs_seat"] for line in lines if line["rate_vs_seat"] is not None]
    return {
        **{key: spread([line[key] for line in lines], worst=w) for key, _, w in ROWS},
        # rates are rounded to 0.001: 0.85 is in the band, not 0.15000000000000002 out of it
        "rate_within_15_percent": sum(abs(r - 1) <= RATE_BAND + 1e-9 for r in rates),
        "rates_compared": len(rates),  # an instructor who never acted alone has no rate
        "instructors": len(lines),
    }


def table(result: dict[str, Any], *, learner: str, title: str) -> str:
    def f(v: float | None) -> str:
        return "-" if v is None else f"{v:.2f}"

    lines = [title, "", f"| `{learner}` | median | 10th percentile | worst |", "|---|---|---|---|"]
    for key, name, _ in ROWS:
        s = result[key]
        lines.append(f"| {name} | {f(s['median'])} | {f(s['p10'])} | {f(s['worst'])} |")
    lines += [
        "",
        f"rate within ±15 % of the seat's: {result['rate_within_15_percent']} of the "
        f"{result['rates_compared']} instructors with a rate ({result['instructors']} drawn; "
        "one whose seat never acted alone has none, nor figures)",
    ]
    return "\n".join(lines)


def run_population(
    *, size: int, population_seed: int, learner: str, out: Path, jobs: int = 1, **options: Any
) -> tuple[dict[str, Any], str]:
    """Run every instructor with `learner` and the expert in its seat; the spread and a table."""
    jobs_list = [
        (n, population_seed, name, {**options, "out": str(out)})
        for n in range(size)
        for name in (learner, ORACLE)
    ]
    done: dict[tuple[int, str], dict[str, Any]] = {}
    if jobs <= 1:
        for job in jobs_list:
            n, name, result = _one(job)
            done[n, name] = result
    else:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            for n, name, result in pool.map(_one, jobs_list):
                done[n, name] = result
    drawn = population(size, seed=population_seed)
    lines = [
        {"instructor": drawn[n].name, **figures(done[n, learner], done[n, ORACLE])}
        for n in range(size)
    ]
    result = {
        "population_seed": population_seed,
        "learner": learner,
        **summary(lines),
        "by_instructor": lines,
        "instructors_drawn": [i.describe() for i in drawn],
    }
    protocol = options.get("protocol", "default")
    title = (
        f"population seed {population_seed}: {size} drawn instructors, "
        f"{options.get('participants_n')} participants, protocol {protocol}"
    )
    text = table(result, learner=learner, title=title)
    out.mkdir(parents=True, exist_ok=True)
    (out / "population.json").write_text(json.dumps(result, indent=2, default=str) + "\n")
    (out / "population.md").write_text(text + "\n")
    return result, text
