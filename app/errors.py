"""422 answers that can always be encoded and never echo the request back.

A NaN in the input must not turn into a 500. And FastAPI's own answer repeats each error's whole
`input`: a 20 MB body missing 10 fields came back as 210 MB. Here the shape stays FastAPI's
(`detail`, a list of `loc`, `msg`, `type`), but an input is kept only as a short excerpt, and
only so many errors are listed.
"""

from __future__ import annotations

import math
from typing import Any

from fastapi import Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse

from app.kit.errors import DomainError

EXCERPT = 100  # characters of an input, a location part or a message: enough to recognise it
MAX_ERRORS = 20  # a form has at most a dozen fields; past 20 the client is not a form


def _excerpt(value: Any) -> Any:
    """A scalar input as it came (strings cut short); an object or list is not repeated."""
    if isinstance(value, str):
        return value[:EXCERPT]
    if isinstance(value, bool) or value is None:
        return value
    if isinstance(value, int):
        return value if abs(value) < 10**EXCERPT else str(value)[:EXCERPT]
    if isinstance(value, float):
        return value if math.isfinite(value) else str(value)  # "nan", "inf": not JSON numbers
    return None


def _rule(value: Any) -> Any:
    if isinstance(value, str | int | float | bool) or value is None:
        return _excerpt(value)
    return str(value)[:EXCERPT]  # e.g. the ValueError a validator raised


def _short(error: dict[str, Any]) -> dict[str, Any]:
    kept: dict[str, Any] = {
        "loc": [part if isinstance(part, int) else str(part)[:EXCERPT] for part in error["loc"]],
        "msg": str(error["msg"])[: 2 * EXCERPT],
        "type": error["type"],
    }
    if "input" in error and (excerpt := _excerpt(error["input"])) is not None:
        kept["input"] = excerpt
    if "ctx" in error:  # e.g. {"max_length": 64}: the rule, not the input
        kept["ctx"] = {k: _rule(v) for k, v in error["ctx"].items()}
    return kept


async def validation_error(request: Request, error: Exception) -> JSONResponse:
    """FastAPI's 422 body, each error's input cut to an excerpt, at most MAX_ERRORS of them."""
    assert isinstance(error, RequestValidationError)
    errors = list(error.errors())
    detail = [_short(e) for e in errors[:MAX_ERRORS]]
    if len(errors) > MAX_ERRORS:
        detail.append(
            {
                "loc": ["body"],
                "msg": f"and {len(errors) - MAX_ERRORS} more errors",
                "type": "too_many_errors",
            }
        )
    return JSONResponse(status_code=422, content={"detail": detail})


async def domain_error(request: Request, error: Exception) -> JSONResponse:
    """Any part's refusal (app/kit/errors.py) that an endpoint lets through: a 409 with its code
    and message, the websocket envelope's pair, instead of a 500."""
    assert isinstance(error, DomainError)
    return JSONResponse(
        status_code=409, content={"detail": {"code": error.code, "message": str(error)}}
    )
