"""Starting live sessions and building the engine they share."""

from __future__ import annotations

from collections.abc import Callable

from sqlalchemy import func, select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker
from sqlalchemy.orm import selectinload

from app.behaviour.dialogues import Dialogues
from app.behaviour.manager import BehaviourManager
from app.db import writing
from app.kit.clock import Clock
from app.kit.errors import DomainError
from app.learning import service as learning
from app.learning.models import TrainingInstance
from app.learning.registry import DEFAULT as DEFAULT_CLASSIFIER
from app.participants.models import Participant
from app.programme.models import ProgrammeRun
from app.programme.plan import PlannedRun, Segment
from app.realtime.hub import Hub
from app.robot.base import Robot
from app.scenarios.c25k import control, desk, handover
from app.scenarios.c25k.actions import C25K_ACTIONS
from app.scenarios.c25k.runner import SessionRunner
from app.scenarios.c25k.state import C25K_SCHEMA
from app.sessions import leases, relearn, service
from app.sessions.engine import Engine, EngineSettings
from app.sessions.kinds import Condition, Status
from app.sessions.models import Session, SessionEvent
from app.studies import service as studies


class SessionError(DomainError):
    """A refusal with its code (app/kit/errors.py)."""


async def build_engine(
    sessionmaker: async_sessionmaker[AsyncSession],
    *,
    hub: Hub,
    clock: Clock,
    robot_for: Callable[[int], Robot],
    settings: EngineSettings | None = None,
    classifier: str = DEFAULT_CLASSIFIER,
    disabled_features: frozenset[str] = frozenset(),
    include_cooldown: bool = True,
) -> Engine:
    """The engine, with the learner rebuilt from every stored training instance."""
    schema = C25K_SCHEMA.without(disabled_features)
    async with sessionmaker() as db:
        seen = await db.scalar(select(func.max(TrainingInstance.id)))  # before: none missed
        learner = await learning.rebuild(
            db, space=C25K_ACTIONS, schema=schema, classifier=classifier
        )
        runs = await db.scalars(select(ProgrammeRun).options(selectinload(ProgrammeRun.segments)))
        programme = {
            r.id: PlannedRun(
                r.week,
                r.run,
                r.position,
                tuple(
                    Segment(s.kind, s.seconds)
                    for s in r.segments
                    if include_cooldown or s.kind != "cooldown"
                ),
            )
            for r in runs
        }
        total = sum(s.seconds for run in programme.values() for s in run.segments)
    bind = sessionmaker.kw["bind"]
    return Engine(
        classifier=classifier,
        database=bind,
        sessionmaker=sessionmaker,
        hub=hub,
        clock=clock,
        learner=learner,
        behaviour=BehaviourManager(C25K_ACTIONS, Dialogues()),
        robot_for=robot_for,
        settings=settings or EngineSettings(),
        include_cooldown=include_cooldown,
        programme_duration_s=float(total),
        programme=programme,
        instances_seen=seen or 0,
    )


async def _programme(db: AsyncSession, engine: Engine, *, run_id: int) -> PlannedRun:
    """A programme run with the segments a session of it goes through (cool-down as set):
    the engine's, read at start-up, or the database's for a run it does not hold."""
    held = engine.programme.get(run_id)
    if held is not None:
        return held
    programme_run = await db.scalar(
        select(ProgrammeRun)
        .options(selectinload(ProgrammeRun.segments))
        .where(ProgrammeRun.id == run_id)
    )
    assert programme_run is not None
    segments = tuple(
        Segment(s.kind, s.seconds)
        for s in programme_run.segments
        if engine.include_cooldown or s.kind != "cooldown"
    )
    return PlannedRun(programme_run.week, programme_run.run, programme_run.position, segments)


async def _chosen(
    db: AsyncSession, engine: Engine, *, runs_completed: int, week: int | None, run: int | None
) -> tuple[int, PlannedRun]:
    """The run a session starts on, by id: the one chosen, else the one after those completed
    (`service.next_run`'s rule), from the engine's programme where it holds it."""
    by_hand = week is not None and run is not None
    position = min(runs_completed + 1, service.LAST_POSITION)
    for run_id, planned in engine.programme.items():
        if (planned.week, planned.run) == (week, run) if by_hand else planned.position == position:
            return run_id, planned
    if not by_hand:
        chosen = await service.next_run(db, runs_completed=runs_completed)
    else:
        found = await db.scalar(
            select(ProgrammeRun).where(ProgrammeRun.week == week, ProgrammeRun.run == run)
        )
        if found is None:
            raise SessionError("unknown_run", f"no run {run} in week {week}")
        chosen = found
    return chosen.id, await _programme(db, engine, run_id=chosen.id)


async def start(
    engine: Engine,
    *,
    participant_id: int,
    condition: Condition | None = None,
    week: int | None = None,
    run: int | None = None,
    elsewhere: frozenset[int] = frozenset(),
) -> SessionRunner:
    """Start a session on the participant's next run (or the one chosen) and its loop.

    Without a condition, a participant enrolled in a study gets the one their schedule gives
    their next session (the kiosk starts the right robot); anyone else, supervised.
    """
    if engine.draining:
        raise SessionError("draining", "this server is shutting down: start the session again")
    # `elsewhere`: participants in another scenario's live session (the tutor, the companion).
    if participant_id in elsewhere or any(
        r.participant_id == participant_id for r in engine.live.values()
    ):
        raise SessionError("already_running", f"participant {participant_id} is in a session now")
    # What the session needs is read first, holding no write lock (on SQLite the group writer
    # waits for every write transaction: issue 24); then a short one writes the session.
    async with engine.sessionmaker() as db:
        participant = await db.get(Participant, participant_id)
        if participant is None:
            raise SessionError("unknown_participant", f"no participant {participant_id}")
        enrolment = await studies.current(db, participant_id=participant.id)
        if condition is None:
            condition = Condition.SUPERVISED
            if enrolment is not None:
                index = participant.runs_completed
                if index >= len(enrolment.schedule):
                    raise SessionError(
                        "schedule_complete", f"participant {participant_id}'s schedule is done"
                    )
                condition = Condition(enrolment.schedule[index])
        run_id, planned = await _chosen(
            db, engine, runs_completed=participant.runs_completed, week=week, run=run
        )
        heard = await service.last_utterances(db, participant_id=participant.id)
        week, run = planned.week, planned.run
    async with writing(engine.sessionmaker) as db:
        try:
            session = await service.create(
                db,
                participant_id=participant.id,
                programme_run_id=run_id,
                condition=condition,
            )
        except IntegrityError as error:  # another socket or process started one first
            raise SessionError(
                "already_running", f"participant {participant_id} is in a session now"
            ) from error
        session.study_id = None if enrolment is None else enrolment.study_id
        session.status = Status.RUNNING.value
        session.started_at = engine.clock.wall()
        lease = None
        if engine.owner is not None:
            lease = await leases.claim(
                db, session_id=session.id, owner=engine.owner, at=engine.clock.wall()
            )
    runner = SessionRunner(
        engine,
        session=session,
        participant=participant,
        week=week,
        run=run,
        segments=list(planned.segments),
        heard=heard,
    )
    runner.log.lease = lease
    engine.live[session.id] = runner
    runner.launch()
    return runner


async def stop_all(engine: Engine, *, reason: str) -> None:
    """Close every live session with a recorded reason (the server is going down)."""
    for runner in desk.runners(engine):
        await control.stop(runner, reason)
        if runner.task is not None:
            runner.task.cancel()


async def resume(
    engine: Engine, *, session_id: int, lease: leases.Lease, rebuilt: bool = False
) -> SessionRunner:
    """Carry on a session whose process died (its lease lapsed and this process took it).

    The learner is rebuilt from every stored instance (the dead process's included); the log
    carries on after its last `seq`, read after the take committed (every later write of the
    old owner is refused by `lease`'s epoch: app/sessions/leases.py); the programme picks up
    where the elapsed time says, with the cues already past left behind; the first event is
    `session_resumed`. `rebuilt`: the caller rebuilt the learner after this take committed
    (the keeper does it once for a round's takes).
    """
    async with engine.sessionmaker() as db:
        session = await db.get(Session, session_id)
        assert session is not None and session.started_at is not None
        participant = await db.get(Participant, session.participant_id)
        assert participant is not None and session.programme_run_id is not None
        planned = await _programme(db, engine, run_id=session.programme_run_id)
        newest = (
            await db.execute(
                select(SessionEvent.seq, SessionEvent.type, SessionEvent.payload)
                .where(SessionEvent.session_id == session_id)
                .order_by(SessionEvent.seq.desc())
                .limit(1)
            )
        ).first()
        heard = await service.last_utterances(db, participant_id=participant.id)
    if not rebuilt:
        await relearn.rebuild_learner(engine)
    runner = SessionRunner(
        engine,
        session=session,
        participant=participant,
        week=planned.week,
        run=planned.run,
        segments=list(planned.segments),
        heard=heard,
    )
    elapsed = max((engine.clock.wall() - session.started_at).total_seconds(), 0.0)
    last = None if newest is None else newest.seq
    runner.log.seq = last or 0
    runner.log.lease = lease
    # A process that died: cues (and countdowns) already past stay past. One that handed the
    # session over said how far it had got; cues that came due since then are late, not lost.
    handed = newest.payload if newest is not None and newest.type == handover.HANDED_OVER else None
    resumed_at = elapsed if handed is None else handed["elapsed_s"]
    runner.coach.resume_at(engine.clock.now(), elapsed_s=elapsed, cues_from_s=resumed_at)
    if handed is not None:
        handover.restore(runner.coach, handed)
    runner.resumed = {
        "owner": engine.owner,
        "elapsed_s": round(elapsed, 1),
        "after_seq": last,
        "handed_over": handed is not None,
    }
    engine.live[session.id] = runner
    runner.launch()
    return runner
