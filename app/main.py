"""The FastAPI application."""

from __future__ import annotations

import asyncio
import logging
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from typing import Any

from fastapi import FastAPI
from fastapi.exceptions import RequestValidationError
from fastapi.staticfiles import StaticFiles

from app import __version__
from app.auth import commands as auth_commands
from app.auth import principals
from app.auth.endpoints import router as auth_router
from app.auth.pairing import router as pairing_router
from app.db import create_engine, create_sessionmaker
from app.deps import CLOCK, DATABASE, SESSIONMAKER, SETTINGS
from app.errors import domain_error, validation_error
from app.kit import workers
from app.kit.clock import Clock, RealClock
from app.kit.collector import Collector
from app.kit.errors import DomainError
from app.kit.state import AppState
from app.kit.tasks import never_silent
from app.participants import commands as participants_commands
from app.participants.commands import BUSY
from app.participants.endpoints import router as participants_router
from app.programme.endpoints import router as programme_router
from app.realtime.endpoints import registry
from app.realtime.endpoints import router as realtime_router
from app.realtime.hub import Hub
from app.realtime.keys import HUB
from app.realtime.protocol import Registry
from app.realtime.redis_hub import RedisHub
from app.realtime.schema import router as protocol_router
from app.research.analyses import router as research_router
from app.research.endpoints import router as export_router
from app.research.offloop import EXPORT_LOOP
from app.robot import commands as robot_commands
from app.robot.base import Robot
from app.robot.factory import robot_factory
from app.scenarios.c25k import commands as c25k_commands
from app.scenarios.c25k import desk as c25k_desk
from app.scenarios.c25k import handover
from app.scenarios.c25k import keeper as keeper_loop
from app.scenarios.c25k.coach import COACH, CoachDesk
from app.scenarios.c25k.endpoints import router as actions_router
from app.scenarios.c25k.live import build_engine
from app.scenarios.companion import commands as companion_commands
from app.scenarios.companion.endpoints import router as companion_router
from app.scenarios.companion.live import COMPANIONS, CompanionDesk
from app.scenarios.nonogram import commands as nonogram_commands
from app.scenarios.nonogram.live import TUTORS, TutorDesk
from app.sensors import commands as sensors_commands
from app.sensors.endpoints import router as readings_router
from app.sensors.sinks import READING_SINKS
from app.sessions import commands as sessions_commands
from app.sessions import relearn
from app.sessions import service as session_service
from app.sessions.desk import Desks
from app.sessions.engine import EngineSettings
from app.sessions.keys import DESKS, ENGINE
from app.sessions.watchdog import Watchdog
from app.settings import Settings, get_settings
from app.studies.endpoints import router as studies_router
from app.web import security
from app.web.docs import router as docs_router
from app.web.health import COLLECTOR, LISTENERS, WATCHDOG
from app.web.health import router as health_router
from app.web.pages import FRONTEND
from app.web.pages import router as pages_router

log = logging.getLogger("insitu")
SHUTDOWN_STEP_S = 10.0


def engine_settings(settings: Settings, *, seed: int = 0) -> EngineSettings:
    s = settings.session
    return EngineSettings(
        min_interval_s=s.min_interval_s,
        timeout_s=s.timeout_s,
        lead_s=s.lead_s,
        learn_when_autonomous=s.learn_when_autonomous,
        check_in_rest_s=s.check_in_rest_s,
        timeout_backoff=s.timeout_backoff,
        unseen_never_runs=s.unseen_never_runs,
        robot_timeout_s=settings.robot.timeout_s,
        simulated_sensors=s.simulated_sensors,
        seed=seed,
    )


def register_commands(registry: Registry) -> None:
    """Each part adds its own websocket commands (and a scenario its kiosk's events)."""
    for part in (
        auth_commands,
        participants_commands,
        sensors_commands,
        robot_commands,
        sessions_commands,
        c25k_commands,
        nonogram_commands,
        companion_commands,
    ):
        part.register(registry)


def create_app(
    settings: Settings | None = None,
    *,
    clock: Clock | None = None,
    robot_for: Callable[[int], Robot] | None = None,
    freeze_startup: bool = False,
) -> FastAPI:
    """The app; its session engine starts with the app's lifespan and stops every live session.

    `freeze_startup` (the served process, and the tests and benches that stand for it): once
    started, everything made so far is moved out of the garbage collector's sight, so a full
    collection scans only what the sessions made since (issue 24: full collections over ~190k
    startup objects took 30-300 ms, holding every session's tick), full collections come less
    often, and every pause is timed for `/metrics` (`app/kit/collector.py`, issue 35); all given
    back at shutdown."""
    settings = settings or get_settings()
    register_commands(registry)
    database = create_engine(settings.database_url)
    hub: Hub = (
        Hub()
        if settings.redis_url is None
        else RedisHub(settings.redis_url, prefix=settings.redis_prefix)
    )

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        workers.prefer_the_loop()  # the live loop gets the GIL back within 1 ms (app/kit/workers)
        if isinstance(hub, RedisHub):
            await hub.start()

            async def execute(
                command: dict[str, Any], *, role: str | None, staff_id: int | None
            ) -> dict[str, Any]:
                return await registry.run_for(app, command, role=role, staff_id=staff_id)

            hub.executor = execute
        engine = await build_engine(
            state[SESSIONMAKER],
            hub=hub,
            clock=clock or RealClock(),
            robot_for=robot_for or robot_factory(settings.robot, hub),
            settings=engine_settings(settings),
            classifier=settings.session.classifier,
            disabled_features=frozenset(settings.session.disabled_features),
            include_cooldown=settings.programme.include_cooldown,
        )
        state[ENGINE], state[CLOCK] = engine, engine.clock
        state[READING_SINKS] = lambda session_id: c25k_desk.runner(engine, session_id)
        # One process owns every session it finds running after a crash. With several (Redis),
        # another process may be running them: leases decide, and a lapsed one is taken over.
        if settings.redis_url is None:
            async with state[SESSIONMAKER]() as db, db.begin():
                at = engine.clock.wall()
                closed = await session_service.close_interrupted(db, at=at)
            if closed:
                log.warning("closed %d sessions a crash left running: %s", len(closed), closed)
        keeper: asyncio.Task[None] | None = None
        follower: asyncio.Task[None] | None = None  # the others' training instances
        stopping = asyncio.Event()
        if isinstance(hub, RedisHub):  # several processes: one owner per session, by lease
            engine.owner = hub.process_id
            keeper = asyncio.create_task(keeper_loop.keep(engine, stopping), name="leases")
            follower = asyncio.create_task(relearn.follow(engine, stopping), name="relearn")
        # Open sockets lose their authority when a token expires or an account or device changes.
        watcher = asyncio.create_task(principals.watch(app, stopping), name="principals")
        # Every scenario's desk, in one place: one live session per participant across them.
        desks = state[DESKS] = Desks()
        state[BUSY] = desks.busy
        state[COACH] = CoachDesk(engine, desks)
        if isinstance(hub, RedisHub):  # commands relayed for a session live here are claimed
            hub.runs = desks.runs
        tutors = state[TUTORS] = TutorDesk(engine, settings=settings.nonogram, desks=desks)
        companions = CompanionDesk(engine, settings=settings.companion, desks=desks)
        state[COMPANIONS] = companions
        watchdog = Watchdog(
            engine,
            lambda: [
                *c25k_desk.runners(engine),
                *tutors.live.values(),
                *companions.live.values(),
            ],
        )
        state[WATCHDOG] = watchdog
        watching = asyncio.create_task(watchdog.run(stopping), name="watchdog")
        for task in (keeper, follower, watching, watcher):
            if task is not None:
                task.add_done_callback(never_silent)
        collector = state[COLLECTOR] = Collector()  # timing nothing unless started
        if freeze_startup:
            collector.start()
        try:
            yield
        finally:
            stopping.set()
            watching.cancel()
            try:  # it ends after the round it is in
                await asyncio.wait_for(watcher, SHUTDOWN_STEP_S)
            except TimeoutError:
                log.warning("the socket authority watch did not stop in time")
            for background in (keeper, follower):
                if background is None:
                    continue
                try:  # let it finish the round it is in, then end
                    await asyncio.wait_for(background, SHUTDOWN_STEP_S)
                except (TimeoutError, asyncio.CancelledError):
                    log.warning("%s did not stop in time", background.get_name())
            if keeper is not None:  # another process carries this one's sessions on
                try:
                    await asyncio.wait_for(handover.hand_over(engine), SHUTDOWN_STEP_S)
                except TimeoutError:
                    log.warning("handing the sessions over did not finish in time")
            for _, desk in reversed(list(desks)):  # the companion's, the tutor's, the coach's
                step = desk.stop_all(reason="the server shut down")
                try:  # a stuck step must not keep the process from exiting
                    await asyncio.wait_for(step, SHUTDOWN_STEP_S)
                except TimeoutError:
                    log.warning("a shutdown step did not finish in %s s", SHUTDOWN_STEP_S)
            exports = state.get(EXPORT_LOOP)  # made by the first export
            if exports is not None:
                await exports.close()
            await database.dispose()
            if isinstance(hub, RedisHub):
                await hub.stop()
            if freeze_startup:  # thresholds back, and what was frozen may be collected again
                collector.stop()

    app = FastAPI(
        title="insitu", version=__version__, lifespan=lifespan, docs_url=None, redoc_url=None
    )  # /docs and /redoc are served from vendored assets (app/web/docs.py)
    app.add_exception_handler(RequestValidationError, validation_error)
    app.add_exception_handler(DomainError, domain_error)
    security.install(app, settings)  # hosts, headers, body limits, odd text (app/web/)
    state = AppState(app)  # every shared object, set here or when the lifespan starts
    state[SETTINGS] = settings
    state[DATABASE] = database
    state[HUB] = hub
    state[LISTENERS] = hub
    state[SESSIONMAKER] = create_sessionmaker(database)

    app.include_router(health_router)
    app.include_router(auth_router)
    app.include_router(programme_router)
    app.include_router(participants_router)
    app.include_router(readings_router)
    app.include_router(pairing_router)
    app.include_router(realtime_router)
    app.include_router(protocol_router)
    app.include_router(actions_router)
    app.include_router(export_router)
    app.include_router(research_router)
    app.include_router(studies_router)
    app.include_router(companion_router)
    app.include_router(pages_router)
    app.include_router(docs_router)
    app.mount("/static", StaticFiles(directory=FRONTEND), name="static")
    return app
