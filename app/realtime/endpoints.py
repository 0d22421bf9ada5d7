"""The websocket route: one reader loop and one writer task per client."""

from __future__ import annotations

import asyncio
import contextlib

from fastapi import APIRouter, WebSocket, WebSocketDisconnect

from app.deps import SETTINGS
from app.kit.state import AppState
from app.realtime.connection import Connection
from app.realtime.keys import HUB
from app.realtime.protocol import Context, Registry
from app.web import security

registry = Registry()
router = APIRouter()


def _same_origin(websocket: WebSocket) -> bool:
    """A browser says where the page that opens the socket came from; only this server's own
    pages (or origins the settings allow) may open it, judged against the allowed hosts and not
    the client's Host header (app/web/security.py). Clients without an Origin header (device
    processes, the robot adapter, tests) are not browsers and are judged by their auth alone."""
    origin = websocket.headers.get("origin")
    if origin is None:
        return True
    return security.origin_allowed(
        origin, host=websocket.headers.get("host"), settings=AppState(websocket.app)[SETTINGS]
    )


@router.websocket("/ws")
async def websocket(websocket: WebSocket) -> None:
    if not _same_origin(websocket):
        await websocket.close(code=1008, reason="origin not allowed")
        return
    await websocket.accept()
    connection = Connection(websocket)
    writer = asyncio.create_task(connection.writer())
    connection.writer_task = writer
    context = Context(connection, websocket.app)
    hub = context.state[HUB]
    # The writer ends when the socket is to close (dropped, authority ended): a read waiting
    # then is cancelled; a command under way is finished first. One awaited read a frame, not a
    # task and an asyncio.wait (issue 35: ~600 frames a second at 100 sessions).
    reader = asyncio.current_task()
    reading = False

    def writer_ended(_: object) -> None:
        if reading and reader is not None:
            reader.cancel()

    writer.add_done_callback(writer_ended)
    try:
        while not writer.done():
            reading = True
            try:
                message = await websocket.receive()
            except asyncio.CancelledError:
                if writer.done() and reader is not None:  # it ended: close, as on disconnect
                    reader.uncancel()
                    break
                raise
            finally:
                reading = False
            if message["type"] == "websocket.disconnect":
                break
            text = message.get("text")
            if text is None:
                connection.send(
                    {
                        "id": None,
                        "type": "error",
                        "error": {"code": "invalid_format", "message": "send JSON as text frames"},
                    }
                )
                continue
            await registry.dispatch(context, text)
    except WebSocketDisconnect:
        pass
    finally:
        hub.unsubscribe_all(connection)
        writer.cancel()
        with contextlib.suppress(asyncio.CancelledError, Exception):
            await writer
