"""Chaos (issue 22): live sessions on the real clock, hammered from tablets, kiosks and robot
pages with random but valid commands. Every session keeps its 2 Hz beat, every client gets each
seq once and in order, and every session ends cleanly."""

from __future__ import annotations

import asyncio
import itertools
import json
import random
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

import httpx
import pytest
import uvicorn
import websockets
from sqlalchemy import select

from app.auth.models import Role
from app.kit.clock import RealClock
from app.main import create_app
from app.robot.mock import MockRobot
from app.robot.virtual import VirtualRobot
from app.sessions.models import Session, SessionEvent
from tests.conftest import STAFF, make_settings
from tests.sessions.live import _free_port
from tests.test_participants import participant

pytestmark = pytest.mark.slow  # `make test-fast` leaves it out; `make test` runs it

SECONDS = 20.0  # per database: long enough for ~40 ticks a session and hundreds of commands
SESSIONS = 3
MAX_GAP_S = 1.5  # the bound on the time between two ticks of one session
# Refusals a random but valid command may meet; anything else (internal_error) is a failure.
EXPECTED_REFUSALS = {
    "nothing_to_undo",
    "too_late",
    "not_supervised",
    "already_resolved",
    "unknown_suggestion",
    "not_pending",
    "starting",
    "not_found",
    "already_running",
    "ended",
}

# Table II pairings an instructor can initiate (runs and walks keep the programme's time).
PAIRINGS = [
    *(
        (kind, style)
        for kind in ("social", "time", "performance")
        for style in ("positive", "challenging", "sympathetic")
    ),
    ("reward", "positive"),
    ("reward", "sympathetic"),
    ("check_user", "sympathetic"),
    ("animation", "positive"),
    ("get_closer", "neutral"),
    ("back_off", "neutral"),
]


class Peer:
    """One websocket client: answers by id, events kept with their seq per session."""

    def __init__(self, url: str, auth: dict[str, Any]) -> None:
        self.url, self.auth = url, auth
        self.seqs: dict[int, list[int]] = {}
        self.suggestions: dict[int, tuple[str, bool]] = {}  # session: (id, is a run or walk)
        self.errors: list[str] = []
        self.sent = 0
        self._next = 1
        self._answers: dict[int, asyncio.Future[dict[str, Any]]] = {}
        self._socket: Any = None
        self._reader: asyncio.Task[None] | None = None

    async def connect(self) -> None:
        self._socket = await websockets.connect(self.url, max_size=2**22)
        self._reader = asyncio.create_task(self._read())
        await self.call("auth", **self.auth)

    async def close(self) -> None:
        await self._socket.close()
        if self._reader is not None:
            await self._reader

    async def _read(self) -> None:
        try:
            async for raw in self._socket:
                message = json.loads(raw)
                if message.get("type") == "event":
                    event = message["event"]
                    self.seqs.setdefault(event["session_id"], []).append(message["seq"])
                    if event["type"] == "suggestion":
                        self.suggestions[event["session_id"]] = (event["id"], event["task"])
                elif message.get("id") in self._answers:
                    self._answers.pop(message["id"]).set_result(message)
        except websockets.ConnectionClosed:
            pass

    async def call(self, type_: str, **body: Any) -> dict[str, Any]:
        message_id, self._next = self._next, self._next + 1
        answer: asyncio.Future[dict[str, Any]] = asyncio.get_running_loop().create_future()
        self._answers[message_id] = answer
        self.sent += 1
        await self._socket.send(json.dumps({"id": message_id, "type": type_, **body}))
        async with asyncio.timeout(10):
            result = await answer
        if result["type"] == "error":
            self.errors.append(result["error"]["code"])
        return result


@asynccontextmanager
async def real_server(database_url: str) -> AsyncIterator[tuple[str, Any]]:
    silent = MockRobot()
    silent.hanging = True  # a robot that never acknowledges
    app = create_app(
        make_settings(database_url, robot={"timeout_s": 0.3}),
        clock=RealClock(),
        robot_for=lambda sid: silent if sid % 3 == 0 else VirtualRobot(app.state.hub, sid),
    )
    port = _free_port()
    server = uvicorn.Server(
        uvicorn.Config(
            app, host="127.0.0.1", port=port, log_level="warning", ws="websockets-sansio"
        )
    )
    serving = asyncio.create_task(server.serve())
    async with asyncio.timeout(10):
        while not server.started:  # noqa: ASYNC110 (uvicorn has no started event)
            await asyncio.sleep(0.01)
    try:
        yield f"127.0.0.1:{port}", app
    finally:
        server.should_exit = True
        await serving


async def _tablet(peer: Peer, live: dict[int, int], rng: random.Random, until: float) -> None:
    loop = asyncio.get_running_loop()
    while loop.time() < until:
        await asyncio.sleep(rng.uniform(0.02, 0.15))
        person = rng.choice(list(live))
        sid = live[person]
        roll = rng.random()
        if roll < 0.25 and sid in peer.suggestions:
            suggestion, task = peer.suggestions.pop(sid)
            await peer.call(
                "suggestion.answer",
                session_id=sid,
                suggestion_id=suggestion,
                answer="accept" if task else rng.choice(["accept", "refuse", "not_now"]),
            )
        elif roll < 0.5:
            action_type, style = rng.choice(PAIRINGS)
            await peer.call("action.initiate", session_id=sid, action_type=action_type, style=style)
        elif roll < 0.65:
            await peer.call("decision.undo", session_id=sid)
        elif roll < 0.75:
            await peer.call(
                "session.mode", session_id=sid, mode=rng.choice(["supervised", "autonomous"])
            )
        elif roll < 0.8:
            await peer.call("pre.answer", session_id=sid, answer="ok")
        elif roll < 0.815:  # a stop, and the participant starts again at once
            await peer.call("session.stop", session_id=sid, reason="chaos")
            started = await peer.call("session.start", participant_id=person)
            if started["type"] == "result":
                live[person] = started["result"]["session_id"]
                await peer.call("session.subscribe", session_id=live[person])
        elif roll < 0.88:  # the tablet drops and comes back from the last seq it saw
            await peer.close()
            await peer.connect()
            for session_id, seen in peer.seqs.items():
                await peer.call("session.subscribe", session_id=session_id, after_seq=seen[-1])


async def _kiosk(peer: Peer, live: dict[int, int], person: int, rng, until: float) -> None:
    loop = asyncio.get_running_loop()
    subscribed = None
    while loop.time() < until:
        await asyncio.sleep(rng.uniform(0.1, 0.5))
        sid = live[person]
        if sid != subscribed:
            await peer.call("session.subscribe", session_id=sid)
            subscribed = sid
        await peer.call("pre.answer", session_id=sid, answer=rng.choice(["good", "ok"]))


async def _robot_page(peer: Peer, rng: random.Random, until: float) -> None:
    loop = asyncio.get_running_loop()
    while loop.time() < until:
        await peer.call("robot.subscribe")
        await asyncio.sleep(rng.uniform(0.2, 1.5))  # mid-utterance, as often as not
        await peer.close()
        await asyncio.sleep(rng.uniform(0.05, 0.3))
        await peer.connect()


async def test_live_sessions_survive_chaos(database_url: str):
    rng = random.Random(22)
    async with real_server(database_url) as (host, app):
        url = f"ws://{host}/ws"
        email, password = STAFF[Role.INSTRUCTOR]
        async with httpx.AsyncClient(base_url=f"http://{host}") as http:
            login = await http.post(
                "/api/auth/login", data={"username": email, "password": password}
            )
            token = login.json()["access_token"]
            people = []
            for n in range(SESSIONS):
                made = await http.post(
                    "/api/participants",
                    json=participant(code=f"C{n}", display_name=f"Chaos {n}"),
                    headers={"Authorization": f"Bearer {token}"},
                )
                people.append(made.json()["id"])
        tablets = [Peer(url, {"token": token}) for _ in range(2)]
        kiosks = [Peer(url, {"kiosk": True}) for _ in range(SESSIONS)]
        robot = Peer(url, {"robot": True})
        for peer in (*tablets, *kiosks, robot):
            await peer.connect()
        live: dict[int, int] = {}
        for person in people:
            live[person] = (await tablets[0].call("session.start", participant_id=person))[
                "result"
            ]["session_id"]
            for tablet in tablets:
                await tablet.call("session.subscribe", session_id=live[person])

        until = asyncio.get_running_loop().time() + SECONDS
        await asyncio.gather(
            *(_tablet(t, live, random.Random(rng.random()), until) for t in tablets),
            *(
                _kiosk(k, live, p, random.Random(rng.random()), until)
                for k, p in zip(kiosks, people, strict=True)
            ),
            _robot_page(robot, random.Random(rng.random()), until),
        )
        for sid in live.values():
            await tablets[0].call("session.stop", session_id=sid, reason="chaos over")
        await asyncio.sleep(0.5)  # the last events reach every client
        for peer in (*tablets, *kiosks, robot):
            await peer.close()
        engine, watchdog = app.state.engine, app.state.watchdog
        assert not engine.live
        assert watchdog.restarted == 0 and watchdog.ended == 0

        async with app.state.sessionmaker() as db:
            sessions = (await db.scalars(select(Session))).all()
            events = (
                await db.execute(
                    select(
                        SessionEvent.session_id,
                        SessionEvent.seq,
                        SessionEvent.type,
                        SessionEvent.at,
                        SessionEvent.payload,
                    ).order_by(SessionEvent.session_id, SessionEvent.seq)
                )
            ).all()

    commands = sum(p.sent for p in (*tablets, *kiosks, robot))
    errors = [code for p in (*tablets, *kiosks, robot) for code in p.errors]
    assert set(errors) <= EXPECTED_REFUSALS, errors
    assert commands > 200
    logged: dict[int, list[tuple[int, str, Any]]] = {}
    undos = {True: 0, False: 0}
    for session_id, seq, kind, at, payload in events:
        logged.setdefault(session_id, []).append((seq, kind, at))
        if kind == "decision_undone":
            undos[payload["rebuilt"]] += 1
    assert undos[False] > 0 and undos[True] > 0, undos  # in place, and with a rebuild
    longest = 0.0
    for session in sessions:
        assert session.status in ("completed", "aborted"), session.status
        log = logged[session.id]
        assert [seq for seq, _, _ in log] == list(range(1, len(log) + 1))
        assert log[-1][1] == "session_ended"
        beats = [at for _, kind, at in log if kind == "state"]
        gaps = [(b - a).total_seconds() for a, b in itertools.pairwise(beats)]
        longest = max([longest, *gaps])
    assert longest <= MAX_GAP_S, f"a session's loop paused for {longest:.2f} s"

    for tablet in tablets:  # every seq once and in order, replay and live stream together
        for session_id, seqs in tablet.seqs.items():
            assert seqs == list(range(seqs[0], seqs[0] + len(seqs))), session_id
            assert seqs[-1] == len(logged[session_id])
    for kiosk in kiosks:  # a kiosk sees only some events: once each, in order
        for seqs in kiosk.seqs.values():
            assert seqs == sorted(set(seqs))
    print(
        f"chaos: {len(sessions)} sessions, {commands} commands, {len(events)} events checked, "
        f"longest tick gap {longest:.2f} s, undos in place {undos[False]} and rebuilt "
        f"{undos[True]}, refusals {len(errors)}, errors 0"
    )
