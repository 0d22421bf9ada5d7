"""`insitu simulate --compare knn,mlp,timing`: the same people, expert and seeds through each
learner, one table. Each learner's run goes to its own folder (`OUT/<learner>/`), so every
figure can be traced to its `summary.json` and database.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

COLUMNS = (
    "learner",
    "rate / expert",
    "moments met ≤10 s",
    "actions ≤10 s of a moment",
    "JS divergence",
    "personalisation p",
    "acceptance by round",
)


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
    }


def _fmt(value: Any, digits: int = 2) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}f}" if value >= 10**-digits or value == 0 else f"{value:.1e}"
    return str(value)


def table(rows: Sequence[dict[str, Any]], *, expert: str) -> str:
    """A Markdown table: one line per learner."""
    lines = [
        f"expert `{expert}`: {_fmt(rows[0]['expert_per_min'])} actions/min while teaching",
        "",
        "| " + " | ".join(COLUMNS) + " |",
        "|" + "---|" * len(COLUMNS),
    ]
    for r in rows:
        rounds = ", ".join(_fmt(a) for a in r["acceptance_by_round"])
        lines.append(
            f"| {r['learner']} | {_fmt(r['rate_ratio'])}x ({_fmt(r['autonomous_per_min'])}/min) "
            f"| {_fmt(r['moments_met'])} of {r['expert_moments']} "
            f"| {_fmt(r['within_10_s'])} of {r['autonomous_actions']} "
            f"| {_fmt(r['divergence'], 3)} | {_fmt(r['personalisation_p'], 3)} | {rounds} |"
        )
    return "\n".join(lines)


def compare(
    learners: Sequence[str],
    *,
    out: Path,
    run: Callable[..., dict[str, Any]],
    **options: Any,
) -> tuple[list[dict[str, Any]], str]:
    """Run each learner with the same options; its rows and the table."""
    rows = []
    expert = options.get("expert_name", "coach")
    for learner in learners:
        report = run(classifier=learner, out=out / learner, **options)
        rows.append(row(report))
    return rows, table(rows, expert=expert)
