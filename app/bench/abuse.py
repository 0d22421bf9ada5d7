"""`insitu bench --abuse`: issue 31's attacks, each against a live C25K session, with figures.

Each row starts the real server (uvicorn, in this process, the real clock) on its own database,
starts a live session from a tablet socket and notes when each of its 2 Hz states arrives
there; then runs the attack from a thread with an event loop of its own (so that the attacker's
own decoding never runs on the server's loop, only shares the GIL with it) and reports the
session's longest gap between two states while it lasted (normal: 0.5 s; the watchdog alerts at
3 s), the watchdog's restarts and ends, and what the attacked requests got. The same rows, at a
smaller scale, are the tests in tests/test_abuse.py (`Scale.TEST`), which assert the bounds.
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
from collections import Counter
from collections.abc import AsyncIterator, Awaitable, Callable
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

MAX_GAP_S = 1.0  # the bound on a live session's longest gap between two states


@dataclass(frozen=True)
class Scale:
    """How hard each row hits: the issue's figures (`FULL`), or small enough for `make test`
    and still far past what the old code bore (`TEST`)."""

    body_mib: int  # row 1: each anonymous body
    bodies: int
    wrong_passwords: int  # row 2: at once, for one email
    unknown_emails: int  # row 2: a burst of sign-ins
    participants: int  # row 3: groups (each with a label of its own) in the uploaded file
    slow_readers: int  # row 4: exports that stop reading after the headers
    stall_s: float  # row 4: how long they hold on
    export_events: int  # row 4: the size of the log they export (past the kernel's buffers)
    replays: int  # row 5: sockets replaying a session's log from seq 0
    replay_events: int


FULL = Scale(16, 5, 100, 300, 6000, 16, 8.0, 30_000, 40, 4064)
TEST = Scale(16, 1, 100, 100, 2000, 16, 3.0, 12_000, 20, 4064)

WHAT = {
    1: "anonymous 16 MiB JSON bodies to POST /api/research/distributions",
    2: "concurrent wrong passwords for one email, and a burst of unknown emails",
    3: "a researcher's CSV of N participants to distributions?by=participant",
    4: "exports that stop reading after the headers",
    5: "sockets re-subscribing with after_seq=0 to a long session",
}


@dataclass
class Row:
    number: int
    what: str
    gap_s: float = 0.0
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


Accounts = dict[str, tuple[str, str]]  # "instructor", "researcher": (email, password)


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


@asynccontextmanager
async def serving(app: Any) -> AsyncIterator[str]:
    port = _port()
    server = uvicorn.Server(
        uvicorn.Config(
            app, host="127.0.0.1", port=port, log_level="critical", ws="websockets-sansio"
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


async def _token(http: httpx.AsyncClient, account: tuple[str, str]) -> str:
    answer = await http.post(
        "/api/auth/login", data={"username": account[0], "password": account[1]}
    )
    answer.raise_for_status()
    return str(answer.json()["access_token"])


async def history(app: Any, *, events: int, number: int) -> int:
    """An ended C25K session with `events` logged states of the usual size (~600 bytes)."""
    from app.participants.models import Participant
    from app.sessions.models import Session, SessionEvent

    start = datetime(2026, 1, 5, 9, 0, tzinfo=UTC)
    async with app.state.sessionmaker() as db, db.begin():
        person = Participant(**enrol.participant(9000 + number, random.Random(0)))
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
            for seq in range(events)
        ]
        for first in range(0, events, 2000):  # one executemany per 2,000: no ORM objects
            await db.execute(insert(SessionEvent), rows[first : first + 2000])
        return int(session.id)


Outcome = tuple[Counter[str], float, str, float]  # answers, slowest, detail, probes


async def _attack_1(base: str, scale: Scale, accounts: Accounts, target: int) -> Outcome:
    body = b"[" + b'"",' * (scale.body_mib * 1024 * 1024 // 3 - 1) + b'""]'
    answers: Counter[str] = Counter()
    slowest = 0.0
    async with httpx.AsyncClient(base_url=f"http://{base}", timeout=120) as http:
        for _ in range(scale.bodies):
            began = time.monotonic()
            answer = await http.post(
                "/api/research/distributions",
                content=body,
                headers={"content-type": "application/json"},
            )
            slowest = max(slowest, time.monotonic() - began)
            answers[str(answer.status_code)] += 1
    return answers, slowest, f"{scale.bodies} x {len(body) / 2**20:.0f} MiB", 0.0


async def _attack_2(base: str, scale: Scale, accounts: Accounts, target: int) -> Outcome:
    email = accounts["researcher"][0]
    answers: Counter[str] = Counter()
    slowest = 0.0
    async with httpx.AsyncClient(
        base_url=f"http://{base}",
        timeout=120,
        limits=httpx.Limits(max_connections=None, max_keepalive_connections=None),
    ) as http:

        async def one(username: str, password: str, tag: str) -> None:
            nonlocal slowest
            began = time.monotonic()
            answer = await http.post(
                "/api/auth/login", data={"username": username, "password": password}
            )
            slowest = max(slowest, time.monotonic() - began)
            answers[f"{tag} {answer.status_code}"] += 1

        await asyncio.gather(
            *(one(email, f"wrong-{n}", "known") for n in range(scale.wrong_passwords))
        )
        await asyncio.gather(
            *(one(f"nobody{n}@x.org", "wrong-pass", "unknown") for n in range(scale.unknown_emails))
        )
    detail = f"{scale.wrong_passwords} wrong passwords at once, {scale.unknown_emails} unknown"
    return answers, slowest, detail, 0.0


def events_csv(participants: int) -> bytes:
    """An events export in which each participant has a C25K session and an action of their
    own: every group x every label, the square of the file, in Fig. 5's dense shape."""
    lines = ["session_id,participant_code,seq,type,payload"]
    for n in range(participants):
        started = json.dumps({"scenario": "c25k", "condition": "supervised"})
        action = json.dumps({"action_type": f"kind{n}", "style": "positive"})
        for seq, kind, payload in ((1, "session_started", started), (2, "action_executed", action)):
            quoted = '"' + payload.replace('"', '""') + '"'
            lines.append(f"{n + 1},P{n:05d},{seq},{kind},{quoted}")
    return ("\n".join(lines) + "\n").encode()


async def _attack_3(base: str, scale: Scale, accounts: Accounts, target: int) -> Outcome:
    body = events_csv(scale.participants)
    answers: Counter[str] = Counter()
    async with httpx.AsyncClient(base_url=f"http://{base}", timeout=300) as http:
        token = await _token(http, accounts["researcher"])
        began = time.monotonic()
        answer = await http.post(
            "/api/research/distributions",
            params={"by": "participant"},
            content=body,
            headers={"content-type": "text/csv", "Authorization": f"Bearer {token}"},
        )
        slowest = time.monotonic() - began
        answers[str(answer.status_code)] += 1
    detail = f"{len(body) / 1024:.0f} KiB, answer {len(answer.content) / 2**20:.1f} MiB"
    return answers, slowest, detail, 0.0


_SOCKETS: list[asyncio.StreamWriter] = []  # row 4's readers, open until the row ends


def _small_window() -> dict[str, Any]:
    sock = socket.socket()
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # before connect: the window
    sock.setblocking(False)
    return {"sock": sock}


async def _attack_4(base: str, scale: Scale, accounts: Accounts, target: int) -> Outcome:
    host, port = base.rsplit(":", 1)
    answers: Counter[str] = Counter()
    probes = slowest = 0.0
    async with httpx.AsyncClient(base_url=f"http://{base}", timeout=60) as http:
        token = await _token(http, accounts["researcher"])
        for _ in range(scale.slow_readers):
            sock = _small_window()["sock"]
            await asyncio.get_running_loop().sock_connect(sock, (host, int(port)))
            reader, writer = await asyncio.open_connection(sock=sock, limit=2**16)
            writer.write(
                f"GET /api/export/events HTTP/1.1\r\nHost: {host}\r\n"
                f"Authorization: Bearer {token}\r\n\r\n".encode()
            )
            await writer.drain()
            try:
                async with asyncio.timeout(30):
                    head = await reader.readuntil(b"\r\n\r\n")
                answers[head.split(b" ", 2)[1].decode()] += 1
            except TimeoutError:
                answers["no answer"] += 1
            writer.transport.pause_reading()  # type: ignore[attr-defined]  # and read no more
            _SOCKETS.append(writer)
        await asyncio.sleep(1.0)  # their buffers fill and their sends wait
        deadline = time.monotonic() + scale.stall_s
        while time.monotonic() < deadline:
            began = time.monotonic()
            try:
                healthz = await http.get("/healthz", timeout=scale.stall_s)
                signed = await http.post(
                    "/api/auth/login",
                    data={
                        "username": accounts["instructor"][0],
                        "password": accounts["instructor"][1],
                    },
                    timeout=scale.stall_s,
                )
                ok = healthz.status_code == 200 and signed.status_code == 200
                answers[
                    "probe ok" if ok else f"probe {healthz.status_code}/{signed.status_code}"
                ] += 1
            except httpx.TimeoutException:
                answers["probe timed out"] += 1
            probes = max(probes, time.monotonic() - began)
            await asyncio.sleep(0.5)
        # The readers' places come back by the send deadline (app/research/endpoints.py):
        # a researcher who reads gets the whole export.
        began = time.monotonic()
        status = "after: none in 30 s"
        while time.monotonic() < began + 30:
            after = await http.get(
                "/api/export/events", headers={"Authorization": f"Bearer {token}"}, timeout=60
            )
            if after.status_code == 200:
                status = "after 200"
                break
            await asyncio.sleep(0.5)
        answers[status] += 1
        slowest = time.monotonic() - began  # how long the readers' places took to come back
    for writer in _SOCKETS:
        writer.transport.abort()
    _SOCKETS.clear()
    return answers, slowest, f"{scale.slow_readers} readers for {scale.stall_s:g} s", probes


async def _attack_5(base: str, scale: Scale, accounts: Accounts, target: int) -> Outcome:
    async with httpx.AsyncClient(base_url=f"http://{base}", timeout=60) as http:
        token = await _token(http, accounts["instructor"])
    answers: Counter[str] = Counter()
    slowest = 0.0

    async def one() -> None:
        nonlocal slowest
        async with websockets.connect(f"ws://{base}/ws", max_size=2**22) as ws:
            await ws.send(json.dumps({"id": 1, "type": "auth", "token": token}))
            json.loads(await ws.recv())
            began = time.monotonic()
            await ws.send(
                json.dumps(
                    {"id": 2, "type": "session.subscribe", "session_id": target, "after_seq": 0}
                )
            )
            events = 0
            while True:
                message = json.loads(await ws.recv())
                if message.get("type") == "event":
                    events += 1
                elif message.get("id") == 2:
                    if message["type"] != "result":
                        answers[message["error"]["code"]] += 1
                        return
                    if events >= message["result"]["replayed"]:
                        break
            while events < scale.replay_events:
                if json.loads(await ws.recv()).get("type") == "event":
                    events += 1
            slowest = max(slowest, time.monotonic() - began)
            answers["all events" if events == scale.replay_events else "short"] += 1

    await asyncio.gather(*(one() for _ in range(scale.replays)))
    return answers, slowest, f"{scale.replays} x {scale.replay_events} events", 0.0


ATTACKS: dict[int, Callable[[str, Scale, Accounts, int], Awaitable[Outcome]]] = {
    1: _attack_1,
    2: _attack_2,
    3: _attack_3,
    4: _attack_4,
    5: _attack_5,
}


def attack(number: int, base: str, scale: Scale, accounts: Accounts, target: int) -> Outcome:
    """Row `number`'s attack, run in a process of its own (see `run_row`)."""
    return asyncio.run(ATTACKS[number](base, scale, accounts, target))  # type: ignore[arg-type]


def _ready() -> bool:
    return True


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
    attacker = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"))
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
        async with httpx.AsyncClient(base_url=f"http://{base}", timeout=30) as http:
            token = await _token(http, accounts["instructor"])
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
            await loop.run_in_executor(attacker, _ready)  # started before the clock runs
            begin = time.monotonic()
            answers, slowest, detail, probes = await loop.run_in_executor(
                attacker, attack, number, base, scale, accounts, target
            )
            await asyncio.sleep(0.6)  # a state due at the attack's end has arrived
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
            await tablet.call("session.stop", session_id=session_id, reason="bench over")
    return row


def table(rows: list[Row], *, title: str) -> str:
    lines = [
        f"## {title}",
        "",
        "| # | what | longest gap | states | restarts | ended | answers | slowest | detail |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        answers = ", ".join(f"{k}: {v}" for k, v in sorted(r.answers.items()))
        probe = f"; /healthz + sign-in {r.probes_s:.2f} s" if r.number == 4 else ""
        lines.append(
            f"| {r.number} | {r.what} | {r.gap_s:.2f} s | {r.states} | {r.restarts} | "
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
        app = create_app(settings, clock=RealClock(), robot_for=lambda _sid: MockRobot())
        accounts = {
            "instructor": ("instructor@insitu.local", "instructor-demo"),
            "researcher": ("researcher@insitu.local", "researcher-demo"),
        }
        print(f"  row {number}: {WHAT[number]} ...", file=sys.stderr, flush=True)
        found.append(await run_row(number, app, accounts, scale))
    return found


def main(*, rows: list[int], full: bool = True, database: str | None = None) -> list[Row]:
    """Every row on a fresh database (SQLite in a temporary folder unless `database`)."""
    found = asyncio.run(_bench(rows, FULL if full else TEST, database))
    print(table(found, title=f"insitu bench --abuse ({'full' if full else 'test'} scale)"))
    return found
