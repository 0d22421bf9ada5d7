"""`insitu simulate --compare knn,mlp,timing`: the same people, expert and seeds through each
learner, one table. Each learner's run goes to its own folder (`OUT/<learner>/`), so every
figure can be traced to its `summary.json` and database.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from app.kit.statistics import jensen_shannon
from app.scenarios.c25k.simulation.oracle import NAME as ORACLE

COLUMNS = (
    "learner",
    "rate / expert",
    "moments met ≤10 s",
    "actions ≤10 s of a moment",
    "JS divergence",
    "personalisation p",
    "acceptance by round",
    "precision",
    "recall",
)
# With the expert in the learner's seat among the learners, against its autonomous sessions.
SEAT_COLUMNS = ("rate / expert in seat", "JS to expert in seat")


def row(report: dict[str, Any]) -> dict[str, Any]:
    """The comparison's figures from one run's summary."""
    expert = report.get("expert_actions_per_minute")
    autonomous = report["rates"].get("autonomous_actions_per_minute")
    timing = report["timing"]
    return {
        "learner": report["learner"],
        "expert_per_min": expert,
        "autonomous_per_min": autonomous,
        "rate_ratio": round(autonomous / expert, 3) if expert and autonomous is not None else None,
        "moments_met": timing["expert_moments_met_within_10_s"],
        "expert_moments": timing["expert_moments"],
        "within_10_s": timing["within_10_s"],
        "autonomous_actions": timing["actions"],
        "divergence": report["distribution_divergence"],
        "personalisation_p": report["personalisation_p"],
        "acceptance_by_round": report["acceptance_by_round"],
        "precision": timing.get("precision"),
        "recall": timing.get("recall"),
        "autonomous_distribution": report["autonomous_distribution"],
    }


def against_seat(rows: Sequence[dict[str, Any]]) -> None:
    """Each row against the expert's own autonomous sessions, when the expert was run: the
    rate as a multiple of the expert's in the same weeks and JS to what the expert did there
    (the plain columns compare with the taught weeks, whose runs are shorter)."""
    seat = next((r for r in rows if r["learner"] == ORACLE), None)
    for r in rows:
        if seat is None or not seat["autonomous_per_min"] or r["autonomous_per_min"] is None:
            r["rate_vs_seat"] = r["divergence_vs_seat"] = None
            continue
        r["rate_vs_seat"] = round(r["autonomous_per_min"] / seat["autonomous_per_min"], 3)
        ours, theirs = r["autonomous_distribution"], seat["autonomous_distribution"]
        r["divergence_vs_seat"] = round(jensen_shannon(theirs, ours), 4) if ours else None


def _fmt(value: Any, digits: int = 2) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}f}" if value >= 10**-digits or value == 0 else f"{value:.1e}"
    return str(value)


def table(rows: Sequence[dict[str, Any]], *, expert: str) -> str:
    """A Markdown table: one line per learner."""
    seat = any(r.get("rate_vs_seat") is not None for r in rows)
    columns = COLUMNS + SEAT_COLUMNS if seat else COLUMNS
    lines = [
        f"expert `{expert}`: {_fmt(rows[0]['expert_per_min'])} actions/min while teaching",
        "",
        "| " + " | ".join(columns) + " |",
        "|" + "---|" * len(columns),
    ]
    for r in rows:
        rounds = ", ".join(_fmt(a) for a in r["acceptance_by_round"])
        lines.append(
            f"| {r['learner']} | {_fmt(r['rate_ratio'])}x ({_fmt(r['autonomous_per_min'])}/min) "
            f"| {_fmt(r['moments_met'])} of {r['expert_moments']} "
            f"| {_fmt(r['within_10_s'])} of {r['autonomous_actions']} "
            f"| {_fmt(r['divergence'], 3)} | {_fmt(r['personalisation_p'], 3)} | {rounds} "
            f"| {_fmt(r['precision'])} | {_fmt(r['recall'])} |"
            + (
                f" {_fmt(r.get('rate_vs_seat'))}x | {_fmt(r.get('divergence_vs_seat'), 3)} |"
                if seat
                else ""
            )
        )
    return "\n".join(lines)


def compare(
    learners: Sequence[str],
    *,
    out: Path,
    run: Callable[..., dict[str, Any]],
    jobs: int = 1,
    **options: Any,
) -> tuple[list[dict[str, Any]], str]:
    """Run each learner with the same options (`jobs` at once, each in its own process: the
    runs share nothing, so each summary is the one it would be alone); its rows and the table."""
    expert = options.get("expert_name", "coach")
    if jobs <= 1:
        reports = [run(classifier=name, out=out / name, **options) for name in learners]
    else:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = [
                pool.submit(run, classifier=name, out=out / name, **options) for name in learners
            ]
            reports = [future.result() for future in futures]
    rows = [row(report) for report in reports]
    against_seat(rows)
    return rows, table(rows, expert=expert)
