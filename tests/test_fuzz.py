"""Bad input, generated: every REST route from the OpenAPI schema (schemathesis), and the
websocket with malformed, unknown, huge, deeply nested and wrongly-addressed messages
(Hypothesis). Bounded in examples so that `make test` keeps its budget; the counts tried are
printed for the note."""

from __future__ import annotations

import json
import shutil
import sqlite3
from pathlib import Path

import schemathesis
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from schemathesis.checks import not_a_server_error
from schemathesis.specs.openapi.checks import response_schema_conformance

from app.auth import tokens
from app.main import create_app
from tests.conftest import TEST_SECRET, make_settings

ROUTE_EXAMPLES = 12
WS_EXAMPLES = 150


def _database(templates: dict[str, str], tmp_path: Path) -> tuple[str, str]:
    copy = tmp_path / "fuzz.db"
    shutil.copyfile(templates["sqlite"], copy)
    with sqlite3.connect(copy) as db:
        admin, key = db.execute(
            "select id, token_key from staff_account where role = 'admin'"
        ).fetchone()
    token = tokens.issue(staff_id=admin, role="admin", key=key, secret=TEST_SECRET, minutes=60)
    return f"sqlite+aiosqlite:///{copy}", token


def test_every_rest_route_fuzzed_from_the_schema(templates: dict[str, str], tmp_path: Path) -> None:
    url, token = _database(templates, tmp_path)
    app = create_app(make_settings(url))
    schema = schemathesis.openapi.from_asgi("/openapi.json", app)
    tried: dict[str, int] = {}
    for result in schema.get_all_operations():
        operation = result.ok()
        label = f"{operation.method.upper()} {operation.path}"
        tried[label] = 0
        fuzz(operation.as_strategy(), label, tried, token)
    print(f"\nREST fuzzing: {len(tried)} routes, {sum(tried.values())} cases")
    assert len(tried) >= 25 and all(tried.values())


def fuzz(
    strategy: st.SearchStrategy[schemathesis.Case], label: str, tried: dict[str, int], token: str
) -> None:
    @given(case=strategy)
    @settings(
        max_examples=ROUTE_EXAMPLES,
        deadline=None,
        database=None,
        suppress_health_check=list(HealthCheck),
    )
    def check(case: schemathesis.Case) -> None:
        tried[label] += 1
        headers = {} if tried[label] % 4 == 0 else {"Authorization": f"Bearer {token}"}
        response = case.call(headers=headers)
        # No 5xx; what a documented status code carries matches its schema.
        case.validate_response(response, checks=[not_a_server_error, response_schema_conformance])

    check()


JSON = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=True) | st.text(max_size=20),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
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
    {"id": st.one_of(st.integers(), st.text(max_size=3), st.none()), "type": TYPES},
    optional={
        "session_id": st.one_of(st.integers(-5, 5), st.text(max_size=3)),
        "participant_id": st.one_of(st.integers(-5, 5), st.none()),
        "token": st.text(max_size=40),
        "kiosk": st.booleans(),
        "reading": JSON,
        "row": st.integers(-3, 40),
        "mark": st.text(max_size=6),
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
    st.just('{"id": 1, "type": "ping", "pad": "' + "x" * 70_000 + '"}'),  # over 64 KiB
)


def test_the_websocket_answers_every_bad_frame_and_carries_on(
    templates: dict[str, str], tmp_path: Path
) -> None:
    from tests.test_crash import start

    url, _ = _database(templates, tmp_path)
    server, base = start(url)
    from websockets.sync.client import connect

    ws_url = base.replace("http", "ws") + "/ws"
    sent = {"frames": 0, "errors": 0, "results": 0}
    try:
        with connect(ws_url, max_size=2**22) as ws:

            @given(frame=FRAMES)
            @settings(
                max_examples=WS_EXAMPLES,
                deadline=None,
                database=None,
                suppress_health_check=list(HealthCheck),
            )
            def exchange(frame: str) -> None:
                ws.send(frame)
                sent["frames"] += 1
                answer = json.loads(ws.recv(timeout=5))
                assert answer["type"] in ("result", "error"), answer
                if answer["type"] == "error":
                    sent["errors"] += 1
                    assert set(answer["error"]) == {"code", "message"}
                else:
                    sent["results"] += 1

            exchange()
            ws.send(json.dumps({"id": 9, "type": "ping"}))  # the same connection still works
            assert json.loads(ws.recv(timeout=5))["result"] == {"pong": True}
        with connect(ws_url) as fresh:  # and the server serves others
            fresh.send(json.dumps({"id": 1, "type": "ping"}))
            assert json.loads(fresh.recv(timeout=5))["result"] == {"pong": True}
        assert server.poll() is None
    finally:
        server.terminate()
        server.wait(timeout=30)
    print(f"\nwebsocket fuzzing: {sent}")
    assert sent["frames"] >= 50
