"""`insitu bench`: the benchmarks, each printing figures beside a baseline of the same run."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any


def run(args: argparse.Namespace) -> int:
    # One core, as the targets are stated: BLAS must not spread a decision over both.
    for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(name, "1")
    if args.abuse:
        from app.bench import abuse

        chosen = [int(n) for n in args.rows.split(",")]
        found = abuse.main(rows=chosen, full=not args.small, database=args.database)
        return 0 if all(r.held for r in found) else 1
    if args.target == "simulate":
        from app.bench import simulate as simulate_bench

        simulate_bench.main(
            baseline=args.baseline,
            simulate_args=args.simulate_args,
            rounds=args.rounds,
            code=args.code,
            same_as=args.same_as,
        )
        return 0
    if args.target == "export":
        from app.bench import export as export_bench

        export_bench.main(events=args.events)
        return 0
    if args.target == "server" and args.sweep:
        from app.bench import sweep

        rows = sweep.run(
            sizes=[int(n) for n in args.sweep.split(",")],
            seconds=args.seconds,
            seed=args.seed,
            out=Path(args.out),
            processes=args.processes,
            database=args.database,
            floor_seconds=args.floor_seconds,
        )
        print(sweep.table(rows))
        name = "sweep" if args.processes == 1 else f"sweep-{args.processes}"
        print(f"  written: {args.out}/{name}.md, {name}.json, {name}.png", file=sys.stderr)
        return 0
    if args.target == "server":
        import json

        from app.bench import load

        report = load.run(
            sessions=args.sessions,
            seconds=args.seconds,
            seed=args.seed,
            json_path=Path(args.json) if args.json else None,
            servers=[u.rstrip("/") for u in args.servers.split(",")] if args.servers else None,
            pin=not args.no_pin,
            floor_seconds=args.floor_seconds,
        )
        print(json.dumps(report, indent=2))
        print(load.verdict(report), file=sys.stderr)
        return 0
    from app.bench import learner as learner_bench

    sizes = [int(n) for n in args.sizes.split(",")]
    learner_bench.main(sizes=sizes, queries=args.queries, seed=args.seed)
    return 0


def add_parser(commands: Any) -> None:
    """`insitu bench` and its options, on the `insitu` command's subparsers."""
    from app.bench import simulate as simulate_bench  # its defaults; stdlib only

    p = commands.add_parser("bench", help="benchmarks that print figures")
    p.add_argument(
        "target",
        nargs="?",
        choices=["server", "learner", "export", "simulate"],
        default="server",
        help="server (default): sessions over websockets; learner: the KNN against Algorithm 3;"
        " export: memory while a million events stream out; simulate: insitu simulate's"
        " seconds per session against a baseline commit, in turn",
    )
    p.add_argument(
        "--baseline",
        default=simulate_bench.BASELINE,
        help="simulate: the commit to compare with (default: the one before issue 32's speed work)",
    )
    p.add_argument(
        "--simulate-args",
        default=simulate_bench.DEFAULT_ARGS,
        help="simulate: the arguments of both runs of insitu simulate (a --compare too)",
    )
    p.add_argument("--rounds", type=int, default=2, help="simulate: runs of each, in turn")
    p.add_argument("--code", help="simulate: measure this commit, not the working tree")
    p.add_argument(
        "--same-as",
        help="simulate: the commit whose results this tree's must equal, run once untimed "
        "(default: the baseline's; needed once a change meant to change them)",
    )
    p.add_argument("--events", type=int, default=1_000_000, help="export: events to export")
    p.add_argument("--sessions", type=int, default=10, help="server: concurrent sessions")
    p.add_argument("--seconds", type=float, default=60, help="server: how long they run")
    p.add_argument("--json", help="server: also write the report to this file")
    p.add_argument("--sweep", help="server: the capacity curve at these sizes, e.g. 10,50,100")
    p.add_argument(
        "--floor-seconds",
        type=float,
        default=10.0,
        help="server: the bare websocket push (the transport's floor) before and after, this long"
        " each (0: none)",
    )
    p.add_argument("--out", default="var/sweep", help="server --sweep: folder for table and plot")
    p.add_argument(
        "--no-pin",
        action="store_true",
        help="server: leave the server and this client on any core (default: apart, if 2+)",
    )
    p.add_argument(
        "--processes",
        type=int,
        default=1,
        help="server --sweep: server processes sharing one database and Redis (scaling out)",
    )
    p.add_argument(
        "--database",
        help="server --sweep --processes: the database they share (default: a new SQLite file)",
    )
    p.add_argument(
        "--servers",
        help="server: URLs of running processes sharing one database (APP_REDIS_URL set, and "
        "APP_AUTH__SOCKETS_PER_PRINCIPAL above the sessions: one sign-in serves every tablet); "
        "each session's kiosk on one, its tablet on the next. `--sweep N --processes 2 "
        "--database URL` starts such processes itself, with what they need",
    )
    p.add_argument(
        "--abuse",
        action="store_true",
        help="issue 31's attacks, each against a live session: its longest gap between states",
    )
    p.add_argument("--rows", default="1,2,3,4,5,7", help="--abuse: which rows of the table")
    p.add_argument("--small", action="store_true", help="--abuse: the tests' scale")
    p.add_argument("--sizes", default="1000,10000,100000,1000000", help="learner: store sizes")
    p.add_argument("--queries", type=int, default=200, help="learner: timed calls per figure")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(run=run)
