"""GET /api/protocol.json: the websocket protocol as JSON Schema, made from the registry.

The root schema validates any client command: `oneOf` the registered commands, each its
Pydantic model's schema with `type` fixed to the command's name, and `x-roles` the roles it is
for (null: anyone, even before auth), and `x-role-rules` what each role may do beyond a
command's shape. Ids are bounded as the server bounds them (a command's `id` in [0, 2^53),
database ids in [1, 2^31 - 1]), and the coach's styles and action types are Table II's, with
its pairings for `action.initiate`. `x-server-messages` holds the shapes the server sends
(result, error, event, alert, virtual robot command). Event payloads are not declared as models
in the code; their fields are in docs/protocol.md's Events tables, and `event.type` is a string.
"""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter
from pydantic.json_schema import models_json_schema

from app import __version__
from app.realtime.endpoints import registry
from app.realtime.protocol import Registry

router = APIRouter(tags=["realtime"])
DEFS = "#/$defs/"
_ID = {"type": ["integer", "null"]}
SERVER_MESSAGES: dict[str, dict[str, Any]] = {
    "result": {
        "type": "object",
        "required": ["id", "type", "success", "result"],
        "properties": {
            "id": {"type": "integer"},
            "type": {"const": "result"},
            "success": {"const": True},
            "result": {},
        },
    },
    "error": {
        "type": "object",
        "required": ["id", "type", "error"],
        "properties": {
            "id": _ID,
            "type": {"const": "error"},
            "error": {
                "type": "object",
                "required": ["code", "message"],
                "properties": {"code": {"type": "string"}, "message": {"type": "string"}},
            },
        },
    },
    "event": {
        "type": "object",
        "required": ["type", "seq", "event"],
        "properties": {
            "type": {"const": "event"},
            "seq": {"type": "integer", "minimum": 1},
            "event": {
                "type": "object",
                "required": ["session_id", "type", "at"],
                "properties": {
                    "session_id": {"type": "integer"},
                    "type": {"type": "string"},
                    "at": {"type": "string", "format": "date-time"},
                },
            },
        },
    },
    "alert": {
        "type": "object",
        "required": ["type", "alert", "session_id"],
        "properties": {
            "type": {"const": "alert"},
            "alert": {"enum": ["session_stalled", "session_recovered"]},
            "session_id": {"type": "integer"},
            "lag_s": {"type": "number"},
        },
    },
    "robot": {
        "type": "object",
        "required": ["type", "session_id", "command", "argument"],
        "properties": {
            "type": {"const": "robot"},
            "session_id": {"type": "integer"},
            "command": {"enum": ["say", "animate", "lean", "eye_colour"]},
            "argument": {"type": "string"},
        },
    },
}


# What each role of `x-roles` may do beyond the command's shape; the server holds every command
# to these (docs/protocol.md, "Authenticating" and "Kiosks keep to the study").
ROLE_RULES: dict[str, str] = {
    "null": "anyone, before `auth` too: only `auth` and `ping`; every other command before "
    "`auth` answers `unauthorized`",
    "instructor": "any live session: starts, answers, initiates, switches mode, stops",
    "admin": "what an instructor may, and the accounts and devices (over HTTP)",
    "researcher": "watches: lists and subscribes to any session, steers none (`forbidden`)",
    "kiosk": "starts a session without `condition`, `week` or `run` (`forbidden`: the study's "
    "schedule decides); watches any session; answers (`pre.answer`, `nonogram.*`, "
    "`companion.*`) only in its own session, the one it started or first subscribed to",
    "robot": "the virtual robot page: receives `robot` messages; a robot's own touch",
    "device": "a sensor process: readings only for the session its device serves",
}


def document(registry: Registry) -> dict[str, Any]:
    """The protocol of the commands registered now."""
    commands = dict(sorted(registry.registered().items()))
    models = list({id(r.schema): r.schema for r in commands.values()}.values())
    refs, shared = models_json_schema(
        [(model, "validation") for model in models], ref_template=DEFS + "{model}"
    )
    defs: dict[str, Any] = dict(shared.get("$defs", {}))
    one_of = []
    for name, registered in commands.items():
        ref = refs[(registered.schema, "validation")]["$ref"]
        defs[f"command:{name}"] = {
            "allOf": [{"$ref": ref}, {"properties": {"type": {"const": name}}}],
            "x-roles": None if registered.roles is None else sorted(registered.roles),
            "description": (registered.handler.__doc__ or "").strip(),
        }
        one_of.append({"$ref": f"{DEFS}command:{name}"})
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "/api/protocol.json",
        "title": f"insitu websocket protocol {__version__} (docs/protocol.md)",
        "description": "A client command; the server's messages are in x-server-messages.",
        "oneOf": one_of,
        "$defs": defs,
        "x-server-messages": SERVER_MESSAGES,
        "x-role-rules": ROLE_RULES,
    }


@router.get("/api/protocol.json")
async def protocol() -> dict[str, Any]:
    """The websocket commands and server messages as JSON Schema (public, as /openapi.json)."""
    return document(registry)
