"""Who holds a session's seat: the paired device's id, or the unpaired page's connection.

The kiosks (app/sessions/kiosks.py) and the robots (app/robot/seats.py) each keep one per
session; a seat whose unpaired holder's socket has gone is free again.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from starlette.websockets import WebSocketState

from app.realtime.connection import Connection


def _alive(connection: Connection) -> bool:
    socket = connection.websocket
    return (
        socket is not None  # None: a command relayed from another process, gone once answered
        and not connection.dropped
        and socket.client_state == WebSocketState.CONNECTED
        and socket.application_state == WebSocketState.CONNECTED
    )


@dataclass
class Seats:
    """Per session: the paired device's id, or the unpaired page's connection."""

    holders: dict[int, int | Connection] = field(default_factory=dict)

    def holds(self, session_id: int, connection: Connection) -> bool:
        holder = self.holders.get(session_id)
        if connection.device_id is not None:
            return holder == connection.device_id
        return holder is connection

    def free(self, session_id: int) -> bool:
        holder = self.holders.get(session_id)
        return holder is None or (isinstance(holder, Connection) and not _alive(holder))

    def take(self, session_id: int, connection: Connection) -> None:
        self.holders[session_id] = (
            connection.device_id if connection.device_id is not None else connection
        )
