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
from app.scenarios.c25k.simulation.metrics import WINDOW_S
from app.scenarios.c25k.simulation.oracle import NAME as ORACLE
from app.scenarios.c25k.simulation.population import Instructor, population
from app.scenarios.c25k.simulation.run import plan
from app.scenarios.c25k.state import SINCE_SCALE_S
from app.sessions.engine import EngineSettings

RATE_BAND = 0.15  # "rate within ±15 % of the seat"
RUNS_A_WEEK = 3  # Couch to 5K's: session k of a participant is run k % 3 + 1 of week k // 3 + 1
FIGURES = (
    *("precision", "seat_precision", "recall", "seat_recall", "recall_minus_seat"),
    *("rate_vs_seat", "acceptance", "seat_acceptance", "acceptance_vs_seat"),
)


# What a seat's summary must say to stand for this run's seat (`reuse_seat`): its options.
SAME_RUN = {
    "seed": "seed",
    "participants": "participants_n",
    "sessions_per_participant": "sessions",
    "autonomous_per_participant": "autonomous",
    "condition": "condition",
}


def reusable(summary: dict[str, Any], options: dict[str, Any], *, instructor: str) -> bool:
    """Whether a seat's earlier `summary.json` was run with these options: the same instructor,
    people, seeds, shape, rate limit, features and protocol (its code is the caller's to vouch
    for: the seat reads no learner, so a change of learner does not change it)."""
    condition = options.get("condition")
    interval = options.get("min_interval_s")
    interval = EngineSettings().min_interval_s if interval is None else interval
    wanted = {
        "seed": options.get("seed"),
        "participants_n": options.get("participants_n"),
        "sessions": options.get("sessions"),
        "autonomous": options.get("autonomous", 0),
        "condition": getattr(condition, "value", condition),
    }
    return (
        summary.get("learner") == ORACLE
        and summary.get("expert") == instructor
        and all(summary.get(key) == wanted[name] for key, name in SAME_RUN.items())
        and summary.get("protocol", "default") == options.get("protocol", "default")
        and sorted(summary.get("features_removed", ())) == sorted(options.get("without", ()))
        and summary.get("min_interval_s") == interval
    )


def _one(job: tuple[int, int, str, dict[str, Any]]) -> tuple[int, str, dict[str, Any]]:
    """One instructor's run with one learner, in a worker process (the seat's read back from
    its earlier summary instead, with `reuse_seat`, when that was run with the same options)."""
    from app.scenarios.c25k.simulation.run import run

    n, population_seed, learner, options = job
    options = dict(options)
    instructor = population(n + 1, seed=population_seed)[n]
    out = Path(options.pop("out")) / instructor.name / learner
    reuse = options.pop("reuse_seat", False) and learner == ORACLE
    earlier = out / "summary.json"
    report = json.loads(earlier.read_text()) if reuse and earlier.exists() else None
    if report is None or not reusable(report, options, instructor=instructor.name):
        report = run(classifier=learner, out=out, instructor=instructor, quiet=True, **options)
    return n, learner, row(report) | {"last_acceptance": _last(report["acceptance_by_round"])}


def _weeks(options: dict[str, Any]) -> int:
    """The programme weeks a run reaches: three runs a week, every session one run."""
    shape = plan(
        options.get("protocol", "default"),
        0,
        sessions=options["sessions"],
        autonomous=options.get("autonomous", 0),
        condition=options["condition"],
    )
    return (len(shape) - 1) // RUNS_A_WEEK + 1


def never_acts(instructor: Instructor, weeks: int) -> bool:
    """Whether its gap is over `time_since_last_action`'s cap (60 s) in each of the first
    `weeks` weeks: the state never says that much time has passed, so it never initiates nor
    wants anything, at the tablet or in the seat (even read `WINDOW_S` short, once over 70 s),
    and has no figures. Run, it would cost as much as any other; it is reported, not run."""
    return all(
        (instructor.for_week(week).min_gap_s - WINDOW_S) / SINCE_SCALE_S > 1.0
        and instructor.for_week(week).min_gap_s / SINCE_SCALE_S > 1.0
        for week in range(1, weeks + 1)
    )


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
        "never_act": sum(bool(line.get("never_acts")) for line in lines),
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
        "one whose seat never acted alone has none, nor figures; "
        f"{result['never_act']} with a gap over the state's 60 s in every week run never act "
        "and were not run)",
    ]
    return "\n".join(lines)


def run_population(
    *,
    size: int,
    population_seed: int,
    learner: str,
    out: Path,
    jobs: int = 1,
    reuse_seat: bool = False,
    **options: Any,
) -> tuple[dict[str, Any], str]:
    """Run every instructor with `learner` and the expert in its seat; the spread and a table.
    `reuse_seat`: a seat already in `out` from a run with the same options is read back, not
    run again (the seat reads no learner: tuning a learner need not run its ceiling twice)."""
    drawn = population(size, seed=population_seed)
    weeks = _weeks(options)
    inert = {n for n, one in enumerate(drawn) if never_acts(one, weeks)}
    jobs_list = [
        (n, population_seed, name, {**options, "out": str(out), "reuse_seat": reuse_seat})
        for n in range(size)
        if n not in inert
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
    lines = [
        {"instructor": drawn[n].name, "never_acts": True, **dict.fromkeys(FIGURES)}
        if n in inert
        else {"instructor": drawn[n].name, **figures(done[n, learner], done[n, ORACLE])}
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
