"""`insitu simulate`, `insitu tutor simulate` and `insitu companion simulate`: the three
scenarios headless on the simulated clock, their reports printed and written."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from app.learning.registry import known
from app.scenarios.c25k.simulation.oracle import NAME as ORACLE


def write_report(report: dict[str, Any], path: str | None) -> int:
    """Print a JSON report, and write it to `path` too when one is given."""
    text = json.dumps(report, indent=2)
    if path:
        Path(path).write_text(text + "\n")
    print(text)
    return 0


def simulate(args: argparse.Namespace) -> int:
    from app.scenarios.c25k.simulation import expert
    from app.scenarios.c25k.simulation.run import run as run_simulation
    from app.sessions.kinds import Condition

    if args.expert not in expert.available():
        print(
            f"insitu simulate: no expert {args.expert!r}; shipped: {', '.join(expert.available())}",
            file=sys.stderr,
        )
        return 2
    from app.scenarios.c25k.state import C25K_SCHEMA

    without = frozenset(f for f in (args.without or "").split(",") if f)
    unknown = sorted(without - set(C25K_SCHEMA.names))
    if unknown:
        print(f"insitu simulate: unknown features {', '.join(unknown)}", file=sys.stderr)
        return 2
    paper = args.protocol == "paper"
    shape = {
        "participants_n": args.participants or (6 if paper else 3),
        "sessions": args.sessions if args.sessions is not None else (5 if paper else 3),
        "autonomous": args.autonomous if args.autonomous is not None else (4 if paper else 0),
        "protocol": args.protocol,
    }
    if args.population:
        from app.scenarios.c25k.simulation.cohort import run_population

        _, text = run_population(
            size=args.population,
            population_seed=args.population_seed,
            learner=args.learner,
            out=Path(args.out),
            jobs=args.jobs,
            reuse_seat=args.reuse_seat,
            condition=Condition(args.condition),
            seed=args.seed,
            min_interval_s=0.0 if args.no_rate_cap else args.min_interval,
            without=without,
            **shape,
        )
        print(text)
        return 0
    if args.compare:
        from app.scenarios.c25k.simulation.compare import compare

        learners = [name for name in args.compare.split(",") if name]
        unknown = sorted(set(learners) - {*known(), ORACLE})
        if unknown:
            print(
                f"insitu simulate: unknown learners {', '.join(unknown)}; "
                f"known: {', '.join([*known(), ORACLE])}",
                file=sys.stderr,
            )
            return 2
        rows, text = compare(
            learners,
            out=Path(args.out),
            run=run_simulation,
            condition=Condition(args.condition),
            seed=args.seed,
            expert_name=args.expert,
            min_interval_s=0.0 if args.no_rate_cap else args.min_interval,
            without=without,
            jobs=args.jobs,
            quiet=args.jobs > 1,  # one progress line each would interleave
            **shape,
        )
        (Path(args.out) / "compare.json").write_text(json.dumps(rows, indent=2) + "\n")
        (Path(args.out) / "compare.md").write_text(text + "\n")
        print(text)
        return 0
    report = run_simulation(
        condition=Condition(args.condition),
        seed=args.seed,
        out=Path(args.out),
        expert_name=args.expert,
        classifier=args.learner,
        min_interval_s=0.0 if args.no_rate_cap else args.min_interval,
        without=without,
        plots=args.plots,
        **shape,
    )
    print(
        f"{len(report['sessions'])} sessions, {report['simulated_s']:.0f} s simulated in "
        f"{report['wall_s']} s; {report['training_instances']} training instances; "
        f"wrote {args.out}/summary.json and {report['database']}"
    )
    for key in (
        *("acceptance_by_session", "acceptance_by_round"),
        *("learner_actions_per_minute", "learner_actions_of", "expert_actions_per_minute"),
        *("distribution_divergence", "personalisation_p", "timing"),
    ):
        print(f"  {key}: {json.dumps(report[key])}")
    for plot in report.get("plots", []):
        print(f"  plot: {plot}")
    return 0


def tutor_simulate(args: argparse.Namespace) -> int:

    from app.scenarios.nonogram.policies import Policy
    from app.scenarios.nonogram.simulation import compare, table
    from app.scenarios.nonogram.tutor import TutorSettings

    names = args.compare.split(",") if args.compare else [args.policy]
    policies = tuple(Policy(n) for n in names if n not in ("random", "oracle"))
    if not policies:
        print("--compare needs at least one policy (exp3, thompson)", file=sys.stderr)
        return 2
    settings = TutorSettings(
        interaction=(args.level,) * args.puzzles, gamma=args.gamma, policy=policies[0]
    )

    def progress(done: int, total: int) -> None:
        if done % max(total // 20, 1) == 0:
            print(f"\r  simulated people {done}/{total}", end="", file=sys.stderr, flush=True)

    report = compare(seeds=args.seeds, settings=settings, policies=policies, progress=progress)
    print(file=sys.stderr)
    print(table(report), file=sys.stderr)
    return write_report(report, args.json)


def companion_simulate(args: argparse.Namespace) -> int:

    from app.scenarios.companion.simulation import compare

    def progress(done: int, total: int) -> None:
        print(f"\r  simulated users {done}/{total}", end="", file=sys.stderr, flush=True)

    report = compare(users=args.users, sessions=args.sessions, seed=args.seed, progress=progress)
    print(file=sys.stderr)
    return write_report(report, args.json)
