"""Issue 35: a kiosk gets a coach's state only when what it shows changes (its clocks show
whole seconds: about 1 Hz of the 2 Hz states), shaped and encoded once for every kiosk."""

from __future__ import annotations

import asyncio
import json
import math
import random
from datetime import UTC, datetime, timedelta
from typing import Any

from app.realtime.connection import Connection
from app.realtime.hub import Hub
from app.realtime.protocol import Registry
from app.scenarios.c25k import commands as coach_commands
from app.sessions import kiosks
from app.sessions.log import channel, wire

START = datetime(2026, 1, 5, tzinfo=UTC)
SEGMENTS = [("warmup", 40), ("run", 30)]


class Socket:
    def __init__(self) -> None:
        self.sent: list[str] = []

    async def send_text(self, text: str) -> None:
        self.sent.append(text)


def clock(seconds: float) -> str:
    """frontend/socket.js's `clock`: Math.round (halves up), never below 0."""
    s = max(0, math.floor(seconds + 0.5))
    return f"{s // 60}:{s % 60:02d}"


def rendered(event: dict[str, Any]) -> tuple[str, str, str]:
    """What frontend/kiosk.js writes from a state: the segment's chip, its clock, the run's."""
    segment = event["segment"]
    return segment["kind"], clock(segment["remaining_s"]), clock(event["elapsed_s"])


def states(ticks: int, *, seed: int) -> list[dict[str, Any]]:
    """A run's states at 2 Hz as the live loop makes them: each tick a little late, rounded to
    0.1 s as `payloads.state` rounds them, with a segment change on the way."""
    rng = random.Random(seed)
    out, t = [], 0.0
    for seq in range(1, ticks + 1):
        t += 0.5 + rng.uniform(0, 0.04) - (0.02 if rng.random() < 0.3 else 0)
        start, index = 0.0, 0
        for i, (_, seconds) in enumerate(SEGMENTS):
            if t < start + seconds or i == len(SEGMENTS) - 1:
                index = i
                break
            start += seconds
        kind, seconds = SEGMENTS[index]
        payload = {
            "features": [0.5] * 20,
            "heart_rate_bpm": 120.0 + seq % 7,
            "segment": {
                "index": index,
                "kind": kind,
                "seconds": seconds,
                "remaining_s": round(seconds - (t - start), 1),
            },
            "elapsed_s": round(t, 1),
            "mode": "supervised",
        }
        at = START + timedelta(seconds=t)
        out.append(wire(session_id=7, seq=seq, at=at, type="state", payload=payload))
    return out


def kiosk_connections(n: int, hub: Hub) -> tuple[list[Socket], list[Connection]]:
    coach_commands.register(Registry())  # the coach's kiosk view, as the app registers it
    sockets = [Socket() for _ in range(n)]
    connections = [Connection(s) for s in sockets]  # type: ignore[arg-type]
    for c in connections:
        c.hold(channel(7), after_seq=0, shape=kiosks.view)
        c._holding.pop(channel(7))  # nothing to replay: live from here
        hub.subscribe(channel(7), c)
    return sockets, connections


async def sent(sockets: list[Socket], connections: list[Connection]) -> None:
    writers = [asyncio.create_task(c.writer()) for c in connections]
    await asyncio.sleep(0.05)
    for w in writers:
        w.cancel()


class TestKioskFrames:
    async def test_a_kiosk_shows_at_every_tick_what_every_state_would_have_shown(self):
        hub = Hub()
        sockets, connections = kiosk_connections(1, hub)
        published = states(240, seed=3)
        received_by_tick: list[dict[str, Any] | None] = []
        for message in published:
            before = connections[0].queue.qsize()
            hub.publish(channel(7), message)
            got = connections[0].queue.qsize() > before
            received_by_tick.append(message["event"] if got else None)
        await sent(sockets, connections)
        # At every tick, the kiosk's screen (from the last state it got) reads as it would have
        # from that tick's own state.
        last = None
        for message, got in zip(published, received_by_tick, strict=True):
            last = got if got is not None else last
            assert last is not None
            assert rendered(last) == rendered(message["event"])
        assert len(sockets[0].sent) < 0.6 * len(published)  # about one a second, not two
        assert len(sockets[0].sent) > 0.4 * len(published)
        for text in sockets[0].sent:  # still only where the run is, nothing of the participant
            assert set(json.loads(text)["event"]) == {
                "session_id",
                "type",
                "at",
                "segment",
                "elapsed_s",
            }

    async def test_every_kiosk_sends_one_encoding_of_a_state(self):
        hub = Hub()
        sockets, connections = kiosk_connections(3, hub)
        hub.publish(channel(7), states(1, seed=1)[0])
        await sent(sockets, connections)
        texts = [s.sent[0] for s in sockets]
        assert all(t is texts[0] for t in texts)

    async def test_the_tablet_still_gets_every_state(self):
        hub = Hub()
        socket = Socket()
        tablet = Connection(socket)  # type: ignore[arg-type]
        hub.subscribe(channel(7), tablet)
        published = states(20, seed=2)
        for message in published:
            hub.publish(channel(7), message)
        await sent([socket], [tablet])
        assert [json.loads(t)["seq"] for t in socket.sent] == list(range(1, 21))

    async def test_a_kiosk_that_subscribes_again_gets_the_next_state_whatever_it_shows(self):
        hub = Hub()
        sockets, connections = kiosk_connections(1, hub)
        first, second, third = states(3, seed=4)
        hub.publish(channel(7), first)
        connections[0].hold(channel(7), after_seq=first["seq"], shape=kiosks.view)
        await connections[0].replay(channel(7), [])
        # the same whole seconds as the first, or not: the new subscription gets it
        hub.publish(channel(7), second)
        hub.publish(channel(7), third)
        await sent(sockets, connections)
        seqs = [json.loads(t)["seq"] for t in sockets[0].sent]
        assert seqs[:2] == [1, 2]
