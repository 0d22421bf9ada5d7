"""Bad input, generated: every REST route from the OpenAPI schema (schemathesis), and the
websocket with malformed, unknown, huge, deeply nested and wrongly-addressed messages
(Hypothesis). Both also send what databases and encoders choke on (issue 17): NUL, lone
surrogates, integers far past 64 bits, and bodies and frames over their limits. Bounded in
examples so that `make test` keeps its budget; the counts tried are printed for the note."""

from __future__ import annotations

import asyncio
import contextlib
import json
import re
import shutil
import sqlite3
from pathlib import Path
from typing import Any

import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from schemathesis.checks import not_a_server_error
from schemathesis.specs.openapi.checks import response_schema_conformance
from sqlalchemy import text
from websockets.exceptions import ConnectionClosedError
from websockets.sync.client import connect

from app.auth import tokens
from app.db import create_engine
from app.main import create_app
from app.realtime.protocol import MAX_MESSAGE_BYTES
from tests.conftest import TEST_SECRET, make_settings

ROUTE_EXAMPLES = 12
WS_EXAMPLES = 150

# What schemathesis' UTF-8 strings hardly ever hold: a NUL (PostgreSQL refuses it in text), a lone
# surrogate (no UTF-8 encoder takes it; JSON's "\ud800" escape carries it), integers past what
# any column stores (4000 digits: under Python's 4300-digit parsing limit), and bodies over the
# largest route limit (256 KiB, app/web/limits.py).
ODD_TEXT = ["\x00", "P\x00", "\ud800", "x\udfff", "\ud83d"]
HUGE_INTEGERS = [2**63, -(2**63) - 1, 10**40, 10**4000]
OVERSIZED = 300 * 1024


def _database(templates: dict[str, str], tmp_path: Path) -> tuple[str, str]:
    copy = tmp_path / "fuzz.db"
    shutil.copyfile(templates["sqlite"], copy)
    with sqlite3.connect(copy) as db:
        admin, key = db.execute(
            "select id, token_key from staff_account where role = 'admin'"
        ).fetchone()
    token = tokens.issue(staff_id=admin, role="admin", key=key, secret=TEST_SECRET, minutes=60)
    return f"sqlite+aiosqlite:///{copy}", token


async def _admin_token(url: str) -> str:
    engine = create_engine(url)
    async with engine.connect() as db:
        admin, key = (
            await db.execute(text("select id, token_key from staff_account where role = 'admin'"))
        ).one()
    await engine.dispose()
    return tokens.issue(staff_id=admin, role="admin", key=key, secret=TEST_SECRET, minutes=60)


def test_every_rest_route_fuzzed_from_the_schema(database_url: str, backend: str) -> None:
    """On both databases: PostgreSQL is the one that refuses NUL in text."""
    url, token = database_url, asyncio.run(_admin_token(database_url))
    app = create_app(make_settings(url))
    schema = schemathesis.openapi.from_asgi("/openapi.json", app)
    tried: dict[str, int] = {}
    oddities = {"text": 0, "integer": 0, "oversized": 0}
    for result in schema.get_all_operations():
        operation = result.ok()
        label = f"{operation.method.upper()} {operation.path}"
        tried[label] = 0
        fuzz(operation.as_strategy(), label, tried, token, oddities)
    cases = sum(tried.values())
    print(f"\nREST fuzzing ({backend}): {len(tried)} routes, {cases} cases, odd: {oddities}")
    assert len(tried) >= 25 and all(tried.values())
    assert all(count >= 5 for count in oddities.values()), oddities


ODDITIES = st.one_of(
    st.tuples(st.just("text"), st.sampled_from(ODD_TEXT)),
    st.tuples(st.just("integer"), st.sampled_from(HUGE_INTEGERS)),
    st.tuples(st.just("oversized"), st.just(OVERSIZED)),
)


def odd_case(case: schemathesis.Case, kind: str, value: Any) -> int:
    """Puts `value` into the case where a client could: 1 if it found a place, else 0.

    A lone surrogate goes only into JSON bodies: a URL or a form is UTF-8 on the wire, and the
    client cannot encode one (percent-encoded, Starlette decodes it to U+FFFD)."""
    body = case.body if isinstance(case.body, dict) else None
    json_body = body is not None and (case.media_type or "").endswith("json")
    if kind == "oversized":
        if case.media_type is None:
            return 0
        case.body = {"pad": "x" * value} if json_body or body is not None else "x" * value
        return 1
    places: list[dict[str, Any]] = [
        d for d in (case.query, case.path_parameters, body) if isinstance(d, dict) and d
    ]
    surrogate = kind == "text" and any(0xD800 <= ord(c) <= 0xDFFF for c in value)
    for place in places:
        if surrogate and not (json_body and place is body):
            continue
        for key, current in place.items():
            wanted = str if kind == "text" else int
            if isinstance(current, wanted) and not isinstance(current, bool):
                place[key] = current + value if kind == "text" else value
                return 1
    return 0


def fuzz(
    strategy: st.SearchStrategy[schemathesis.Case],
    label: str,
    tried: dict[str, int],
    token: str,
    oddities: dict[str, int],
) -> None:
    @given(case=strategy, oddity=st.none() | ODDITIES)
    @settings(
        max_examples=ROUTE_EXAMPLES,
        deadline=None,
        database=None,
        suppress_health_check=list(HealthCheck),
    )
    def check(case: schemathesis.Case, oddity: tuple[str, Any] | None) -> None:
        tried[label] += 1
        if oddity is not None:
            oddities[oddity[0]] += odd_case(case, *oddity)
        headers = {} if tried[label] % 4 == 0 else {"Authorization": f"Bearer {token}"}
        response = case.call(headers=headers)
        # No 5xx; what a documented status code carries matches its schema.
        case.validate_response(response, checks=[not_a_server_error, response_schema_conformance])

    check()


ODD = st.sampled_from(ODD_TEXT)
TEXT = st.one_of(st.text(max_size=20), ODD, st.tuples(st.text(max_size=5), ODD).map("".join))
INTEGERS = st.integers() | st.sampled_from(HUGE_INTEGERS)
JSON = st.recursive(
    st.none() | st.booleans() | INTEGERS | st.floats(allow_nan=True) | TEXT,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(TEXT, inner, max_size=4),
    max_leaves=20,
)
TYPES = st.sampled_from(
    [
        "auth",
        "ping",
        "session.start",
        "session.subscribe",
        "suggestion.answer",
        "action.initiate",
        "reading.submit",
        "pre.answer",
        "nonogram.move",
        "companion.rate",
        "robot.touch",
        "decision.undo",
        "no.such.command",
    ]
)
COMMANDS = st.fixed_dictionaries(
    {"id": st.one_of(INTEGERS, st.text(max_size=3), ODD, st.none()), "type": TYPES},
    optional={
        "session_id": st.one_of(st.integers(-5, 5), INTEGERS, st.text(max_size=3), ODD),
        "participant_id": st.one_of(st.integers(-5, 5), INTEGERS, st.none()),
        "token": TEXT,
        "kiosk": st.booleans(),
        "reading": JSON,
        "row": st.integers(-3, 40) | INTEGERS,
        "mark": TEXT,
        "rating": JSON,
    },
)
FRAMES = st.one_of(
    COMMANDS.map(json.dumps),
    JSON.map(json.dumps),
    st.text(max_size=200),  # not JSON at all, mostly
    st.integers(20, 40).map(
        lambda depth: '{"id": 1, "type": "ping", "x": ' + "[" * depth + "]" * depth + "}"
    ),
    st.just('{"id": 1, "type": "ping", "pad": "' + "x" * 65_000 + '"}'),  # just under 64 KiB
    st.just('{"id": 1, "type": "ping", "pad": "' + "x" * 70_000 + '"}'),  # over: closed
    st.sampled_from(ODD_TEXT).map(lambda odd: json.dumps({"id": 1, "type": odd})),
)


ODD_IN_FRAME = re.compile(r"\x00|\\u0000|\\ud[89a-f]", re.IGNORECASE)  # raw or escaped
HUGE_IN_FRAME = re.compile(r"\d{19}")  # 2**63 has 19 digits


def test_the_websocket_answers_every_bad_frame_and_carries_on(
    templates: dict[str, str], tmp_path: Path
) -> None:
    from tests.test_crash import start

    url, _ = _database(templates, tmp_path)
    server, base = start(url)

    ws_url = base.replace("http", "ws") + "/ws"
    sent = {"frames": 0, "errors": 0, "results": 0, "closed_too_big": 0, "odd": 0, "huge": 0}
    sockets = contextlib.ExitStack()  # websockets 17 wants each connection in a `with`
    socket = {"ws": sockets.enter_context(connect(ws_url, max_size=2**22))}
    try:

        @given(frame=FRAMES)
        @settings(
            max_examples=WS_EXAMPLES,
            deadline=None,
            database=None,
            suppress_health_check=list(HealthCheck),
        )
        def exchange(frame: str) -> None:
            socket["ws"].send(frame)
            sent["frames"] += 1
            sent["odd"] += ODD_IN_FRAME.search(frame) is not None
            sent["huge"] += HUGE_IN_FRAME.search(frame) is not None
            if len(frame.encode()) > MAX_MESSAGE_BYTES:  # uvicorn's ws_max_size: closed, 1009
                with pytest.raises(ConnectionClosedError) as closed:
                    socket["ws"].recv(timeout=5)
                assert closed.value.rcvd is not None and closed.value.rcvd.code == 1009
                sent["closed_too_big"] += 1
                socket["ws"] = sockets.enter_context(connect(ws_url, max_size=2**22))
                return
            answer = json.loads(socket["ws"].recv(timeout=5))
            assert answer["type"] in ("result", "error"), answer
            if answer["type"] == "error":
                sent["errors"] += 1
                assert set(answer["error"]) == {"code", "message"}
            else:
                sent["results"] += 1

        exchange()
        ws = socket["ws"]
        ws.send(json.dumps({"id": 9, "type": "ping"}))  # the same connection still works
        assert json.loads(ws.recv(timeout=5))["result"] == {"pong": True}
        sockets.close()
        with connect(ws_url) as fresh:  # and the server serves others
            fresh.send(json.dumps({"id": 1, "type": "ping"}))
            assert json.loads(fresh.recv(timeout=5))["result"] == {"pong": True}
        assert server.poll() is None
    finally:
        server.terminate()
        server.wait(timeout=30)
    print(f"\nwebsocket fuzzing: {sent}")
    assert sent["frames"] >= 50
    assert sent["odd"] >= 5 and sent["huge"] >= 5 and sent["closed_too_big"] >= 1, sent
