"""Health for operators (issue 18): alive, ready, and Prometheus metrics.

`/healthz`: the process answers and its database does (liveness). `/readyz`: ready for traffic:
the database answers and is at the newest migration, Redis answers when it carries the events,
and no live session's loop is stalled (503 otherwise, with which check failed). `/metrics`:
Prometheus text, only with `APP_METRICS_TOKEN` set and given as a bearer token (404 without it:
the figures say how busy a clinic is).
"""

from __future__ import annotations

import hmac
from collections.abc import Callable, Iterable
from functools import lru_cache
from typing import Any, Protocol

from alembic.script import ScriptDirectory
from fastapi import APIRouter, Header, HTTPException, Response
from fastapi.responses import PlainTextResponse
from sqlalchemy import text

from app import __version__
from app.db import group_commit
from app.deps import CLOCK, DATABASE, SETTINGS, DatabaseDep, DbDep, StateDep
from app.kit.collector import Collector
from app.kit.state import Key
from app.migrate import alembic_config

router = APIRouter(tags=["health"])


class Ticking(Protocol):
    last_tick_at: float  # on the engine's clock


class Takeovers(Protocol):
    takeovers: int  # sessions this process took over from a dead one


class Watch(Protocol):
    """What health reads of the watchdog (`app/sessions/watchdog.py`, floors up from here)."""

    restarted: int
    ended: int

    @property
    def engine(self) -> Takeovers: ...

    @property
    def runners(self) -> Callable[[], Iterable[Ticking]]: ...

    def stalled(self) -> list[int]: ...


class Listeners(Protocol):
    """What health reads of the hub (a RedisHub's `ping` too, when there is one)."""

    def subscribers(self) -> int: ...


WATCHDOG: Key[Watch] = Key("watchdog")  # set once the engine has started
COLLECTOR: Key[Collector] = Key("collector")  # the served process's (`freeze_startup`)
LISTENERS: Key[Listeners] = Key("listeners")  # the hub


@lru_cache
def newest_migration(url: str) -> str | None:
    return ScriptDirectory.from_config(alembic_config(url)).get_current_head()


@router.get("/healthz")
async def healthz(db: DbDep, database: DatabaseDep) -> dict[str, str]:
    await db.execute(text("SELECT 1"))
    return {"status": "ok", "database": database.dialect.name, "version": __version__}


@router.get("/readyz", responses={503: {"description": "not ready: the failed checks"}})
async def readyz(state: StateDep, db: DbDep, response: Response) -> dict[str, Any]:
    """Ready to serve: database at the newest migration, Redis, no stalled session."""
    failed: list[str] = []
    at = await db.scalar(text("SELECT version_num FROM alembic_version"))
    if at != newest_migration(state[SETTINGS].database_url):
        failed.append("migrations")
    ping = getattr(state[LISTENERS], "ping", None)
    if ping is not None and not await ping():
        failed.append("redis")
    watchdog = state.get(WATCHDOG)
    stalled = [] if watchdog is None else watchdog.stalled()
    if watchdog is None:
        failed.append("starting")
    if stalled:
        failed.append("stalled_sessions")
    if failed:
        response.status_code = 503
    return {
        "status": "ok" if not failed else "not_ready",
        "failed": failed,
        "migration": at,
        "stalled_sessions": stalled,
        "writer_queue_age_s": round(group_commit(state[DATABASE]).age_s(), 3),
        "loops_restarted": 0 if watchdog is None else watchdog.restarted,
        "sessions_ended_by_watchdog": 0 if watchdog is None else watchdog.ended,
    }


@router.get("/metrics", response_class=PlainTextResponse, include_in_schema=False)
async def metrics(state: StateDep, authorization: str | None = Header(default=None)) -> str:
    token = state[SETTINGS].metrics_token
    given = (authorization or "").removeprefix("Bearer ")
    if not token or not hmac.compare_digest(given.encode(), token.encode()):
        raise HTTPException(404)
    watchdog = state[WATCHDOG]
    now = state[CLOCK].now()
    runners = list(watchdog.runners())  # every scenario's live loops
    lag = max((now - r.last_tick_at for r in runners), default=0.0)
    writer = group_commit(state[DATABASE])
    lines = [
        ("insitu_live_sessions", "gauge", "live sessions in this process", len(runners)),
        ("insitu_tick_lag_seconds", "gauge", "longest time since a live loop ticked", lag),
        (
            "insitu_websocket_clients",
            "gauge",
            "websocket clients subscribed to anything",
            state[LISTENERS].subscribers(),
        ),
        ("insitu_writer_queue_age_seconds", "gauge", "oldest unanswered write", writer.age_s()),
        ("insitu_events_written_total", "counter", "batches committed", writer.pieces),
        ("insitu_commits_total", "counter", "group transactions committed", writer.groups),
        (
            "insitu_loops_restarted_total",
            "counter",
            "loops the watchdog restarted",
            watchdog.restarted,
        ),
        (
            "insitu_lease_takeovers_total",
            "counter",
            "sessions taken over from a dead process",
            watchdog.engine.takeovers,
        ),
    ]
    collector = state.get(COLLECTOR)
    if collector is not None:  # each family's generations together, under one HELP
        gc_families = (
            ("insitu_gc_collections_total", "counter", "garbage collections (each holds the loop)"),
            ("insitu_gc_pause_seconds_total", "counter", "the loop's time in garbage collections"),
            ("insitu_gc_pause_seconds_max", "gauge", "the longest garbage collection"),
        )
        fields = ("count", "seconds", "longest_s")
        for (gc_family, kind, about), field in zip(gc_families, fields, strict=True):
            lines += [
                (f'{gc_family}{{generation="{g}"}}', kind, about, getattr(pauses, field))
                for g, pauses in enumerate(collector.pauses)
            ]
    out = []
    family: str | None = None
    for name, kind, about, value in lines:
        if name.split("{")[0] != family:  # a family's samples share its HELP and TYPE
            family = name.split("{")[0]
            out += [f"# HELP {family} {about}", f"# TYPE {family} {kind}"]
        out.append(f"{name} {float(value):g}")
    return "\n".join(out) + "\n"
