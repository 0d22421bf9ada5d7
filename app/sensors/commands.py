"""`reading.submit`: a device's reading over the websocket, or one the instructor types in from
the treadmill's display; the REST twin is `POST /api/sessions/{id}/readings` (endpoints.py)."""

from __future__ import annotations

from typing import Any

from app.kit.ids import Id
from app.kit.roles import SENSOR, TEACHERS, DeviceKind, DeviceRole
from app.realtime.protocol import Command, CommandError, Commands, Context, Registry
from app.sensors import binding
from app.sensors.readings import ReadingIn
from app.sensors.sinks import READING_SINKS, ReadingSink

commands = Commands()


def register(registry: Registry) -> None:
    """Add these commands to the app's registry."""
    commands.register(registry)


def _sink(context: Context, session_id: int) -> ReadingSink:
    found = context.state[READING_SINKS](session_id)
    if found is None:  # not_found: another process may run it (the registry relays it there)
        raise CommandError("not_found", f"no live session {session_id}")
    return found


class SubmitReading(Command):
    session_id: Id
    reading: ReadingIn


@commands.command("reading.submit", SubmitReading, roles=SENSOR | TEACHERS)
async def submit_reading(context: Context, command: SubmitReading) -> dict[str, Any]:
    """A device's reading, or one the instructor types in from the treadmill's display."""
    sink = _sink(context, command.session_id)
    connection = context.connection
    if connection.role == DeviceRole.SENSOR and connection.device_id is not None:
        refused = binding.refusal(
            context.app,
            device_id=connection.device_id,
            role=DeviceKind.SENSOR,
            session_id=command.session_id,
        )
        if refused is not None:
            raise CommandError("forbidden", refused)
    values = sink.submit(command.reading)  # a ReadingRejected is answered with its code
    return {"accepted": command.reading.kind, "values": values}
