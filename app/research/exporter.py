"""The streamed exports' own process (issue 31, row 4).

An export decodes, scrubs and encodes every row in Python. In a thread of the server's process
(app/research/offloop.py, as it was) it held the GIL while it did: the live loop gives the GIL
up at every send and every wait for I/O, and each time it asks for it back it waits for the
export thread's switch interval and for a core to run it on. On two loaded cores one full
download (30,000 events) gave a live session gaps of 1.1-1.3 s, with no callback of the loop
longer than a few milliseconds. So the rows are encoded here, in a process with its own GIL
and its own database connections, at nice 10 (it holds nothing the loop waits for: when the
loop wants a core it gets about nine turns to the export's one); the server's loop only reads
finished chunks of `CHUNK_BYTES` from a Unix socket and passes them on, which costs it a read
and a send per 64 KiB.

One process serves every export of the server process (each export its own connection to it
and its own short-lived engine), started on the first export and ended with the server. A
reader that stops reading fills the socket's buffers and the export waits in its own process;
closing the socket (the download ended, or was cut off) ends the export and its cursor there.
The export is named by a picklable callable (`functools.partial` of a module-level function),
sent over a socket in a folder only this user can open.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import multiprocessing
import os
import pickle
import signal
import socket
import struct
import tempfile
import threading
from collections.abc import AsyncIterator, Callable
from pathlib import Path

from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker

from app.db import create_engine, create_sessionmaker
from app.kit import workers
from app.research.datapackage import DATASETS
from app.research.export import Filters, csv_lines, jsonl_lines, rows

CHUNK_BYTES = 64 * 1024  # what the server's loop reads and sends at a time
HEAD = struct.Struct("!cI")  # a frame: its kind, its length; then the bytes
DATA, DONE, FAILED = b"D", b"Z", b"E"
SIZE = struct.Struct("!I")
log = logging.getLogger("insitu.research")

Make = Callable[[async_sessionmaker[AsyncSession]], AsyncIterator[str]]


class ExportFailed(Exception):
    """The export process met an error (its log has the traceback): the stream breaks."""


def lines(
    sessionmaker: async_sessionmaker[AsyncSession], *, dataset: str, filters: Filters, format: str
) -> AsyncIterator[str]:
    """A dataset's export as text, CSV or JSON Lines: at module level, so that
    `partial(lines, dataset=..., ...)` names it to the export process."""
    chosen = DATASETS[dataset]
    records = rows(sessionmaker, chosen, filters)
    if format == "csv":
        return csv_lines(records, list(chosen.columns))
    return jsonl_lines(records)


# -- in the export process ------------------------------------------------------------------


PARENT_CHECK_S = 2.0  # how often the export process looks whether its server is still there


def _serve(listener: socket.socket) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the server's; it ends this one
    workers.lower_priority()  # the whole process, and the threads it starts (aiosqlite's)
    asyncio.run(_accept(listener, parent=os.getppid()))


async def _accept(listener: socket.socket, *, parent: int) -> None:
    server = await asyncio.start_unix_server(_export, sock=listener)
    async with server:
        # a server killed outright leaves no one to end this process: it looks for itself
        while os.getppid() == parent:  # noqa: ASYNC110 (no event says so)
            await asyncio.sleep(PARENT_CHECK_S)


async def _frame(writer: asyncio.StreamWriter, kind: bytes, data: bytes) -> None:
    writer.write(HEAD.pack(kind, len(data)) + data)
    await writer.drain()  # waits while the server's reader does not take it


async def _export(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
    try:
        (size,) = SIZE.unpack(await reader.readexactly(SIZE.size))
        url, make = pickle.loads(await reader.readexactly(size))
        engine = create_engine(url, pool_size=1)
        try:
            pending: list[str] = []
            held = 0
            chunks = make(create_sessionmaker(engine))
            try:
                async for chunk in chunks:
                    pending.append(chunk)
                    held += len(chunk)
                    if held >= CHUNK_BYTES:
                        await _frame(writer, DATA, "".join(pending).encode())
                        pending, held = [], 0
            finally:
                close = getattr(chunks, "aclose", None)
                if close is not None:
                    await close()
            if pending:
                await _frame(writer, DATA, "".join(pending).encode())
            await _frame(writer, DONE, b"")
        finally:
            await engine.dispose()
    except (ConnectionError, asyncio.IncompleteReadError):
        pass  # the server closed it: the download ended or was cut off
    except Exception as error:
        log.exception("an export failed")
        with contextlib.suppress(ConnectionError):
            await _frame(writer, FAILED, type(error).__name__.encode())
    finally:
        writer.close()


# -- in the server's process ----------------------------------------------------------------


class Exporter:
    """The server process's export process: started on first use, restarted if it died."""

    def __init__(self) -> None:
        self._path: Path | None = None
        self._process: multiprocessing.process.BaseProcess | None = None
        self._starting = threading.Lock()  # the apps of a test process have loops of their own

    def _ensure(self) -> Path:
        """The socket of a running export process (started here, in a thread, if none runs)."""
        with self._starting:
            if self._process is None or not self._process.is_alive():
                self.close()
                self._start()
            assert self._path is not None
            return self._path

    def _start(self) -> None:
        """A listening socket in a private folder, then the process that accepts on it."""
        folder = Path(tempfile.mkdtemp(prefix="insitu-exports-"))  # 0700: this user only
        path = folder / "exports.sock"
        listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            listener.bind(str(path))
            listener.listen(64)
            context = multiprocessing.get_context("spawn")  # nothing of this process's threads
            process = context.Process(
                target=_serve, args=(listener,), name="insitu-exports", daemon=True
            )
            process.start()
        finally:
            listener.close()  # the process has its own copy
        self._path, self._process = path, process

    async def _connect(self) -> tuple[asyncio.StreamReader, asyncio.StreamWriter]:
        process, path = self._process, self._path
        if process is None or path is None or not process.is_alive():
            path = await asyncio.to_thread(self._ensure)  # a spawn: not on the loop
        return await asyncio.open_unix_connection(str(path))

    async def stream(self, url: str, make: Make) -> AsyncIterator[bytes]:
        """The encoded chunks of `make(sessionmaker of url)`, made in the export process;
        closing this iterator ends the export there."""
        reader, writer = await self._connect()
        try:
            request = pickle.dumps((url, make))
            writer.write(SIZE.pack(len(request)) + request)
            while True:
                kind, size = HEAD.unpack(await reader.readexactly(HEAD.size))
                data = await reader.readexactly(size)
                if kind == DONE:
                    return
                if kind == FAILED:
                    raise ExportFailed(data.decode())
                yield data
        finally:
            writer.close()

    def close(self) -> None:
        """End the export process (the exports under way break) and remove its socket."""
        process, path = self._process, self._path
        self._process = self._path = None
        if process is not None and process.is_alive():
            process.terminate()
            process.join(5)
        if path is not None:
            with contextlib.suppress(OSError):
                os.unlink(path)
                os.rmdir(path.parent)


EXPORTER = Exporter()  # one per server process, whichever apps it runs (a test process's)
