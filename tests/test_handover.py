"""Issue 18: a rolling restart loses nothing. SIGTERM on a process that shares Redis hands its
live sessions to another, which carries them on with the pending suggestion and the moderator's
state; the tablet on the other process sees `session_resumed` within 3 s."""

from __future__ import annotations

import asyncio
import signal
import time
import uuid

import httpx
import pytest
import websockets
from sqlalchemy import select

from app.bench import process
from app.db import create_engine, create_sessionmaker
from app.sessions.kinds import Status
from app.sessions.models import Session as SessionRow
from app.sessions.models import SessionEvent
from tests.conftest import TEST_SECRET
from tests.test_participants import participant
from tests.test_redis_hub import REDIS, redis_or_skip
from tests.test_takeover import Tablet, sign_in

pytestmark = pytest.mark.slow  # `make test-fast` leaves it out; `make test` runs it


def of(tablet: Tablet, sid: int, kind: str | None = None) -> list[dict]:
    return [
        m
        for m in tablet.events
        if m["event"].get("session_id") == sid and kind in (None, m["event"]["type"])
    ]


@pytest.mark.parametrize("backend", ["postgres"], indirect=True)
async def test_sigterm_hands_live_sessions_to_another_process(database_url: str) -> None:
    await redis_or_skip()
    env = {
        "APP_DATABASE_URL": database_url,
        "APP_ENVIRONMENT": "development",
        "APP_AUTH__SECRET_KEY": TEST_SECRET,
        "APP_REDIS_URL": REDIS,
        "APP_REDIS_PREFIX": f"insitu-handover-{uuid.uuid4().hex[:8]}",
        # The warm-up walk waits for its answer long enough to be answered after the handover.
        "APP_SESSION__TIMEOUT_S": "30",
    }
    (a, url_a), (b, url_b) = await asyncio.gather(
        asyncio.to_thread(process.serve, env), asyncio.to_thread(process.serve, env)
    )
    try:
        token_a, token_b = await sign_in(url_a), await sign_in(url_b)
        pids = []
        async with httpx.AsyncClient(base_url=url_a) as http:
            for code in ("H01", "H02"):
                made = await http.post(
                    "/api/participants",
                    json=participant(code=code),
                    headers={"Authorization": f"Bearer {token_a}"},
                )
                pids.append(made.json()["id"])
        async with (
            websockets.connect(url_a.replace("http", "ws") + "/ws") as ws_a,
            websockets.connect(url_b.replace("http", "ws") + "/ws") as ws_b,
        ):
            on_a, on_b = Tablet(ws_a), Tablet(ws_b)
            await on_a.call("auth", token=token_a)
            await on_b.call("auth", token=token_b)
            supervised, autonomous = [
                (await on_a.call("session.start", participant_id=p))["session_id"] for p in pids
            ]
            for sid in (supervised, autonomous):
                await on_b.call("session.subscribe", session_id=sid, after_seq=0)
            await on_a.call("session.mode", session_id=autonomous, mode="autonomous")
            # The warm-up walk waits on the tablet for its style: pending when A is told to stop.
            await on_b.until(lambda: bool(of(on_b, supervised, "suggestion")), 10)
            walk = of(on_b, supervised, "suggestion")[0]["event"]
            await on_b.until(
                lambda: any(
                    m["event"]["mode"] == "autonomous" for m in of(on_b, autonomous, "state")
                ),
                10,
            )
            told_at = time.monotonic()
            a.send_signal(signal.SIGTERM)
            await on_b.until(
                lambda: all(of(on_b, s, "session_resumed") for s in (supervised, autonomous)), 3
            )
            took = time.monotonic() - told_at
            print(f"\nSIGTERM to session_resumed on the other process: {took:.2f} s")
            # A exits once it has handed over (uvicorn re-raises the signal it shut down on).
            assert await asyncio.to_thread(a.wait, 30) == -signal.SIGTERM

            # The pending walk came across: B's states show it and the tablet's answer lands.
            def resumed_states(sid: int) -> list[dict]:
                after = of(on_b, sid, "session_resumed")[0]["seq"]
                return [m["event"] for m in of(on_b, sid, "state") if m["seq"] > after]

            await on_b.until(lambda: all(resumed_states(s) for s in (supervised, autonomous)), 5)
            assert resumed_states(supervised)[0]["pending"] == walk["id"]
            assert resumed_states(autonomous)[0]["mode"] == "autonomous"  # not the condition's
            await on_b.call(
                "suggestion.answer",
                session_id=supervised,
                suggestion_id=walk["id"],
                answer="accept",
            )
            await on_b.until(lambda: bool(of(on_b, supervised, "decision")), 5)
            decision = of(on_b, supervised, "decision")[0]["event"]
            assert (decision["id"], decision["outcome"]) == (walk["id"], "accepted")
            await on_b.until(lambda: len(resumed_states(supervised)) >= 4, 5)  # B keeps ticking

        for sid in (supervised, autonomous):
            seqs = [m["seq"] for m in of(on_b, sid)]
            assert seqs == list(range(1, len(seqs) + 1))  # in order, nothing lost or twice
            kinds = [m["event"]["type"] for m in of(on_b, sid)]
            handed = kinds.index("session_handed_over")
            assert kinds[handed + 1] == "session_resumed"
            assert kinds.count("session_handed_over") == kinds.count("session_resumed") == 1
            assert "session_ended" not in kinds
        engine = create_engine(database_url)
        async with create_sessionmaker(engine)() as db:
            statuses = (
                await db.scalars(
                    select(SessionRow.status).where(SessionRow.id.in_([supervised, autonomous]))
                )
            ).all()
            stored = (
                await db.scalars(
                    select(SessionEvent.seq)
                    .where(SessionEvent.session_id == supervised)
                    .order_by(SessionEvent.seq)
                )
            ).all()
        await engine.dispose()
        assert statuses == [Status.RUNNING.value] * 2
        assert list(stored) == list(range(1, len(stored) + 1))
        assert took < 3
    finally:
        for p in (a, b):
            if p.poll() is None:
                process.stop(p)
