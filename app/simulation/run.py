"""`insitu simulate`: whole sessions on the simulated clock, written to DIR/insitu.db."""

from __future__ import annotations

import asyncio
import json
import random
import time
from pathlib import Path
from typing import Any

from app import migrate
from app.db import create_engine, create_sessionmaker, transaction
from app.kit.clock import SimulatedClock
from app.moderation.moderator import ModerationError, Origin
from app.participants import service as participants
from app.participants.models import UNIT_FEATURES
from app.participants.schemas import ParticipantCreate
from app.realtime.hub import Hub
from app.robot.mock import MockRobot
from app.seeding import seed_empty
from app.sessions import control, live
from app.sessions.engine import EngineSettings
from app.sessions.models import Condition
from app.sessions.runner import SessionRunner
from app.simulation.expert import ScriptedInstructor

TICK_S = 0.5
# Nobody watches a headless run: state-only ticks may share a commit for up to a minute.
FLUSH_EVERY = 120


async def _people(session: Any, *, count: int, rng: random.Random) -> list[int]:
    existing = [p.id for p in await participants.list_participants(session)]
    for n in range(len(existing), count):
        data = {f: round(rng.uniform(0.1, 0.9), 2) for f in UNIT_FEATURES}
        person = ParticipantCreate(
            code=f"S{n + 1:03d}",
            display_name=f"Runner {n + 1}",
            icon="hare",
            resting_heart_rate=rng.randint(55, 80),
            **data,
        )
        existing.append((await participants.create(session, data=person)).id)
    return existing[:count]


async def _drive(runner: SessionRunner, clock: SimulatedClock, expert: ScriptedInstructor) -> None:
    """Advance time tick by tick, answering and initiating as the scripted instructor."""
    decided: set[str] = set()  # one decision per suggestion: silence stays silence
    while not runner.done.is_set():
        await clock.advance(TICK_S)
        if runner.done.is_set() or runner.mode != "supervised":
            continue
        pending = runner.moderator.pending
        now = clock.now()
        try:
            if pending is not None and now - pending.created_at >= expert.reaction_s:
                if pending.id in decided:
                    continue
                decided.add(pending.id)
                c = pending.candidate
                reply = expert.answer(
                    action_type=c.action_type,
                    style=c.style,
                    task=c.origin is Origin.PROGRAMME,
                    state=runner.state,
                )
                if reply is not None:
                    await control.answer(runner, pending.id, reply)
            elif pending is None and now >= runner.speaking_until:
                wanted = expert.wanted(runner.state)
                if wanted is not None:
                    await control.initiate(runner, *wanted)
        except ModerationError:
            pass  # the item resolved between looking and answering (a timeout): carry on


async def simulate(
    *, participants_n: int, sessions: int, condition: Condition, seed: int, out: Path
) -> dict[str, Any]:
    path = out / "insitu.db"
    url = f"sqlite+aiosqlite:///{path}"
    await asyncio.to_thread(migrate.upgrade, url)
    database = create_engine(url)
    sessionmaker = create_sessionmaker(database)
    rng = random.Random(seed)
    async with transaction(sessionmaker) as db:
        await seed_empty(db, demo=True)
        people = await _people(db, count=participants_n, rng=rng)
    clock = SimulatedClock()
    robots: dict[int, MockRobot] = {}
    engine = await live.build_engine(
        sessionmaker,
        hub=Hub(),
        clock=clock,
        robot_for=lambda sid: robots.setdefault(sid, MockRobot()),
        settings=EngineSettings(seed=seed, flush_every=FLUSH_EVERY),
    )
    started = time.perf_counter()
    results: list[dict[str, Any]] = []
    for round_ in range(sessions):
        for person in people:
            expert = ScriptedInstructor(seed=seed * 7919 + round_ * 101 + person)
            runner = await live.start(engine, participant_id=person, condition=condition)
            await _drive(runner, clock, expert)
            if runner.task is not None:
                await runner.task
            summary = runner.final_summary or runner.summary()
            outcomes = summary["outcomes"]
            answered = sum(
                outcomes.get(k, 0) for k in ("accepted", "refused", "not_now", "passive_accepted")
            )
            results.append(
                {
                    "session_id": runner.id,
                    "participant_id": person,
                    "round": round_ + 1,
                    "week": runner.week,
                    "run": runner.run,
                    "condition": condition.value,
                    "acceptance": None
                    if not answered
                    else round(
                        (outcomes.get("accepted", 0) + outcomes.get("passive_accepted", 0))
                        / answered,
                        3,
                    ),
                    "robot_commands": len(robots[runner.id].commands),
                    **summary,
                }
            )
            print(
                f"session {runner.id}: participant {person}, week {runner.week} run {runner.run}, "
                f"{summary['executed']} actions, outcomes {outcomes}",
                flush=True,
            )
    await database.dispose()
    report = {
        "seed": seed,
        "condition": condition.value,
        "participants": participants_n,
        "sessions_per_participant": sessions,
        "simulated_s": round(clock.now(), 1),
        "wall_s": round(time.perf_counter() - started, 2),
        "threshold": {
            "style": engine.learner.style.threshold,
            "action_type": engine.learner.action_type.threshold,
        },
        "training_instances": len(engine.learner.style) + len(engine.learner.action_type),
        "sessions": results,
        "database": str(path),
    }
    return report


def run(
    *, participants_n: int, sessions: int, condition: Condition, seed: int, out: Path
) -> dict[str, Any]:
    """Run the simulation into a fresh `out` folder: `insitu.db` and `summary.json`."""
    out.mkdir(parents=True, exist_ok=True)
    for leftover in out.glob("insitu.db*"):
        leftover.unlink()
    report = asyncio.run(
        simulate(
            participants_n=participants_n,
            sessions=sessions,
            condition=condition,
            seed=seed,
            out=out,
        )
    )
    (out / "summary.json").write_text(json.dumps(report, indent=2))
    return report
