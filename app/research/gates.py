"""How much research work runs at once (app/kit/gates.py; issue 31: none of it may starve the
live sessions' event loop or the connections they write with).

- Analyses (a test, an uploaded file's figures): in a worker thread, 2 at once (the gym's
  server has two cores and the live sessions need one), 8 more may wait; then 503.
- Exports: 2 at once per staff account (429 past it: one researcher's ten tabs do not take
  every slot), 4 at once in all, 4 more waiting (503), each reading through the exports' own
  small pool of connections (app/db.py `reading_engine`), never the live writers'.
"""

from __future__ import annotations

from fastapi import HTTPException, status

from app.kit.gates import Gate, PerKey
from app.kit.state import AppState, Key

ANALYSES: Key[Gate] = Key("analyses")
ANALYSES_AT_ONCE = 2
ANALYSES_WAITING = 8

EXPORTS: Key[Gate] = Key("exports")
EXPORTS_AT_ONCE = 4
EXPORTS_WAITING = 4
EXPORTERS: Key[PerKey] = Key("exporters")
EXPORTS_PER_ACCOUNT = 2


def analyses(state: AppState) -> Gate:
    return state.setdefault(ANALYSES, lambda: Gate(ANALYSES_AT_ONCE, ANALYSES_WAITING))


def exports(state: AppState) -> Gate:
    return state.setdefault(EXPORTS, lambda: Gate(EXPORTS_AT_ONCE, EXPORTS_WAITING))


def exporters(state: AppState) -> PerKey:
    return state.setdefault(EXPORTERS, lambda: PerKey(EXPORTS_PER_ACCOUNT))


def busy(what: str) -> HTTPException:
    """503 with Retry-After: the server is doing as much of `what` as it takes at once."""
    return HTTPException(
        status.HTTP_503_SERVICE_UNAVAILABLE,
        detail=f"too many {what} at once: try again shortly",
        headers={"Retry-After": "5"},
    )
