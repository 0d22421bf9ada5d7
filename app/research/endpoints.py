"""GET /api/export/{dataset}?format=csv|jsonl: streamed exports for researchers.

Each export runs in the exports' own thread, loop and connections (app/research/offloop.py),
as many at once as app/research/gates.py lets (per account and in all), and its reader must
keep reading: a chunk not taken within `SEND_DEADLINE_S` ends the download (issue 31: readers
that stopped after the headers held their connections for ever).
"""

from __future__ import annotations

import asyncio
import logging
import os
import tempfile
from collections.abc import Awaitable, Callable
from contextlib import AsyncExitStack
from datetime import UTC, datetime
from functools import partial
from pathlib import Path
from typing import Annotated, Any, Literal, TypeVar

from fastapi import APIRouter, Depends, HTTPException, Query, Request, status
from fastapi.responses import FileResponse, StreamingResponse
from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker
from starlette.types import Message, Receive, Scope, Send

from app.auth.deps import require
from app.auth.models import Role, StaffAccount
from app.deps import SESSIONMAKER
from app.kit.gates import Busy
from app.kit.ids import PathId, QueryId
from app.kit.state import AppState
from app.research import bundling, gates, recording
from app.research.datapackage import DATASETS
from app.research.export import Filters
from app.research.exporter import lines
from app.research.offloop import EXPORT_LOOP, ExportLoop, OnLoop, export_loop

router = APIRouter(prefix="/api/export", tags=["research"])
ResearcherDep = Annotated[StaffAccount, Depends(require(Role.RESEARCHER, Role.ADMIN))]
log = logging.getLogger("insitu.research")
T = TypeVar("T")
# A reader must take each 64 KiB chunk within this time (about 2 KiB/s at the least: any
# network a lab has); one that stops reading is cut off and its place goes to the next.
SEND_DEADLINE_S = 30.0
BUSY: dict[int | str, dict[str, Any]] = {
    429: {"description": f"this account runs {gates.EXPORTS_PER_ACCOUNT} exports already"},
    503: {"description": "the server runs as many exports as it takes at once"},
}


class SlowReader(Exception):
    """The client did not take a chunk within SEND_DEADLINE_S."""


class Paced:
    """A response whose every send must finish within SEND_DEADLINE_S, and which gives back
    its export's places (`release`) however it ends."""

    release: Callable[[], Awaitable[None]]

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        async def paced(message: Message) -> None:
            try:
                async with asyncio.timeout(SEND_DEADLINE_S):
                    await send(message)
            except TimeoutError:
                raise SlowReader from None

        try:
            await super().__call__(scope, receive, paced)  # type: ignore[misc]
        except SlowReader:
            log.info("an export's reader took nothing for %g s: cut off", SEND_DEADLINE_S)
        finally:
            body = getattr(self, "body_iterator", None)
            if body is not None and hasattr(body, "aclose"):
                await body.aclose()  # Starlette leaves an interrupted iterator open
            await self.release()


class PacedStream(Paced, StreamingResponse):
    pass


class PacedFile(Paced, FileResponse):
    pass


def _exports(state: AppState) -> ExportLoop | OnLoop:
    return state.setdefault(EXPORT_LOOP, lambda: export_loop(state[SESSIONMAKER]))


async def _places(request: Request, staff: StaffAccount) -> AsyncExitStack:
    """This account's place and one of the server's, held until the download ends."""
    state = AppState(request.app)
    held = AsyncExitStack()
    try:
        await held.enter_async_context(gates.exporters(state).enter(staff.id))
    except Busy:
        raise HTTPException(
            status.HTTP_429_TOO_MANY_REQUESTS,
            detail=f"at most {gates.EXPORTS_PER_ACCOUNT} exports at once per account",
            headers={"Retry-After": "5"},
        ) from None
    try:
        await held.enter_async_context(gates.exports(state).enter())
    except Busy:
        await held.aclose()
        raise gates.busy("exports") from None
    return held


async def _prepared(
    request: Request,
    staff: StaffAccount,
    work: Callable[[async_sessionmaker[AsyncSession]], Awaitable[T]],
) -> tuple[T, AsyncExitStack]:
    """`work` run in the exports' loop, with its places held (the caller's to give back)."""
    held = await _places(request, staff)
    try:
        return await _exports(AppState(request.app)).run(work), held
    except BaseException:
        await held.aclose()
        raise


@router.get("/dictionary")
async def dictionary(_staff: ResearcherDep) -> dict[str, dict[str, str]]:
    """Every dataset's columns and what they mean."""
    return {name: dataset.columns for name, dataset in DATASETS.items()}


ConditionFilter = Literal[
    "supervised",
    "autonomous",
    "heuristic",
    "personalised",
    "random",
    "explicit",
    "implicit",
    "combined",
]


@router.get("/bundle", responses=BUSY)
async def bundle(
    request: Request,
    staff: ResearcherDep,
    participant: Annotated[str | None, Query(max_length=32)] = None,
    condition: ConditionFilter | None = None,
    since: datetime | None = None,
    until: datetime | None = None,
    study: QueryId = None,
) -> FileResponse:
    """Every dataset as CSV, described by a Frictionless `datapackage.json` (types, units,
    allowed values, keys), the data dictionary (JSON and Markdown), in one zip.

    Rows are written to a temporary file as they stream from the database, so memory stays
    flat however large the study; the file goes when the response has been sent.
    """
    filters = Filters(participant, condition, since, until, study)
    descriptor, name = tempfile.mkstemp(prefix="insitu-bundle-", suffix=".zip")
    os.close(descriptor)
    path = Path(name)
    try:
        _, held = await _prepared(
            request, staff, lambda made: bundling.write_bundle(made, filters, path)
        )
    except BaseException:
        await asyncio.to_thread(path.unlink, missing_ok=True)
        raise
    stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
    answer = PacedFile(path, media_type="application/zip", filename=f"insitu-bundle-{stamp}.zip")
    answer.release = _releasing(held, path)
    return answer


def _releasing(held: AsyncExitStack, path: Path | None = None) -> Callable[[], Awaitable[None]]:
    async def release() -> None:
        await held.aclose()
        if path is not None:
            await asyncio.to_thread(path.unlink, missing_ok=True)

    return release


@router.get("/sessions/{session_id}/mcap", responses=BUSY)
async def session_mcap(session_id: PathId, request: Request, staff: ResearcherDep) -> FileResponse:
    """One session's log as an MCAP recording: a channel per kind of event, the log's times."""
    descriptor, name = tempfile.mkstemp(prefix="insitu-session-", suffix=".mcap")
    path = Path(name)
    try:
        with os.fdopen(descriptor, "wb") as output:
            written, held = await _prepared(
                request, staff, lambda made: recording.write_session(made, session_id, output)
            )
    except BaseException:
        await asyncio.to_thread(path.unlink, missing_ok=True)
        raise
    if written is None:
        await held.aclose()
        await asyncio.to_thread(path.unlink, missing_ok=True)
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail=f"no session {session_id}")
    answer = PacedFile(
        path, media_type="application/x-mcap", filename=f"insitu-session-{session_id}.mcap"
    )
    answer.release = _releasing(held, path)
    return answer


@router.get("/{dataset}", responses=BUSY)
async def export(
    request: Request,
    dataset: Literal[
        "sessions",
        "events",
        "instances",
        "participants",
        "programme",
        "puzzles",
        "states",
        "decisions",
        "ratings",
        "supports",
    ],
    staff: ResearcherDep,
    format: Literal["csv", "jsonl"] = "csv",
    participant: Annotated[str | None, Query(max_length=32)] = None,
    condition: ConditionFilter | None = None,
    since: datetime | None = None,
    until: datetime | None = None,
    study: QueryId = None,
) -> StreamingResponse:
    chosen = DATASETS.get(dataset)
    if chosen is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail=f"no dataset {dataset}")
    filters = Filters(participant, condition, since, until, study)
    make = partial(lines, dataset=dataset, filters=filters, format=format)  # picklable
    media = "text/csv; charset=utf-8" if format == "csv" else "application/x-ndjson"
    held = await _places(request, staff)
    headers = {"Content-Disposition": f'attachment; filename="insitu-{dataset}.{format}"'}
    body: Any = _exports(AppState(request.app)).stream(make)
    answer = PacedStream(body, media_type=media, headers=headers)
    answer.release = _releasing(held)
    return answer
