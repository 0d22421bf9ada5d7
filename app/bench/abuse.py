"""`insitu bench --abuse`: issue 31's attacks, each against a live C25K session, with figures.

Each row starts the real server (uvicorn, in this process, the real clock) on its own database,
starts a live session from a tablet socket and notes when each of its 2 Hz states arrives
there; then runs the attack (app/bench/attacks.py) from a process of its own (the attacker's
decoding must not take the server's loop, nor its GIL) and reports the session's longest gap
between two states while it lasted (normal: 0.5 s; the watchdog alerts at 3 s), the watchdog's
restarts and ends, and what the attacked requests got; beside it, the same session's longest
gap in the QUIET_S just before the attack (what the machine gives it unattacked). The same rows,
at a smaller scale (`TEST`), are the tests in tests/test_abuse.py, which assert the bounds.
"""

from __future__ import annotations

import asyncio
import itertools
import json
import multiprocessing
import random
import socket
import sys
import tempfile
import time
from collections.abc import AsyncIterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import asynccontextmanager
from dataclasses import dataclass, field
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any

import httpx
import uvicorn
import websockets
from sqlalchemy import insert

from app.bench import enrol
from app.bench.attacks import FULL, TEST, Accounts, Scale, attack, ready, token_of
from app.kit import workers
from app.web import keepalive

MAX_GAP_S = 1.0  # the bound on a live session's longest gap between two states
QUIET_S = 4.0  # the same session, unattacked, just before: its longest gap is the baseline
WATCH_S = 1.6  # the least a row watches the attacked session: three states, due every 0.5 s


WHAT = {
    1: "anonymous 16 MiB JSON bodies to POST /api/research/distributions",
    2: "concurrent wrong passwords for one email, and a burst of unknown emails",
    3: "a researcher's CSV of N participants to distributions?by=participant",
    4: "exports that stop reading after the headers",
    5: "sockets re-subscribing with after_seq=0 to a long session",
    # row 6 is two processes (`insitu bench --servers`); 7 is row 4's other half
    7: "full downloads at once of a long log (four links clicked)",
}


@dataclass
class Row:
    number: int
    what: str
    gap_s: float = 0.0
    quiet_gap_s: float = 0.0  # the longest gap in the QUIET_S before the attack
    states: int = 0
    restarts: int = 0
    ended: int = 0
    live: bool = True
    answers: dict[str, int] = field(default_factory=dict)  # status (or outcome): how many
    slowest_s: float = 0.0  # the slowest attacked request's answer
    probes_s: float = 0.0  # row 4: /healthz and a sign-in while the readers hold on
    detail: str = ""

    @property
    def held(self) -> bool:
        return self.gap_s <= MAX_GAP_S and self.restarts == 0 and self.ended == 0 and self.live


class Tablet:
    """The instructor's tablet: a socket that notes when each state of its session arrives."""

    def __init__(self, ws: Any) -> None:
        self.ws = ws
        self.states: list[float] = []
        self._answers: dict[int, asyncio.Future[Any]] = {}
        self._next = 0
        self._reader = asyncio.create_task(self._read())

    async def _read(self) -> None:
        try:
            async for raw in self.ws:
                message = json.loads(raw)
                if message.get("type") == "event":
                    if message["event"]["type"] == "state":
                        self.states.append(time.monotonic())
                elif message.get("id") in self._answers:
                    self._answers.pop(message["id"]).set_result(message)
        except websockets.ConnectionClosed:
            pass

    async def call(self, type_: str, **body: Any) -> Any:
        self._next += 1
        answer = asyncio.get_running_loop().create_future()
        self._answers[self._next] = answer
        await self.ws.send(json.dumps({"id": self._next, "type": type_, **body}))
        async with asyncio.timeout(30):
            message = await answer
        if message["type"] != "result":
            raise RuntimeError(f"{type_}: {message['error']}")
        return message.get("result")

    def gap_since(self, start: float, end: float) -> tuple[float, int]:
        """The longest time without a state in [start, end], and the states in it."""
        times = [start, *(t for t in self.states if start < t <= end), end]
        return max(b - a for a, b in itertools.pairwise(times)), len(times) - 2


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


PING_S = (20.0, 20.0)  # uvicorn's keepalive, as `insitu serve` leaves it: interval, timeout


@asynccontextmanager
async def serving(app: Any, *, ping: tuple[float, float] = PING_S) -> AsyncIterator[str]:
    port = _port()
    server = uvicorn.Server(
        uvicorn.Config(
            app,
            host="127.0.0.1",
            port=port,
            log_level="critical",
            ws=keepalive.PatientWebSockets,  # as `insitu serve` runs it (app/cli.py)
            ws_per_message_deflate=False,
            ws_ping_interval=ping[0],
            ws_ping_timeout=ping[1],
        )
    )
    task = asyncio.create_task(server.serve())
    async with asyncio.timeout(20):
        while not server.started:
            if task.done():
                task.result()
            await asyncio.sleep(0.01)
    try:
        yield f"127.0.0.1:{port}"
    finally:
        server.should_exit = True
        await task


async def history(app: Any, *, events: int, number: int) -> int:
    """An ended C25K session with `events` logged states of the usual size (~600 bytes)."""
    from app.participants.models import Participant
    from app.sessions.models import Session, SessionEvent

    start = datetime(2026, 1, 5, 9, 0, tzinfo=UTC)
    async with app.state.sessionmaker() as db, db.begin():
        # Not the picture the attacked session's runner gets: the API refuses a picture and
        # initial another participant has (issue 33, item 12).
        person = Participant(**enrol.participant(9000 + number, random.Random(0)) | {"icon": "owl"})
        db.add(person)
        await db.flush()
        session = Session(
            participant_id=person.id,
            scenario="c25k",
            condition="supervised",
            status="completed",
            started_at=start,
            ended_at=start + timedelta(seconds=events / 2),
            end_reason="bench history",
        )
        db.add(session)
        await db.flush()
        rng = random.Random(1)
        features = [f"feature_{n:02d}" for n in range(20)]
        for first in range(0, events, 2000):  # one executemany per 2,000: no ORM objects
            rows = [
                {
                    "session_id": session.id,
                    "seq": seq + 1,
                    "at": start + timedelta(seconds=seq / 2),
                    "type": "state",
                    "payload": {
                        "features": {f: round(rng.random(), 6) for f in features},
                        "segment": "run",
                        "elapsed_s": seq / 2,
                    },
                }
                for seq in range(first, min(first + 2000, events))
            ]
            await db.execute(insert(SessionEvent), rows)
        return int(session.id)


async def run_row(
    number: int,
    app: Any,
    accounts: Accounts,
    scale: Scale,
) -> Row:
    """Row `number` against `app` (made by the caller on its database, not yet started)."""
    row = Row(number, WHAT[number])
    loop = asyncio.get_running_loop()
    # The attacker runs in a process of its own: in a thread here, its decoding (80,000 replayed
    # events in row 5) would hold the GIL in 5 ms turns against every I/O of the server's loop.
    # It stands for a machine of its own, so it runs at a low priority: on two cores its client
    # (100 httpx requests at once) would otherwise take a core the server has in the field.
    attacker = ProcessPoolExecutor(
        1, mp_context=multiprocessing.get_context("spawn"), initializer=workers.lower_priority
    )
    with attacker:
        return await _run(row, app, accounts, scale, loop, attacker)


async def _run(
    row: Row,
    app: Any,
    accounts: Accounts,
    scale: Scale,
    loop: asyncio.AbstractEventLoop,
    attacker: ProcessPoolExecutor,
) -> Row:
    number = row.number
    async with serving(app) as base:
        target = 0
        if number == 4:
            target = await history(app, events=scale.export_events, number=number)
        elif number == 5:
            target = await history(app, events=scale.replay_events, number=number)
        elif number == 7:
            target = await history(app, events=scale.download_events, number=number)
        async with httpx.AsyncClient(base_url=f"http://{base}", timeout=30) as http:
            token = await token_of(http, accounts["instructor"])
            made = await http.post(
                "/api/participants",
                json=enrol.participant(number, random.Random(number)),
                headers={"Authorization": f"Bearer {token}"},
            )
            made.raise_for_status()
        async with websockets.connect(f"ws://{base}/ws", max_size=2**22) as ws:
            tablet = Tablet(ws)
            await tablet.call("auth", token=token)
            started = await tablet.call("session.start", participant_id=made.json()["id"])
            session_id = started["session_id"]
            await tablet.call("session.subscribe", session_id=session_id)
            async with asyncio.timeout(10):
                while len(tablet.states) < 3:  # noqa: ASYNC110 (the session is beating)
                    await asyncio.sleep(0.05)
            await loop.run_in_executor(attacker, ready)  # started before the clock runs
            quiet = time.monotonic()
            await asyncio.sleep(QUIET_S)
            begin = time.monotonic()
            row.quiet_gap_s, _ = tablet.gap_since(quiet, begin)
            answers, slowest, detail, probes = await loop.run_in_executor(
                attacker, attack, number, base, scale, accounts, target
            )
            # a state due at the attack's end has arrived, and the row has watched the session
            # for at least WATCH_S (a row 1 refused in 0.1 s saw a single state)
            await asyncio.sleep(max(0.6, begin + WATCH_S - time.monotonic()))
            row.gap_s, row.states = tablet.gap_since(begin, time.monotonic())
            row.answers, row.slowest_s, row.detail, row.probes_s = (
                dict(answers),
                slowest,
                detail,
                probes,
            )
            row.restarts = app.state.watchdog.restarted
            row.ended = app.state.watchdog.ended
            row.live = session_id in app.state.engine.live
            if row.live:  # the old code's watchdog ended it (5a64c22: row 1, five bodies)
                await tablet.call("session.stop", session_id=session_id, reason="bench over")
    return row


def table(rows: list[Row], *, title: str) -> str:
    lines = [
        f"## {title}",
        "",
        "| # | what | longest gap | quiet | states | restarts | ended | answers | slowest "
        "| detail |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        answers = ", ".join(f"{k}: {v}" for k, v in sorted(r.answers.items()))
        probe = f"; /healthz + sign-in {r.probes_s:.2f} s" if r.number == 4 else ""
        lines.append(
            f"| {r.number} | {r.what} | {r.gap_s:.2f} s | {r.quiet_gap_s:.2f} s | {r.states} | "
            f"{r.restarts} | "
            f"{r.ended + (0 if r.live else 1)} | {answers} | {r.slowest_s:.2f} s | "
            f"{r.detail}{probe} |"
        )
    return "\n".join(lines)


async def _bench(rows: list[int], scale: Scale, database: str | None) -> list[Row]:
    from app.kit.clock import RealClock
    from app.main import create_app
    from app.robot.mock import MockRobot
    from app.settings import Settings
    from app.startup import prepare

    found = []
    for number in rows:
        folder = Path(tempfile.mkdtemp(prefix="insitu-abuse-"))
        url = database or f"sqlite+aiosqlite:///{folder / 'abuse.db'}"
        settings = Settings.model_validate(
            {
                "environment": "development",
                "database_url": url,
                "seed_demo_data": True,
            }
        )
        await prepare(settings)
        app = create_app(
            settings,
            clock=RealClock(),
            robot_for=lambda _sid: MockRobot(),
            freeze_startup=True,  # as `insitu serve` runs it
        )
        accounts = {
            "instructor": ("instructor@insitu.local", "instructor-demo"),
            "researcher": ("researcher@insitu.local", "researcher-demo"),
        }
        print(f"  row {number}: {WHAT[number]} ...", file=sys.stderr, flush=True)
        found.append(await run_row(number, app, accounts, scale))
        print(table(found[-1:], title="").splitlines()[-1], file=sys.stderr, flush=True)
    return found


def main(*, rows: list[int], full: bool = True, database: str | None = None) -> list[Row]:
    """Every row on a fresh database (SQLite in a temporary folder unless `database`)."""
    found = asyncio.run(_bench(rows, FULL if full else TEST, database))
    print(table(found, title=f"insitu bench --abuse ({'full' if full else 'test'} scale)"))
    return found
