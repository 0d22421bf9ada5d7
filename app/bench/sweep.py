"""`insitu bench --sweep 10,50,100,200,400`: the capacity curve (issue 24).

The same load as `insitu bench` (app/bench/load.py) at each number of sessions, one after
another, each against a fresh server process: p50/p99 tick→tablet and suggestion→tablet, the
server's CPU (fraction of one core) and memory per session, written as a markdown table and a
PNG plot. On a 2-core machine the bench client shares the server's cores; the figures are for
that machine, and say so.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import uuid
from pathlib import Path
from typing import Any

from app.bench import load, process

COLUMNS = (
    ("sessions", "sessions"),
    ("processes", "servers"),
    ("tick p50 (ms)", ("tick_to_tablet_ms", "p50")),
    ("tick p99 (ms)", ("tick_to_tablet_ms", "p99")),
    ("suggestion p50 (ms)", ("suggestion_to_tablet_ms", "p50")),
    ("suggestion p99 (ms)", ("suggestion_to_tablet_ms", "p99")),
    ("CPU per session (core)", ("cpu_per_session",)),
    ("MB per session", ("mb_per_session",)),
    ("events lost", ("events_lost",)),
    # The bare push to as many sockets, the same sitting (issue 35): the lower of two runs.
    ("floor p99 (ms)", ("floor", "p99_ms")),
    ("floor CPU per session (core)", ("floor", "cpu_per_session")),
    ("tick p99 / floor", ("p99_of_floor", "tick_to_tablet_ms")),
    ("suggestion p99 / floor", ("p99_of_floor", "suggestion_to_tablet_ms")),
    # How loaded the machine was (1-minute load before the run), and the sockets' sign-in time
    ("load", ("machine", "load_1min")),
    ("sign-in (s)", ("sign_in_s",)),
)


def floor_cpu(report: dict[str, Any]) -> float | None:
    """The floor's CPU per socket, the lower of its runs (None without a floor)."""
    runs = report.get("floor", {}).get("runs") or []
    return min(r["cpu_per_session"] for r in runs) if runs else None


def _get(report: dict[str, Any], path: Any) -> Any:
    if isinstance(path, str):
        return report.get(path)
    if path == ("floor", "cpu_per_session"):
        return floor_cpu(report)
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
        cells = (_get(row, path) for _, path in COLUMNS)
        lines.append("| " + " | ".join("-" if c is None else str(c) for c in cells) + " |")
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
    floors = [_get(r, ("floor", "p99_ms")) for r in rows]
    if any(f is not None for f in floors):
        latency.plot(n, floors, ":", color="grey", marker="^", label="floor p99 (bare push)")
    latency.set(xlabel="live sessions", ylabel="latency (ms)", title="Latency to the tablet")
    latency.set_yscale("log")
    latency.legend(fontsize=8)
    latency.grid(alpha=0.3)
    # One quantity per axis: CPU and memory have their own panels.
    cpu.plot(n, [r["cpu_per_session"] * 100 for r in rows], "-o", label="server")
    floor_cpus = [floor_cpu(r) for r in rows]
    if any(f is not None for f in floor_cpus):
        cpu.plot(n, [None if f is None else f * 100 for f in floor_cpus], ":^", color="grey")
        cpu.legend(["server", "floor (bare push)"], fontsize=8)
    cpu.set(xlabel="live sessions", ylabel="% of one core", title="Server CPU per session")
    memory.plot(n, [r["mb_per_session"] for r in rows], "-s")
    memory.set(xlabel="live sessions", ylabel="MB", title="Server memory per session")
    for axis in (cpu, memory):
        axis.set_ylim(bottom=0)
        axis.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run(
    *,
    sizes: list[int],
    seconds: float,
    seed: int,
    out: Path,
    processes: int = 1,
    database: str | None = None,
    floor_seconds: float = 10.0,
) -> list[dict[str, Any]]:
    """The curve with one server process (started by `load.run`), or `processes` of them
    sharing one database (a new SQLite file, or `database`, e.g. PostgreSQL) and a Redis hub,
    each session's tablet on another process than its session."""
    out.mkdir(parents=True, exist_ok=True)
    rows: list[dict[str, Any]] = []
    name = "sweep" if processes == 1 else f"sweep-{processes}"
    for sessions in sizes:
        try:
            if processes == 1:
                report = load.run(
                    sessions=sessions, seconds=seconds, seed=seed, floor_seconds=floor_seconds
                )
            else:
                report = _cluster_run(
                    sessions=sessions, seconds=seconds, seed=seed, n=processes, database=database
                )
        except Exception as error:  # a size that cannot run: say why, keep the rows before it
            print(f"  {sessions} sessions did not run: {error!r}"[:2000], file=sys.stderr)
            (out / f"{name}-failed.txt").write_text(f"{sessions} sessions: {error!r}\n")
            break
        report["sessions"] = sessions
        rows.append(report)
        print(table(rows[-1:]).splitlines()[-1], file=sys.stderr, flush=True)
        # Written after each size: a long sweep that fails late keeps what it measured.
        (out / f"{name}.json").write_text(json.dumps(rows, indent=2) + "\n")
        (out / f"{name}.md").write_text(table(rows) + "\n")
    if rows:
        plot(rows, out / f"{name}.png")
    return rows


def _cluster_run(
    *, sessions: int, seconds: float, seed: int, n: int, database: str | None
) -> dict[str, Any]:
    """`n` fresh `insitu serve` processes on one database and Redis (127.0.0.1:6379 unless
    APP_REDIS_URL says otherwise), under a prefix of their own; each pinned to a core."""
    folder = Path(tempfile.mkdtemp(prefix="insitu-sweep-"))
    env = {
        **load.server_env(database or f"sqlite+aiosqlite:///{folder / 'bench.db'}"),
        "APP_REDIS_URL": os.environ.get("APP_REDIS_URL", "redis://127.0.0.1:6379/0"),
        "APP_REDIS_PREFIX": f"insitu-sweep-{uuid.uuid4().hex[:8]}",
    }
    servers = []
    cpus = sorted(os.sched_getaffinity(0))
    try:
        for k in range(n):  # one after another: the first migrates and seeds the database
            server, url = process.serve(env)
            process.pin(server.pid, {cpus[k % len(cpus)]})
            servers.append((server, url))
        return load.run(
            sessions=sessions,
            seconds=seconds,
            seed=seed,
            servers=[url for _, url in servers],
            pids=[server.pid for server, _ in servers],
        )
    finally:
        for server, _ in servers:
            process.stop(server)
