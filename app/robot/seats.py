"""Which robot speaks for a live session: a robot touches only the session it acts out.

A session's robot is the first robot socket to subscribe to that session's commands
(`robot.subscribe` with its `session_id`): a paired robot by its device, so it keeps the
session when it reconnects; an unpaired development robot page (`robot: true`) by its
connection, so the seat is free again once that socket has gone. A page that acts out every
session (`robot.subscribe` without one) watches them all and speaks for none. Before this, any
robot socket's `robot.touch` paused any companion session (issue 31). Seats are the kiosks'
(app/sessions/kiosks.py), in a table of their own.
"""

from __future__ import annotations

from app.kit.roles import DeviceRole
from app.kit.state import AppState, HasState, Key
from app.realtime.protocol import CommandError, Context
from app.realtime.seats import Seats

SEATS: Key[Seats] = Key("robot_seats")


def seats(app: HasState) -> Seats:
    return AppState(app).setdefault(SEATS, Seats)


def subscribed(context: Context, session_id: int) -> bool:
    """The first robot to subscribe to a session nobody's robot holds speaks for it; whether
    this one does."""
    table = seats(context.app)
    if context.connection.role == DeviceRole.ROBOT and table.free(session_id):
        table.take(session_id, context.connection)
    return table.holds(session_id, context.connection)


def own(context: Context, session_id: int) -> None:
    """Refuse a robot's command for a session it does not speak for (checked at each one)."""
    if not seats(context.app).holds(session_id, context.connection):
        raise CommandError(
            "forbidden",
            f"this robot does not speak for session {session_id}: a robot acts only for the"
            " session it subscribed to (robot.subscribe with its session_id)",
        )
