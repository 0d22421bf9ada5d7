"""GET /api/protocol.json agrees with the command registry, validates real commands, and every
registered command is written down in docs/protocol.md."""

from __future__ import annotations

import json
import re

import httpx
import jsonschema_rs
import pytest
import websockets

from app.auth.models import Role
from app.main import register_commands
from app.realtime.endpoints import registry
from app.realtime.protocol import Registry
from app.realtime.schema import document
from app.settings import ROOT
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant


@pytest.fixture
async def served(client) -> dict:
    answer = await client.get("/api/protocol.json")  # no sign-in: documentation is public
    assert answer.status_code == 200
    return answer.json()


@pytest.mark.parametrize("backend", ["sqlite"])  # the document reads no database
async def test_the_document_lists_every_registered_command_with_its_roles(served):
    registered = registry.registered()
    described = {
        name.removeprefix("command:"): spec
        for name, spec in served["$defs"].items()
        if name.startswith("command:")
    }
    assert set(described) == set(registered)
    # the shared commands, the tutor's and the companion's are all registered
    assert {"auth", "ping", "session.start", "nonogram.move", "companion.rate"} <= set(described)
    for name, spec in described.items():
        roles = registered[name].roles
        assert spec["x-roles"] == (None if roles is None else sorted(roles)), name
        assert spec["allOf"][1] == {"properties": {"type": {"const": name}}}
        model = registered[name].schema
        target = spec["allOf"][0]["$ref"].removeprefix("#/$defs/")
        fields = served["$defs"][target]["properties"]
        assert set(fields) == set(model.model_fields), name
    assert served["oneOf"] == [{"$ref": f"#/$defs/command:{n}"} for n in sorted(registered)]
    assert served == document(registry)


@pytest.mark.parametrize("backend", ["sqlite"])
async def test_the_schema_accepts_what_the_registry_accepts_and_refuses_what_it_refuses(served):
    validator = jsonschema_rs.validator_for(served)
    good = [
        {"id": 1, "type": "ping"},
        {"id": 2, "type": "session.subscribe", "session_id": 4, "after_seq": 10},
        {
            "id": 3,
            "type": "suggestion.answer",
            "session_id": 4,
            "suggestion_id": "4-1",
            "answer": "not_now",
        },
        {
            "id": 4,
            "type": "reading.submit",
            "session_id": 4,
            "reading": {"kind": "speed", "value": 6, "unit": "mph"},
        },
    ]
    bad = [
        {"id": 5, "type": "session.subscribe"},  # no session_id
        {
            "id": 6,
            "type": "suggestion.answer",
            "session_id": 4,
            "suggestion_id": "4-1",
            "answer": "maybe",
        },
        {"id": 7, "type": "reading.submit", "session_id": 4, "reading": {"kind": "blood"}},
        {"id": 8, "type": "no.such.command"},
        {  # Table II has no such style (the server: unknown_action)
            "id": 9,
            "type": "suggestion.answer",
            "session_id": 4,
            "suggestion_id": "4-1",
            "answer": "accept",
            "style": "bold",
        },
        {"type": "ping"},  # no id
    ]
    for message in good:
        assert validator.is_valid(message), message
        registry.registered()[message["type"]].schema.model_validate(message)
    for message in bad:
        assert not validator.is_valid(message), message


def test_every_registered_command_is_written_down_in_protocol_md():
    fresh = Registry()
    register_commands(fresh)
    assert set(fresh.registered()) == set(registry.registered()) or not registry.registered()
    text = (ROOT / "docs" / "protocol.md").read_text()
    written = set(re.findall(r"`([a-z_]+(?:\.[a-z_]+)*)`", text))
    missing = sorted(set(fresh.registered()) - written)
    assert len(fresh.registered()) > 20  # every part's commands, not an empty registry
    assert missing == []


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_the_schema_and_the_server_refuse_the_same_ids_styles_and_pairings(
    database_url: str,
):
    """Issue 34, item 5: what /api/protocol.json lets through, the server takes in (it may
    still answer `not_found` for a session that is not live); what it refuses, the server
    refuses as malformed (`invalid_format`) or outside Table II (`unknown_action`)."""
    top = 2**53
    messages = [
        ({"id": -1, "type": "ping"}, False),
        ({"id": top, "type": "ping"}, False),
        ({"id": top - 1, "type": "ping"}, True),
        ({"id": 0, "type": "ping"}, True),
        ({"id": 1, "type": "session.subscribe", "session_id": 0}, False),
        ({"id": 1, "type": "session.subscribe", "session_id": 2**31}, False),
        ({"id": 1, "type": "session.subscribe", "session_id": 5, "after_seq": 2**31}, False),
        *(
            ({"id": 2, "type": "action.initiate", "session_id": LIVE, **pair}, ok)
            for pair, ok in [
                ({"action_type": "reward", "style": "positive"}, True),
                ({"action_type": "reward", "style": "bold"}, False),  # no such style
                ({"action_type": "dance", "style": "positive"}, False),  # no such type
                ({"action_type": "social", "style": "neutral"}, False),  # a "-" in Table II
                ({"action_type": "reward", "style": "challenging"}, False),
                ({"action_type": "back_off", "style": "neutral"}, True),
            ]
        ),
    ]
    async with running_server(database_url) as server:
        schema = (await _get(server.url, "/api/protocol.json")).json()
        validator = jsonschema_rs.validator_for(schema)
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        async with server.client(token=token) as tablet:
            live = (await tablet.call("session.start", participant_id=pid))["session_id"]
        await server.advance(2.0)  # past the first state: initiating is open
        async with websockets.connect(server.url.replace("http", "ws") + "/ws") as socket:
            await socket.send(json.dumps({"id": 0, "type": "auth", "token": token}))
            assert json.loads(await socket.recv())["success"] is True
            for message, ok in messages:
                if message.get("session_id") == LIVE:
                    message = {**message, "session_id": live}
                assert validator.is_valid(message) is ok, message
                await socket.send(json.dumps(message))
                answer = json.loads(await socket.recv())
                refused = answer["type"] == "error" and answer["error"]["code"] in (
                    "invalid_format",
                    "unknown_action",
                )
                assert refused is not ok, (message, answer)
    assert "kiosk" in schema["x-role-rules"] and "null" in schema["x-role-rules"]


LIVE = -7  # stands for the live session's id


async def _get(url: str, path: str) -> httpx.Response:
    async with httpx.AsyncClient(base_url=url) as http:
        return await http.get(path)
