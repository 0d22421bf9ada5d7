"""`insitu companion evaluate`, `insitu research distributions` and `insitu research tutor`: the
papers' analyses on files from anywhere (app/research/imports.py), printed and written; and
`insitu research bundle`, a database's export bundle without a server."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from app.cli_simulations import write_report


def _refused(command: str, error: Exception) -> int:
    print(f"insitu {command}: {error}", file=sys.stderr)
    return 2


def companion_evaluate(args: argparse.Namespace) -> int:
    from app.research.imports import Refused, read_ratings
    from app.scenarios.companion.evaluation import evaluate

    try:
        with Path(args.ratings).open(newline="", encoding="utf-8-sig") as lines:
            users = read_ratings(lines)
    except (OSError, Refused) as error:
        return _refused("companion evaluate", error)
    return write_report(evaluate(users), args.json)


def research_distributions(args: argparse.Namespace) -> int:
    from app.research import imports

    path = Path(args.events)
    jsonl = path.suffix in (".jsonl", ".ndjson")
    report: dict[str, Any] = {}
    try:
        for by in ("condition", "participant") if args.by == "both" else (args.by,):
            with path.open(newline="", encoding="utf-8-sig") as lines:
                report[by] = imports.distributions(imports.read_events(lines, jsonl=jsonl), by=by)
    except (OSError, imports.Refused) as error:
        return _refused("research distributions", error)
    if args.compare:
        names = args.compare.split(",")
        if len(names) != 2:
            return _refused("research distributions", ValueError("--compare takes A,B"))
        by = "participant" if args.by == "both" else args.by
        counts = {g: r["counts"] for g, r in report[by]["groups"].items()}
        try:
            result = imports.compare(counts, *names)
        except KeyError as error:
            return _refused("research distributions", error)
        report["compare"] = {"a": names[0], "b": names[1], "by": by, **vars(result)}
    return write_report(report if args.by == "both" or args.compare else report[args.by], args.json)


def research_tutor(args: argparse.Namespace) -> int:
    from app.research import imports

    try:
        with Path(args.puzzles).open(newline="", encoding="utf-8-sig") as lines:
            puzzles = imports.read_puzzles(lines)
    except (OSError, imports.Refused) as error:
        return _refused("research tutor", error)
    return write_report(imports.tutor(puzzles), args.json)


def research_bundle(args: argparse.Namespace) -> int:
    import asyncio

    from app.db import create_engine, create_sessionmaker
    from app.research.bundling import write_bundle
    from app.research.export import Filters
    from app.settings import get_settings

    async def write() -> None:
        engine = create_engine(args.database or get_settings().database_url)
        try:
            filters = Filters(participant=args.participant, condition=args.condition)
            await write_bundle(create_sessionmaker(engine), filters, Path(args.out))
        finally:
            await engine.dispose()

    asyncio.run(write())
    print(f"wrote {args.out}")
    return 0


def add_commands(commands: Any, companion: Any) -> None:
    """The commands above, under `insitu research` and `insitu companion`."""
    p = companion.add_parser(
        "evaluate", help="paper 002's evaluation (pooled, as the paper, and per user) of a CSV"
    )
    p.add_argument(
        "--ratings",
        required=True,
        help="CSV: user,condition,activity,survey,q; or paper 002's appendix as printed "
        "(tab separated: Id, Cond, Photos_<Cat>_Real|Pred, ...)",
    )
    p.add_argument("--json", help="also write the report to this file")
    p.set_defaults(run=companion_evaluate)

    research = commands.add_parser("research", help="the papers' analyses on exported files")
    sub = research.add_subparsers(dest="research_command", required=True)
    p = sub.add_parser("distributions", help="Figs. 4-5 and the Fisher test of an events export")
    p.add_argument("--events", required=True, help="an events export, CSV or .jsonl")
    p.add_argument("--by", choices=["condition", "participant", "both"], default="condition")
    p.add_argument("--compare", help="two groups (codes or conditions) to test, e.g. S001,S002")
    p.add_argument("--json", help="also write the report to this file")
    p.set_defaults(run=research_distributions)
    p = sub.add_parser("bundle", help="the export bundle of a database, as GET /api/export/bundle")
    p.add_argument("--database", help="an SQLAlchemy URL (default: APP_DATABASE_URL)")
    p.add_argument("--out", required=True, help="the zip to write")
    p.add_argument("--participant", help="only this participant's rows (a code)")
    p.add_argument("--condition", help="only sessions of this condition")
    p.set_defaults(run=research_bundle)
    p = sub.add_parser("tutor", help="paper 001's pre/post analysis of a puzzles CSV")
    p.add_argument("--puzzles", required=True, help="the puzzles export, or a CSV like it")
    p.add_argument("--json", help="also write the report to this file")
    p.set_defaults(run=research_tutor)
