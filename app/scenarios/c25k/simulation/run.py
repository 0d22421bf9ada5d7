"""`insitu simulate`: the paper's protocol headless, on the simulated clock, into DIR/insitu.db.

Simulated people (`app.scenarios.c25k.simulation.people`) run their programme runs: first `sessions`
supervised sessions each, with a simulated expert (`seeds/experts/<name>.json`) at the tablet
answering the learner and initiating its own choices, then `autonomous` sessions each with the
learner alone (ML-A). The summary says how close the learner came to the expert: acceptance per
supervised session, action rates, the divergence of the action distributions, whether two
differently treated people got different actions, and timing.
"""

from __future__ import annotations

import asyncio
import json
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from datetime import datetime
from pathlib import Path
from typing import Any, cast

from sqlalchemy import select

from app import migrate
from app.db import create_engine, create_sessionmaker, transaction
from app.kit.clock import SimulatedClock
from app.learning.registry import DEFAULT as DEFAULT_CLASSIFIER
from app.moderation.moderator import ModerationError, Origin
from app.participants import service as participants
from app.participants.schemas import ParticipantCreate
from app.realtime.hub import Hub
from app.robot.mock import MockRobot
from app.scenarios.c25k import control, live
from app.scenarios.c25k.runner import SessionRunner
from app.scenarios.c25k.simulation import expert as experts
from app.scenarios.c25k.simulation.expert import ScriptedInstructor
from app.scenarios.c25k.simulation.metrics import WINDOW_S, Mark, summarise
from app.scenarios.c25k.simulation.oracle import NAME as ORACLE
from app.scenarios.c25k.simulation.oracle import ExpertOracle
from app.scenarios.c25k.simulation.people import SimulatedPerson, make_person
from app.scenarios.c25k.simulation.population import Instructor
from app.scenarios.c25k.state import SINCE_SCALE_S
from app.seeding import seed_empty
from app.sessions.engine import EngineSettings
from app.sessions.kinds import Condition
from app.sessions.models import SessionEvent

TICK_S = 0.5
# Nobody watches a headless run: state-only ticks may share a commit for up to a minute.
FLUSH_EVERY = 120
PRE_DELAY_S = 4.0  # the participant reads the question and taps an answer


async def _people(db: Any, *, count: int, seed: int) -> dict[int, SimulatedPerson]:
    persons: dict[int, SimulatedPerson] = {}
    for n in range(count):
        person = make_person(n, seed=seed)
        record = ParticipantCreate(
            code=f"S{n + 1:03d}",
            display_name=f"Runner {n + 1}",
            icon="hare",
            resting_heart_rate=person.resting_heart_rate,
            **person.traits,
        )
        created = await participants.create(db, data=record)
        persons[created.id] = person
    return persons


class Driver:
    """Moves simulated time on, acting as the expert and the participant between ticks."""

    def __init__(
        self, runner: SessionRunner, clock: SimulatedClock, person: SimulatedPerson
    ) -> None:
        self.runner, self.clock, self.person = runner, clock, person
        self.would_act: list[Mark] = []
        self.decided: set[str] = set()  # one decision per suggestion: silence stays silence
        self.pre_due: float | None = None

    async def run(self, expert: ScriptedInstructor) -> None:
        runner, clock = self.runner, self.clock
        while not runner.done.is_set():
            await clock.advance(TICK_S)
            if runner.done.is_set():
                break
            loop = runner.task
            if loop is not None and loop.done():
                # The session's loop raised (a plug-in learner, say): raise it here, with its
                # traceback, instead of moving a clock nobody ticks on for ever.
                loop.result()
                raise RuntimeError(f"session {runner.id}: its loop ended before the session")
            if self.person.asked_at is not None or self.pre_due is not None:
                await self._participant()  # (most ticks nobody was asked anything)
            if runner.mode == "supervised":
                await self._expert(expert)
            else:
                wanted = expert.wanted(self._unprompted(), slack_s=WINDOW_S)
                if wanted is not None:
                    self.would_act.append((clock.wall(), "/".join(wanted)))

    def _unprompted(self) -> tuple[float | None, ...]:
        """The state as the expert would read it had the learner's last action not been made
        yet, for `WINDOW_S` after it: a learner acting 2 s before the instructor's window opens
        restarts the gap, and the moment it met would vanish from the metrics (the instructor
        at the tablet, answering a reaction time later, would have accepted it)."""
        coach = self.runner.coach
        state, at = coach.state, coach.last_action_at
        if not state or at is None or coach.last_origin is not Origin.LEARNER:
            return state
        now = self.clock.now()
        if now - at >= WINDOW_S:
            return state
        before = coach.action_before_at
        since = coach.elapsed(now) if before is None else now - before
        held = list(state)
        held[experts.SINCE_LAST] = min(max(since / SINCE_SCALE_S, 0.0), 1.0)
        return tuple(held)

    async def _participant(self) -> None:
        now = self.clock.now()
        if self.person.asked_at is not None and self.pre_due is None:
            self.pre_due = self.person.asked_at + PRE_DELAY_S
        if self.pre_due is not None and now >= self.pre_due:
            self.pre_due, self.person.asked_at = None, None
            await control.answer_pre(self.runner, self.person.pre_answer())

    async def _expert(self, expert: ScriptedInstructor) -> None:
        runner = self.runner
        pending = runner.coach.moderator.pending
        now = self.clock.now()
        try:
            if pending is not None and now - pending.created_at >= expert.reaction_s:
                if pending.id in self.decided:
                    return
                self.decided.add(pending.id)
                c = pending.candidate
                reply = expert.answer(
                    action_type=c.action_type,
                    style=c.style,
                    task=c.origin is Origin.PROGRAMME,
                    state=runner.coach.state,
                )
                if reply is not None:
                    await control.answer(runner, pending.id, reply)
            elif pending is None and now >= runner.coach.speaking_until:
                wanted = expert.initiate(runner.coach.state, every_s=TICK_S)
                if wanted is not None:
                    await control.initiate(runner, *wanted)
        except ModerationError:
            pass  # the item resolved between looking and answering (a timeout): carry on


PROTOCOLS = ("default", "paper")


def plan(
    protocol: str, index: int, *, sessions: int, autonomous: int, condition: Condition
) -> list[Condition]:
    """One participant's sessions in order. `default`: `sessions` of `condition`, then
    `autonomous` alone. `paper` (Table IV of paper 000): phase 1 alternates the heuristic and
    supervised robots for eight sessions, the order counterbalanced (participant `index` even
    starts with the heuristic); phase 2 supervised until `sessions` supervised in all (at least
    the four of phase 1); phase 3 two autonomous, the heuristic again, then the rest alone."""
    if protocol == "default":
        return [condition] * sessions + [Condition.AUTONOMOUS] * autonomous
    if protocol != "paper":
        raise ValueError(f"no protocol {protocol!r}; known: {', '.join(PROTOCOLS)}")
    h, s = Condition.HEURISTIC, Condition.SUPERVISED
    phase1 = [h, s] * 4 if index % 2 == 0 else [s, h] * 4
    phase2 = [s] * max(sessions - 4, 0)
    alone = [Condition.AUTONOMOUS] * autonomous
    return phase1 + phase2 + alone[:2] + [h] + alone[2:]


def _progress(done: int, total: int, started: float) -> None:
    elapsed = time.perf_counter() - started
    left = elapsed / done * (total - done) if done else 0.0
    print(
        f"\r  session {done}/{total}, {elapsed:.0f} s, about {left:.0f} s left ",
        end="" if done < total else "\n",
        file=sys.stderr,
        flush=True,
    )


async def simulate(
    *,
    participants_n: int,
    sessions: int,
    condition: Condition,
    seed: int,
    out: Path,
    autonomous: int = 0,
    expert_name: str = "coach",
    classifier: str = DEFAULT_CLASSIFIER,
    min_interval_s: float | None = None,
    without: frozenset[str] = frozenset(),
    progress: Callable[[int, int, float], None] | None = None,
    instructor: Instructor | None = None,
    protocol: str = "default",
) -> dict[str, Any]:
    policy = experts.load(expert_name) if instructor is None else instructor.policy
    path = out / "insitu.db"
    url = f"sqlite+aiosqlite:///{path}"
    await asyncio.to_thread(migrate.upgrade, url)
    database = create_engine(url, durable=False)  # rebuilt by every run: no fsync per commit
    sessionmaker = create_sessionmaker(database)
    async with transaction(sessionmaker) as db:
        await seed_empty(db, demo=False)
        persons = await _people(db, count=participants_n, seed=seed)
    clock = SimulatedClock()
    robots: dict[int, MockRobot] = {}
    settings = EngineSettings(seed=seed, flush_every=FLUSH_EVERY)
    if min_interval_s is not None:
        settings = replace(settings, min_interval_s=min_interval_s)
    oracle = classifier == ORACLE
    engine = await live.build_engine(
        sessionmaker,
        hub=Hub(),
        clock=clock,
        robot_for=lambda sid: robots.setdefault(sid, MockRobot()),
        settings=settings,
        classifier="knn" if oracle else classifier,
        disabled_features=without,
    )
    if oracle:  # the expert in the learner's seat: the ceiling of every figure
        active = engine.learner.schema.active
        engine.learner.action_type = ExpertOracle(policy, active, part=0)
        engine.learner.style = ExpertOracle(policy, active, part=1)
    engine.sensors_for = lambda pid: persons[pid]
    started = time.perf_counter()
    results: list[dict[str, Any]] = []
    would_act: dict[int, list[Mark]] = {}
    plans = {
        pid: plan(protocol, index, sessions=sessions, autonomous=autonomous, condition=condition)
        for index, pid in enumerate(persons)
    }
    total = sum(len(p) for p in plans.values())
    supervised_round: dict[int, int] = {}  # session id -> its participant's supervised count
    taught: dict[int, int] = dict.fromkeys(persons, 0)
    for round_ in range(max(len(p) for p in plans.values())):
        for pid, person in persons.items():
            if round_ >= len(plans[pid]):
                continue
            mode = plans[pid][round_]
            person.start_session(seed=round_)
            runner = await live.start(engine, participant_id=pid, condition=mode)
            seed_of = seed * 7919 + round_ * 101 + pid
            if instructor is None:
                expert = ScriptedInstructor(policy, seed=seed_of)
            else:  # a drawn instructor: this week's rules and gap, its initiatives off them
                week_policy = instructor.for_week(runner.coach.week)
                expert = ScriptedInstructor(
                    week_policy,
                    seed=seed_of,
                    off_rule_per_min=instructor.off_rule_per_min,
                    off_rule=instructor.off_rule,
                )
                if oracle:
                    for part in (engine.learner.action_type, engine.learner.style):
                        cast(ExpertOracle, part).policy = week_policy
            if mode is Condition.SUPERVISED:
                taught[pid] += 1
                supervised_round[runner.id] = taught[pid]
            driver = Driver(runner, clock, person)
            await driver.run(expert)
            if runner.task is not None:
                await runner.task
            summary = runner.final_summary or runner.coach.summary(clock.now())
            person.end_session(completed=summary.get("status", "completed") != "aborted")
            would_act[runner.id] = driver.would_act
            results.append(
                {
                    "session_id": runner.id,
                    "participant_id": pid,
                    "round": round_ + 1,
                    "week": runner.coach.week,
                    "run": runner.coach.run,
                    "condition": mode.value,
                    "mode": "supervised" if mode is Condition.SUPERVISED else "autonomous",
                    "robot_commands": len(robots[runner.id].commands),
                    **summary,
                }
            )
            if progress is not None:
                progress(len(results), total, started)
    events: dict[int, list[tuple[datetime, str, dict[str, Any]]]] = {}
    async with sessionmaker() as db:
        rows = await db.execute(
            select(
                SessionEvent.session_id, SessionEvent.at, SessionEvent.type, SessionEvent.payload
            )
            .where(SessionEvent.type.in_(("decision", "action_executed")))
            .order_by(SessionEvent.session_id, SessionEvent.seq)
        )
        for sid, at, kind, payload in rows:
            events.setdefault(sid, []).append((at, kind, payload))
    await database.dispose()
    ids = list(persons)
    pair = (ids[0], ids[1]) if len(ids) >= 2 else None  # traits alternate: these two differ
    metrics = summarise(
        [
            {
                "session_id": r["session_id"],
                "participant_id": r["participant_id"],
                "round": supervised_round.get(r["session_id"], r["round"]),
                "mode": "supervised"
                if r["condition"] == Condition.SUPERVISED.value
                else "autonomous",
                "elapsed_s": r.get("elapsed_s", 0.0),
            }
            for r in results
            if r["condition"] in (Condition.SUPERVISED.value, Condition.AUTONOMOUS.value)
        ],
        events,
        would_act,
        pair=pair,
        seed=seed,
    )
    return {
        "seed": seed,
        "expert": policy.name,
        **({} if protocol == "default" else {"protocol": protocol}),
        "learner": classifier,
        "condition": condition.value,
        "participants": participants_n,
        "sessions_per_participant": sessions,
        "autonomous_per_participant": autonomous,
        "min_interval_s": settings.min_interval_s,
        "features_removed": sorted(without),
        **metrics,
        "simulated_s": round(clock.now(), 1),
        "wall_s": round(time.perf_counter() - started, 2),
        "threshold": {
            "style": engine.learner.style.threshold,
            "action_type": engine.learner.action_type.threshold,
        },
        "training_instances": len(engine.learner.style) + len(engine.learner.action_type),
        "people": {
            str(pid): {"traits": p.traits, "fitness": p.fitness} for pid, p in persons.items()
        },
        "sessions": results,
        "database": str(path),
    }


def run(
    *,
    participants_n: int,
    sessions: int,
    condition: Condition,
    seed: int,
    out: Path,
    autonomous: int = 0,
    expert_name: str = "coach",
    classifier: str = DEFAULT_CLASSIFIER,
    min_interval_s: float | None = None,
    without: frozenset[str] = frozenset(),
    plots: bool = False,
    quiet: bool = False,
    instructor: Instructor | None = None,
    protocol: str = "default",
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
            autonomous=autonomous,
            expert_name=expert_name,
            classifier=classifier,
            min_interval_s=min_interval_s,
            without=without,
            progress=None if quiet else _progress,
            instructor=instructor,
            protocol=protocol,
        )
    )
    (out / "summary.json").write_text(json.dumps(report, indent=2))
    if plots:
        from app.scenarios.c25k.simulation.plots import render

        report["plots"] = [str(p) for p in render(report, out)]
    return report
