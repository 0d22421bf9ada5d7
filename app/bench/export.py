"""`insitu bench export`: stream a million-event export and measure the memory it takes.

Writes N events into a fresh SQLite database (one session, state-like payloads), then streams
`/api/export/events` as CSV and as JSON Lines from a real `insitu serve` process over loopback,
counting bytes and rows, and samples the server's resident memory as it goes: before, the peak
over the first half of the rows, and the peak overall. Flat: the second does not grow past the
first however large N is.
"""

from __future__ import annotations

import asyncio
import json
import sys
import tempfile
import time
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any

import httpx
from sqlalchemy import insert, select

from app import migrate
from app.auth import service as staff
from app.bench import process
from app.db import create_engine, create_sessionmaker, transaction
from app.kit.roles import Role
from app.participants.models import Participant
from app.programme.models import ProgrammeRun
from app.seeding import seed_empty
from app.sessions.models import Session, SessionEvent

EMAIL, PASSWORD = "bench-researcher@insitu.local", "bench-researcher-password"
BATCH = 20_000


async def _fill(url: str, events: int) -> None:
    engine = create_engine(url)
    maker = create_sessionmaker(engine)
    async with transaction(maker) as db:
        await seed_empty(db, demo=True)
        await staff.create_staff(db, email=EMAIL, password=PASSWORD, role=Role.RESEARCHER)
        participant = await db.scalar(select(Participant).limit(1))
        run_id = await db.scalar(select(ProgrammeRun.id).limit(1))
        assert participant is not None
        session = Session(
            participant_id=participant.id,
            programme_run_id=run_id,
            condition="supervised",
            status="completed",
        )
        db.add(session)
        await db.flush()
        sid = session.id
    t0 = datetime(2026, 1, 5, 9, tzinfo=UTC)
    payload = {
        "features": [0.5] * 20,
        "heart_rate_bpm": 120.0,
        "speed_kmh": 8.1,
        "segment": {"kind": "run"},
    }
    async with engine.begin() as connection:
        for start in range(0, events, BATCH):
            await connection.execute(
                insert(SessionEvent),
                [
                    {
                        "session_id": sid,
                        "seq": n + 1,
                        "at": t0 + timedelta(seconds=n / 2),
                        "type": "state",
                        "payload": payload,
                    }
                    for n in range(start, min(start + BATCH, events))
                ],
            )
    await engine.dispose()


def _stream(url: str, fmt: str) -> dict[str, Any]:
    """Export through a real `insitu serve` process, sampling its memory while it streams."""
    env = {
        "APP_DATABASE_URL": url,
        "APP_ENVIRONMENT": "development",
        "APP_SESSION__SIMULATED_SENSORS": "false",
    }
    server, base = process.serve(env)
    try:
        with httpx.Client(base_url=base, timeout=600) as http:
            token = http.post(
                "/api/auth/login", data={"username": EMAIL, "password": PASSWORD}
            ).json()["access_token"]
            before = process.rss_mb(server.pid)
            peak, samples = before, []
            size = lines = 0
            started = time.perf_counter()
            last_sample = 0.0
            with http.stream(
                "GET",
                "/api/export/events",
                params={"format": fmt},
                headers={"Authorization": f"Bearer {token}"},
            ) as answer:
                answer.raise_for_status()
                for chunk in answer.iter_bytes():
                    size += len(chunk)
                    lines += chunk.count(b"\n")
                    now = time.perf_counter()
                    if now - last_sample > 0.25:
                        last_sample = now
                        rss = process.rss_mb(server.pid)
                        samples.append((lines, rss))
                        peak = max(peak, rss)
            seconds = time.perf_counter() - started
    finally:
        process.stop(server)
    half = [rss for n, rss in samples if n <= lines // 2]
    return {
        "format": fmt,
        "rows": lines - (1 if fmt == "csv" else 0),
        "mb_written": round(size / 2**20, 1),
        "seconds": round(seconds, 1),
        "rows_per_second": round(lines / seconds),
        "server_rss_mb_before": round(before, 1),
        "server_rss_mb_peak_first_half": round(max(half, default=before), 1),
        "server_rss_mb_peak": round(peak, 1),
    }


def main(*, events: int) -> dict[str, Any]:
    folder = Path(tempfile.mkdtemp(prefix="insitu-export-bench-"))
    url = f"sqlite+aiosqlite:///{folder / 'bench.db'}"
    migrate.upgrade(url)
    print(f"  writing {events} events ...", file=sys.stderr, flush=True)
    asyncio.run(_fill(url, events))
    report: dict[str, Any] = {"events": events}
    for fmt in ("csv", "jsonl"):
        print(f"  streaming the {fmt} export ...", file=sys.stderr, flush=True)
        report[fmt] = _stream(url, fmt)
    print(json.dumps(report, indent=2))
    return report
