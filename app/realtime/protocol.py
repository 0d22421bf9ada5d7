"""The websocket envelope (after Home Assistant's websocket API) and the command registry.

Client: `{"id": n, "type": "...", ...}`. Server: `{"id": n, "type": "result", "success": true,
"result": ...}` or `{"id": n, "type": "error", "error": {"code": ..., "message": ...}}`; and
pushes `{"type": "event", "seq": k, "event": {...}}`.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Awaitable, Callable, Mapping
from collections.abc import Set as AbstractSet
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, cast

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from app.kit.errors import DomainError
from app.kit.state import AppState
from app.realtime.connection import Connection
from app.realtime.keys import HUB
from app.realtime.redis_hub import RedisHub

log = logging.getLogger("insitu.realtime")
MAX_MESSAGE_BYTES = 64 * 1024
MAX_DEPTH = 16
# Ids are integers in [0, 2^53): a browser's JSON numbers are doubles, exact only below 2^53.
MAX_ID = 2**53


class Command(BaseModel):
    model_config = ConfigDict(extra="forbid")

    id: int = Field(ge=0, lt=MAX_ID)  # the range the envelope check holds it to
    type: str


class CommandError(DomainError):
    """A command refused with a code the client can act on."""


@dataclass
class Context:
    connection: Connection
    app: Any  # the FastAPI app; handlers read what they need through `state`

    @property
    def state(self) -> AppState:
        """The app's shared objects, by typed key (app/kit/state.py)."""
        return AppState(self.app)


Handler = Callable[[Context, Any], Awaitable[Any]]
# Runs before every command that needs a role: re-checks that the connection's authority still
# holds (app/auth/principals.py); raises CommandError, or closes the connection, when it does not.
Guard = Callable[[Context], Awaitable[None]]


@dataclass(frozen=True)
class Registered:
    handler: Handler
    schema: type[Command]
    roles: frozenset[str] | None  # None: anyone, even before auth


class Commands:
    """One part's websocket commands, gathered by decorator where they are written and added to
    the app's registry by the part's own `register(registry)`, which the app calls at start."""

    def __init__(self) -> None:
        self._gathered: list[tuple[str, type[Command], AbstractSet[str] | None, Handler]] = []

    def command(
        self, type_: str, schema: type[Command], *, roles: AbstractSet[str] | None
    ) -> Callable[[Handler], Handler]:
        def gather(handler: Handler) -> Handler:
            self._gathered.append((type_, schema, roles, handler))
            return handler

        return gather

    def register(self, registry: Registry) -> None:
        """Add them all (again: the same handlers, so an app made twice is the same)."""
        for type_, schema, roles, handler in self._gathered:
            registry.command(type_, schema, roles=roles)(handler)


class Registry:
    def __init__(self) -> None:
        self._commands: dict[str, Registered] = {}
        self.guard: Guard | None = None

    def command(
        self, type_: str, schema: type[Command], *, roles: AbstractSet[str] | None
    ) -> Callable[[Handler], Handler]:
        def register(handler: Handler) -> Handler:
            self._commands[type_] = Registered(
                handler, schema, None if roles is None else frozenset(roles)
            )
            return handler

        return register

    def registered(self) -> Mapping[str, Registered]:
        """Every command by type, read-only (for the machine-readable protocol)."""
        return MappingProxyType(self._commands)

    async def dispatch(self, context: Context, raw: str) -> None:
        """Parse, check and run one client message; answer with a result or an error."""
        connection = context.connection
        message_id: Any = None
        data: dict[str, Any] = {}
        try:
            data = _parse(raw)
            message_id = data.get("id")
            if not _valid_id(message_id):
                message_id = None
                raise CommandError(
                    "invalid_format", f"every command needs an integer 'id' in [0, {MAX_ID})"
                )
            registered = self._commands.get(str(data.get("type")))
            if registered is None:
                raise CommandError("unknown_command", f"unknown command type {data.get('type')!r}")
            if registered.roles is not None:
                if connection.role is None:
                    raise CommandError("unauthorized", "authenticate first: send an 'auth' command")
                if self.guard is not None:
                    await self.guard(context)
                if connection.role not in registered.roles:
                    raise CommandError(
                        "forbidden", f"{data['type']} is not for the {connection.role} role"
                    )
            try:
                command = registered.schema.model_validate(data)
            except ValidationError as error:
                first = error.errors()[0]
                where = ".".join(str(p) for p in first["loc"])
                raise CommandError("invalid_format", f"{where}: {first['msg']}") from error
            result = await registered.handler(context, command)
        except DomainError as error:  # any part's refusal: its code and message, as they are
            hub = context.state[HUB]
            if (
                error.code == "not_found"
                and isinstance(hub, RedisHub)
                and "session_id" in data
                and not isinstance(connection, RelayConnection)
                and not hub.live_here(data["session_id"])
            ):
                # Not live here: another server process may run it (a Redis hub carries the
                # command to it and its answer back, exactly once).
                answer = await hub.relay(data, role=connection.role, staff_id=connection.staff_id)
                connection.send({**answer, "id": message_id})
                return
            connection.send(_error(message_id, error.code, str(error)))
            return
        except Exception:  # a bug must cost one answer, never the connection or the session
            budget = connection.log_budget
            if budget.allow():  # the type only: the frame may hold personal data
                log.exception(
                    "command %r failed (%d similar failures not logged on this connection)",
                    str(data.get("type"))[:64],
                    budget.suppressed,
                )
            connection.send(_error(message_id, "internal_error", "the server could not do this"))
            return
        connection.send({"id": message_id, "type": "result", "success": True, "result": result})

    async def run_for(
        self, app: Any, data: dict[str, Any], *, role: str | None, staff_id: int | None
    ) -> dict[str, Any]:
        """Run a command relayed from another process as its client would have, and its answer
        (a session that ended meanwhile is `not_found` from here: the real outcome)."""
        relayed = RelayConnection(role=role, staff_id=staff_id)
        await self.dispatch(Context(relayed, app), json.dumps(data))
        return relayed.sent[-1]  # dispatch answers every command once, last


class RelayConnection(Connection):
    """Stands for a client connected to another server process: keeps the answer to send back."""

    def __init__(self, *, role: str | None, staff_id: int | None) -> None:
        super().__init__(cast(Any, None))
        self.role, self.staff_id = role, staff_id
        self.sent: list[dict[str, Any]] = []

    def send(self, message: dict[str, Any]) -> None:
        self.sent.append(message)


def _depth(value: Any, level: int = 0) -> int:
    if level > MAX_DEPTH:
        return level
    if isinstance(value, dict):
        return max((_depth(v, level + 1) for v in value.values()), default=level + 1)
    if isinstance(value, list):
        return max((_depth(v, level + 1) for v in value), default=level + 1)
    return level


def _parse(raw: str) -> dict[str, Any]:
    # A character is at most 4 bytes of UTF-8: most frames need no encoding to be measured.
    if len(raw) * 4 > MAX_MESSAGE_BYTES and len(raw.encode()) > MAX_MESSAGE_BYTES:
        raise CommandError("too_large", f"messages are limited to {MAX_MESSAGE_BYTES} bytes")
    try:
        data = json.loads(raw)
    except (ValueError, RecursionError) as error:  # ValueError: ints past 4300 digits, too
        raise CommandError("invalid_json", f"not JSON: {str(error)[:200]}") from error
    if not isinstance(data, dict):
        raise CommandError("invalid_format", "a command is a JSON object")
    # JSON nests no deeper than it has brackets: a frame with few (every command the clients
    # send) needs no walk (issue 35: the walk was 2% of the loop at 100 sessions).
    brackets = raw.count("{") + raw.count("[")
    if brackets > MAX_DEPTH and _depth(data) > MAX_DEPTH:
        raise CommandError("invalid_format", f"nested deeper than {MAX_DEPTH} levels")
    return data


def _valid_id(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and 0 <= value < MAX_ID


def _error(message_id: Any, code: str, message: str) -> dict[str, Any]:
    safe_id = message_id if _valid_id(message_id) else None
    return {"id": safe_id, "type": "error", "error": {"code": code, "message": message}}
