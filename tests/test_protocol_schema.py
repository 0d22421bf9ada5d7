"""GET /api/protocol.json agrees with the command registry, validates real commands, and every
registered command is written down in docs/protocol.md."""

from __future__ import annotations

import re

import jsonschema_rs
import pytest

from app.main import register_commands
from app.realtime.endpoints import registry
from app.realtime.protocol import Registry
from app.realtime.schema import document
from app.settings import ROOT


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
