"""A Python client of insitu for scripted studies: `AsyncClient`, and `Client` for plain scripts.

It speaks docs/protocol.md: sign in over HTTP, then one websocket for commands and events.
`events(session_id)` yields a session's events in `seq` order; if the connection drops it
connects again and subscribes with `after_seq` = the last event it yielded, so a script sees
every event exactly once. Nothing here knows about learners or robots (docs/client.md).
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import json
import threading
import weakref
from collections.abc import AsyncGenerator, Awaitable, Iterator
from datetime import datetime
from pathlib import Path
from types import TracebackType
from typing import Any, TypeVar

import httpx
import websockets

# The refusals a script meets most; every code's class is in app.client.errors.
from app.client.errors import (
    AlreadyResolved,
    CommandError,
    Ended,
    Forbidden,
    NotFound,
    Unauthorized,
    UnknownSuggestion,
    refusal,
)
from app.client.records import Record, StudyRecords

__all__ = ["AsyncClient", "Client", "CommandError", "Event", "Record", "refusal"]
__all__ += [
    "AlreadyResolved",
    "Ended",
    "Forbidden",
    "NotFound",
    "Unauthorized",
    "UnknownSuggestion",
]
T = TypeVar("T")
MAX_MESSAGE_BYTES = 4 * 1024 * 1024  # a replay page of a long session stays well under this
# Events held for a script that reads slowly; past this the client reconnects and resumes from
# the last event it yielded, as the server does with a client that cannot keep up.
QUEUE_EVENTS = 4096
RECONNECTS = 5  # in a row, one second apart, before events() gives up
TIMEOUT_S = 10.0  # for one command's answer or one HTTP request
ENDED = "session_ended"  # the last event of every session: events() stops after it


Event = dict[str, Any]  # the payload of docs/protocol.md, with `seq`, `session_id`, `type`, `at`


def _typed(event: dict[str, Any]) -> Event:
    """An event with `at` as an aware datetime (the wire's ISO 8601 string)."""
    at = event.get("at")
    if isinstance(at, str):
        event["at"] = datetime.fromisoformat(at)
    return event


class AsyncClient(StudyRecords):
    def __init__(
        self,
        url: str,
        *,
        token: str | None = None,
        device_token: str | None = None,
        http: httpx.AsyncClient | None = None,
    ) -> None:
        self.url = url.rstrip("/")
        self.token = token
        self.device_token = device_token
        # An HTTP client of the caller's may be shared (its connections pooled); it stays open.
        self._owns_http = http is None
        self._http = http or httpx.AsyncClient(timeout=TIMEOUT_S)
        self._socket: Any = None
        self._reader: asyncio.Task[None] | None = None
        self._ids = itertools.count(1)
        self._answers: dict[int, asyncio.Future[Any]] = {}
        self._queues: dict[int, asyncio.Queue[dict[str, Any] | None]] = {}
        self.last_seq: dict[int, int] = {}  # per session: the last event events() yielded
        self._connecting = asyncio.Lock()
        self._closing = False
        self._dropping: set[asyncio.Task[None]] = set()
        self._streams: weakref.WeakSet[AsyncGenerator[Event, None]] = weakref.WeakSet()

    # -- HTTP ----------------------------------------------------------------------------------

    async def login(self, email: str, password: str) -> str:
        """Sign in as staff; the token is kept for the websocket."""
        answer = await self._http.post(
            f"{self.url}/api/auth/login", data={"username": email, "password": password}
        )
        answer.raise_for_status()
        self.token = str(answer.json()["access_token"])
        return self.token

    async def post_reading(self, session_id: int, reading: dict[str, Any]) -> dict[str, Any]:
        """A device's reading over HTTP (needs `device_token`); the accepted values, or an
        httpx.HTTPStatusError whose response says why it was refused (422)."""
        if self.device_token is None:
            raise ValueError("post_reading needs the device's token (insitu device add)")
        answer = await self._http.post(
            f"{self.url}/api/sessions/{session_id}/readings",
            json=reading,
            headers={"X-Device-Token": self.device_token},
        )
        answer.raise_for_status()
        result: dict[str, Any] = answer.json()
        return result

    # -- the websocket -------------------------------------------------------------------------

    async def connect(self) -> None:
        """Open the websocket and authenticate (commands do it themselves when needed)."""
        async with self._connecting:
            if self._socket is not None:
                return
            ws_url = self.url.replace("http://", "ws://").replace("https://", "wss://") + "/ws"
            if self.device_token is None and self.token is None:
                raise ValueError("sign in first (login) or give a device token")
            socket = await websockets.connect(ws_url, max_size=MAX_MESSAGE_BYTES)
            self._socket = socket
            self._reader = asyncio.create_task(self._read(socket), name="insitu-client")
            try:
                if self.device_token is not None:
                    await self.call("auth", device_token=self.device_token)
                else:
                    await self.call("auth", token=self.token)
            except BaseException:  # refused: no half-open, unauthenticated socket stays behind
                await socket.close()
                self._socket = None
                raise
            for session_id, queue in self._queues.items():  # resume where the script is
                _drain(queue)
                after = self.last_seq.get(session_id, 0)
                await self.call("session.subscribe", session_id=session_id, after_seq=after)

    async def call(self, type_: str, **fields: Any) -> Any:
        """Send one command and wait for its result; CommandError if it is refused."""
        if self._socket is None and type_ != "auth":
            await self.connect()
        message_id = next(self._ids)
        future: asyncio.Future[Any] = asyncio.get_running_loop().create_future()
        # A future the connection fails after its caller stopped waiting (a timeout, a closed
        # client) must not be reported as "exception never retrieved".
        future.add_done_callback(_retrieve)
        self._answers[message_id] = future
        try:
            await self._socket.send(json.dumps({"id": message_id, "type": type_, **fields}))
            return await asyncio.wait_for(future, TIMEOUT_S)
        except websockets.ConnectionClosed as error:
            raise ConnectionError("the connection to insitu closed") from error
        finally:
            self._answers.pop(message_id, None)

    async def _read(self, socket: Any) -> None:
        try:
            async for raw in socket:
                self._receive(json.loads(raw))
        except websockets.ConnectionClosed:
            pass
        finally:
            if self._socket is socket:
                self._socket = None
            for future in self._answers.values():
                if not future.done():
                    future.set_exception(ConnectionError("the connection to insitu closed"))
            for queue in self._queues.values():
                _drain(queue)
                if not self._closing:
                    queue.put_nowait(None)  # wakes events(): it reconnects and resumes

    def _receive(self, message: dict[str, Any]) -> None:
        if message.get("type") == "event":
            event = {**message["event"], "seq": message["seq"]}
            queue = self._queues.get(event["session_id"])
            if queue is None:
                return
            if queue.full():  # the script reads too slowly: resume later from what it read
                if self._socket is not None:
                    dropping = asyncio.ensure_future(self._socket.close())
                    self._dropping.add(dropping)
                    dropping.add_done_callback(self._dropping.discard)
                return
            queue.put_nowait(event)
            return
        future = self._answers.get(message.get("id"))  # type: ignore[arg-type]
        if future is None or future.done():
            return
        if message.get("type") == "error":
            error = message["error"]
            future.set_exception(refusal(error["code"], error["message"]))
        else:
            future.set_result(message.get("result"))

    def events(self, session_id: int, *, after_seq: int = 0) -> AsyncGenerator[Event, None]:
        """A session's events, from `after_seq` on, each once and in order, across reconnects,
        up to and including its `session_ended` (an ended session: its log, then the end);
        NotFound if there never was such a session. `close()` ends every stream left open."""
        stream = self._events(session_id, after_seq=after_seq)
        self._streams.add(stream)
        return stream

    async def _events(self, session_id: int, *, after_seq: int) -> AsyncGenerator[Event, None]:
        queue: asyncio.Queue[dict[str, Any] | None] = asyncio.Queue(QUEUE_EVENTS + 1)
        self._queues[session_id] = queue
        self.last_seq[session_id] = after_seq
        failures = 0
        try:
            await self.call("session.subscribe", session_id=session_id, after_seq=after_seq)
            while True:
                event = await queue.get()
                if event is None:  # the connection dropped: connect again, resume
                    while True:
                        try:
                            await self.connect()
                            failures = 0
                            break
                        except (OSError, ConnectionError, TimeoutError):
                            failures += 1
                            if failures >= RECONNECTS:
                                raise
                            await asyncio.sleep(1.0)
                    continue
                if event["seq"] <= self.last_seq[session_id]:
                    continue  # already yielded before a reconnect
                self.last_seq[session_id] = event["seq"]
                yield _typed(event)
                if event["type"] == ENDED:
                    return  # nothing comes after: whoever stopped it, the stream ends
        finally:
            self._queues.pop(session_id, None)
            if self._socket is not None:
                with contextlib.suppress(ConnectionError, CommandError, TimeoutError):
                    await self.call("session.unsubscribe", session_id=session_id)

    # -- the commands a script uses ------------------------------------------------------------

    async def participants(self) -> list[dict[str, Any]]:
        return list(await self.call("participants.list"))

    async def sessions(self) -> list[dict[str, Any]]:
        """Live sessions."""
        return list(await self.call("sessions.list"))

    async def start(self, participant_id: int, **options: Any) -> dict[str, Any]:
        """Start a session (`condition`, `week`, `run` optional); its id, week, run, condition."""
        result: dict[str, Any] = await self.call(
            "session.start", participant_id=participant_id, **options
        )
        return result

    async def answer(
        self, session_id: int, suggestion_id: str, answer: str, *, style: str | None = None
    ) -> None:
        """Accept, refuse or put off (`not_now`) a suggestion, as the instructor."""
        fields: dict[str, Any] = {"style": style} if style is not None else {}
        await self.call(
            "suggestion.answer",
            session_id=session_id,
            suggestion_id=suggestion_id,
            answer=answer,
            **fields,
        )

    async def initiate(self, session_id: int, action_type: str, style: str) -> None:
        """Have the robot act now, as the instructor's own example (reward +1)."""
        await self.call(
            "action.initiate", session_id=session_id, action_type=action_type, style=style
        )

    async def stop(self, session_id: int, reason: str = "stopped by a script") -> None:
        await self.call("session.stop", session_id=session_id, reason=reason)

    async def submit_reading(self, session_id: int, reading: dict[str, Any]) -> dict[str, Any]:
        """A reading over the websocket (a device, or an instructor typing one in)."""
        result: dict[str, Any] = await self.call(
            "reading.submit", session_id=session_id, reading=reading
        )
        return result

    async def close(self) -> None:
        """End open event streams (a script that left its `async for` early), then the socket."""
        for stream in list(self._streams):
            await stream.aclose()
        self._closing = True
        if self._socket is not None:
            await self._socket.close()
        if self._reader is not None:
            with contextlib.suppress(asyncio.CancelledError):
                await self._reader
        if self._owns_http:
            await self._http.aclose()

    async def __aenter__(self) -> AsyncClient:
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.close()


def _retrieve(future: asyncio.Future[Any]) -> None:
    if not future.cancelled():
        future.exception()


def _drain(queue: asyncio.Queue[Any]) -> None:
    while not queue.empty():
        queue.get_nowait()


class Client:
    """The same client for scripts without asyncio: its own event loop runs in a thread."""

    def __init__(
        self, url: str, *, token: str | None = None, device_token: str | None = None
    ) -> None:
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._loop.run_forever, daemon=True)
        self._thread.start()
        self._async = self._run(_make(url, token, device_token))

    def _run(self, awaitable: Awaitable[T]) -> T:
        return asyncio.run_coroutine_threadsafe(_await(awaitable), self._loop).result()

    def login(self, email: str, password: str) -> str:
        return self._run(self._async.login(email, password))

    def participants(self) -> list[dict[str, Any]]:
        return self._run(self._async.participants())

    def sessions(self) -> list[dict[str, Any]]:
        return self._run(self._async.sessions())

    def start(self, participant_id: int, **options: Any) -> dict[str, Any]:
        return self._run(self._async.start(participant_id, **options))

    def answer(
        self, session_id: int, suggestion_id: str, answer: str, *, style: str | None = None
    ) -> None:
        self._run(self._async.answer(session_id, suggestion_id, answer, style=style))

    def initiate(self, session_id: int, action_type: str, style: str) -> None:
        self._run(self._async.initiate(session_id, action_type, style))

    def stop(self, session_id: int, reason: str = "stopped by a script") -> None:
        self._run(self._async.stop(session_id, reason))

    def post_reading(self, session_id: int, reading: dict[str, Any]) -> dict[str, Any]:
        return self._run(self._async.post_reading(session_id, reading))

    def submit_reading(self, session_id: int, reading: dict[str, Any]) -> dict[str, Any]:
        return self._run(self._async.submit_reading(session_id, reading))

    def call(self, type_: str, **fields: Any) -> Any:
        return self._run(self._async.call(type_, **fields))

    def enrol(self, code: str, display_name: str, icon: str, **record: Any) -> Record:
        return self._run(self._async.enrol(code, display_name, icon, **record))

    def update_participant(self, participant_id: int, **fields: Any) -> Record:
        return self._run(self._async.update_participant(participant_id, **fields))

    def participant(self, participant_id: int) -> Record:
        return self._run(self._async.participant(participant_id))

    def create_study(self, name: str, description: str = "") -> Record:
        return self._run(self._async.create_study(name, description))

    def enrol_in_study(self, study_id: int, participant_id: int, **schedule: Any) -> Any:
        return self._run(self._async.enrol_in_study(study_id, participant_id, **schedule))

    def pair(self, name: str, *, role: str = "kiosk") -> Record:
        return self._run(self._async.pair(name, role=role))

    def export(self, dataset: str, **filters: Any) -> list[Record]:
        return self._run(self._async.export(dataset, **filters))

    def download_bundle(self, path: str | Path, **filters: Any) -> Path:
        return self._run(self._async.download_bundle(path, **filters))

    def download_recording(self, session_id: int, path: str | Path) -> Path:
        return self._run(self._async.download_recording(session_id, path))

    def events(self, session_id: int, *, after_seq: int = 0) -> Iterator[dict[str, Any]]:
        """As AsyncClient.events; leaving the loop early unsubscribes."""
        stream = self._async.events(session_id, after_seq=after_seq)
        try:
            while True:
                try:
                    yield self._run(stream.__anext__())
                except StopAsyncIteration:
                    return
        finally:
            self._run(stream.aclose())

    def close(self) -> None:
        try:
            self._run(self._async.close())
        finally:
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(timeout=5)
            self._loop.close()

    def __enter__(self) -> Client:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        self.close()


async def _await(awaitable: Awaitable[T]) -> T:
    return await awaitable


async def _make(url: str, token: str | None, device_token: str | None) -> AsyncClient:
    # Made inside the client's own loop: its lock and futures belong to that loop.
    return AsyncClient(url, token=token, device_token=device_token)
