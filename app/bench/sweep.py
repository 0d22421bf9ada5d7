"""`insitu bench --sweep 10,50,100,200,400`: the capacity curve (issue 24).

The same load as `insitu bench` (app/bench/load.py) at each number of sessions, one after
another, each against a fresh server process: p50/p99 tick→tablet and suggestion→tablet, the
server's CPU (fraction of one core) and memory per session, written as a markdown table and a
PNG plot. On a 2-core machine the bench client shares the server's cores; the figures are for
that machine, and say so.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from app.bench import load

COLUMNS = (
    ("sessions", "sessions"),
    ("tick p50 (ms)", ("tick_to_tablet_ms", "p50")),
    ("tick p99 (ms)", ("tick_to_tablet_ms", "p99")),
    ("suggestion p50 (ms)", ("suggestion_to_tablet_ms", "p50")),
    ("suggestion p99 (ms)", ("suggestion_to_tablet_ms", "p99")),
    ("CPU per session (core)", ("cpu_per_session",)),
    ("MB per session", ("mb_per_session",)),
    ("events lost", ("events_lost",)),
)


def _get(report: dict[str, Any], path: Any) -> Any:
    if isinstance(path, str):
        return report.get(path)
    value: Any = report
    for key in path:
        value = None if value is None else value.get(key)
    return value


def table(rows: list[dict[str, Any]]) -> str:
    lines = [
        "| " + " | ".join(name for name, _ in COLUMNS) + " |",
        "|" + "---|" * len(COLUMNS),
    ]
    for row in rows:
        lines.append("| " + " | ".join(str(_get(row, path)) for _, path in COLUMNS) + " |")
    return "\n".join(lines)


def plot(rows: list[dict[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = [r["sessions"] for r in rows]
    fig, (latency, cpu, memory) = plt.subplots(1, 3, figsize=(14, 4.2))
    for key, label, style in (
        ("tick_to_tablet_ms", "tick → tablet", "-"),
        ("suggestion_to_tablet_ms", "suggestion → tablet", "--"),
    ):
        for q, marker in (("p50", "o"), ("p99", "s")):
            latency.plot(n, [r[key][q] for r in rows], style, marker=marker, label=f"{label} {q}")
    latency.set(xlabel="live sessions", ylabel="latency (ms)", title="Latency to the tablet")
    latency.set_yscale("log")
    latency.legend(fontsize=8)
    latency.grid(alpha=0.3)
    # One quantity per axis: CPU and memory have their own panels.
    cpu.plot(n, [r["cpu_per_session"] * 100 for r in rows], "-o")
    cpu.set(xlabel="live sessions", ylabel="% of one core", title="Server CPU per session")
    memory.plot(n, [r["mb_per_session"] for r in rows], "-s")
    memory.set(xlabel="live sessions", ylabel="MB", title="Server memory per session")
    for axis in (cpu, memory):
        axis.set_ylim(bottom=0)
        axis.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run(*, sizes: list[int], seconds: float, seed: int, out: Path) -> list[dict[str, Any]]:
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for sessions in sizes:
        report = load.run(sessions=sessions, seconds=seconds, seed=seed)
        report["sessions"] = sessions
        rows.append(report)
        print(table(rows[-1:]).splitlines()[-1], file=sys.stderr, flush=True)
    (out / "sweep.json").write_text(json.dumps(rows, indent=2) + "\n")
    (out / "sweep.md").write_text(table(rows) + "\n")
    plot(rows, out / "sweep.png")
    return rows
