"""Issue 31, the live loop's share of its own turns: requests let in a few per turn of the loop
(app/web/turns.py), no request dependency run in FastAPI's thread pool, and replayed events
spliced from their stored text equal to the events as the websocket pushes them live."""

from __future__ import annotations

import asyncio
import inspect
import json
from datetime import UTC, datetime
from typing import Any

import pytest
from fastapi.dependencies.models import Dependant
from fastapi.routing import APIRoute

from app.main import create_app
from app.sessions.log import wire, wire_logged
from app.web.turns import Turns
from tests.conftest import make_settings


class TestTurns:
    async def test_a_burst_goes_in_per_turn_with_a_timer_between(self) -> None:
        # 10 requests at once, 4 a turn: the first 4 at once, then 4 and 2 at the next turns;
        # a live session's step that became ready meanwhile (call_soon from the first turn)
        # runs before the next 4 go in.
        turns = Turns(per_turn=4)
        order: list[str] = []

        async def request(n: int) -> None:
            await turns.take()
            order.append(f"r{n}")

        tasks = [asyncio.create_task(request(n)) for n in range(10)]
        await asyncio.sleep(0)  # every task has run up to its take()
        asyncio.get_running_loop().call_soon(order.append, "tick")
        await asyncio.gather(*tasks)
        assert order[:4] == ["r0", "r1", "r2", "r3"]
        assert order.index("tick") < order.index("r4")
        assert sorted(order[order.index("tick") + 1 :]) == [f"r{n}" for n in range(4, 10)]

    async def test_a_place_given_up_goes_to_the_next(self) -> None:
        turns = Turns(per_turn=1)
        tasks = [asyncio.create_task(turns.take()) for _ in range(4)]
        await asyncio.sleep(0)  # the first took this turn's place; the others wait
        assert [t.done() for t in tasks] == [True, False, False, False]
        tasks[1].cancel()  # its client went away
        await asyncio.wait_for(asyncio.gather(tasks[2], tasks[3]), timeout=1.0)
        assert tasks[1].cancelled()

    async def test_no_request_waits_when_there_is_room(self) -> None:
        turns = Turns(per_turn=4)
        for _ in range(4):
            await turns.take()  # returns without suspending: no turn is lost
        assert turns._left == 0


def _routes(routes: list[Any]) -> list[APIRoute]:
    found: list[APIRoute] = []
    for route in routes:
        inner = getattr(route, "original_router", None)  # an included router
        if inner is not None:
            found += _routes(inner.routes)
        elif isinstance(route, APIRoute):
            found.append(route)
    return found


def _awaited(call: Any) -> bool:
    """Whether FastAPI awaits `call` on the loop (else: its thread pool, a class included)."""
    on_loop = (inspect.iscoroutinefunction, inspect.isasyncgenfunction)
    if any(test(call) for test in on_loop):
        return True
    method = None if inspect.isclass(call) else getattr(call, "__call__", None)  # noqa: B004
    return method is not None and any(test(method) for test in on_loop)


def _plain(dependant: Dependant) -> list[str]:
    """The dependencies FastAPI would run in its thread pool."""
    plain = []
    for sub in dependant.dependencies:
        if sub.call is not None and not _awaited(sub.call):
            plain.append(getattr(sub.call, "__qualname__", repr(sub.call)))
        plain += _plain(sub)
    return plain


def test_no_request_dependency_runs_in_the_thread_pool(tmp_path: Any) -> None:
    # Each one was a hop to a thread and back per request, taking the GIL from the live loop:
    # 100 sign-ins at once made 300 of them.
    app = create_app(make_settings(f"sqlite+aiosqlite:///{tmp_path / 'x.db'}"))
    routes = _routes(app.routes)
    assert len(routes) > 40  # the walk found the API
    plain = {f"{r.path}: {name}" for r in routes for name in _plain(r.dependant)}
    assert plain == set()
    handlers = {r.path for r in routes if not _awaited(r.endpoint)}
    assert handlers == set()


AT = datetime(2026, 1, 5, 9, 0, 1, 500000, tzinfo=UTC)


@pytest.mark.parametrize(
    "payload",
    [
        {},
        {"bpm": 141.5},
        {"features": {"speed": 0.5, "hr": [1, 2]}, "segment": "run", "said": 'é "quoted"\u2028'},
        {"type": "a payload's own type"},  # later keys win, as in the dict `wire` builds
    ],
)
def test_a_replayed_event_spliced_from_its_stored_text_is_the_pushed_one(
    payload: dict[str, Any],
) -> None:
    pushed = wire(session_id=3, seq=7, at=AT, type="state", payload=payload)
    stored = json.dumps(payload)  # as the JSON column stores it (", " and ": ")
    spliced = wire_logged(session_id=3, seq=7, at=AT, type="state", payload=stored)
    assert json.loads(spliced.text) == json.loads(pushed.text)
    assert (spliced["type"], spliced["seq"]) == ("event", 7)  # what a connection reads of it


class _Replaying:
    """A socket's side of a replay: which turn of the loop each chunk was queued in."""

    def __init__(self, turn: list[int]) -> None:
        self.turn = turn
        self.queued: list[tuple[int, list[Any], bool]] = []

    async def replay(self, name: str, messages: list[Any], *, more: bool, shaped: bool) -> None:
        self.queued.append((self.turn[0], messages, more))


async def test_replays_together_queue_at_most_their_chunks_per_turn() -> None:
    # Issue 31, row 5: 20 replays each queueing 500 events in one go filled every turn of the
    # loop with their sends. Two replays of 40 events, chunks of 16, 2 chunks a turn between
    # them: 3 chunks each (16, 16, 8), 6 chunks in all, so at least 3 turns, never 3 in one;
    # the held live events follow only each replay's last chunk (`more` False there alone).
    from types import SimpleNamespace

    from app.sessions import commands

    turn = [0]

    async def turning() -> None:
        while True:
            await asyncio.sleep(0)
            turn[0] += 1

    ticking = asyncio.create_task(turning())
    state = commands.AppState(SimpleNamespace(state=SimpleNamespace()))
    sockets = [_Replaying(turn), _Replaying(turn)]
    pages = [
        [
            (lambda first=first: list(range(first, min(first + 16, 40))))
            for first in range(0, 40, commands.REPLAY_CHUNK)
        ]
        for _ in sockets
    ]
    await asyncio.gather(
        *(
            commands._queued(state, socket, "session:1", page, more=False)  # type: ignore[arg-type]
            for socket, page in zip(sockets, pages, strict=True)
        )
    )
    ticking.cancel()
    assert commands.REPLAY_CHUNK == 16 and commands.CHUNKS_PER_TURN == 2
    for socket in sockets:
        assert [len(m) for _, m, _ in socket.queued] == [16, 16, 8]
        assert [more for _, _, more in socket.queued] == [True, True, False]
        assert [x for _, m, _ in socket.queued for x in m] == list(range(40))
    per_turn: dict[int, int] = {}
    for socket in sockets:
        for at, _, _ in socket.queued:
            per_turn[at] = per_turn.get(at, 0) + 1
    assert max(per_turn.values()) <= 2 and len(per_turn) >= 3


async def test_a_replay_with_nothing_to_send_still_lets_the_held_events_go() -> None:
    from types import SimpleNamespace

    from app.sessions import commands

    state = commands.AppState(SimpleNamespace(state=SimpleNamespace()))
    socket = _Replaying([0])
    await commands._queued(state, socket, "session:1", [], more=False)  # type: ignore[arg-type]
    assert socket.queued == [(0, [], False)]
