"""Logging for a server people run (issue 18): configured at start, one line per record, text
for a terminal or JSON (`APP_LOG_FORMAT=json`) for a log collector, each line with the request
or live session it belongs to. Names and other personal data never go into log records: the
ids here are the only context added, and SQL parameters are hidden at the engine."""

from __future__ import annotations

import contextvars
import json
import logging
import logging.config
from datetime import UTC, datetime
from typing import Any

request_id: contextvars.ContextVar[str | None] = contextvars.ContextVar("request_id", default=None)
session_id: contextvars.ContextVar[int | None] = contextvars.ContextVar("session_id", default=None)


class Context(logging.Filter):
    """Puts the current request id and session id on every record."""

    def filter(self, record: logging.LogRecord) -> bool:
        record.request_id = request_id.get()
        record.session_id = session_id.get()
        return True


class Text(logging.Formatter):
    def format(self, record: logging.LogRecord) -> str:
        where = []
        request, session = getattr(record, "request_id", None), getattr(record, "session_id", None)
        if request:
            where.append(f"request={request}")
        if session is not None:
            where.append(f"session={session}")
        line = super().format(record)
        return f"{line} [{' '.join(where)}]" if where else line


class Json(logging.Formatter):
    def format(self, record: logging.LogRecord) -> str:
        entry: dict[str, Any] = {
            "at": datetime.fromtimestamp(record.created, UTC).isoformat(),
            "level": record.levelname.lower(),
            "logger": record.name,
            "message": record.getMessage(),
        }
        for key in ("request_id", "session_id"):
            value = getattr(record, key, None)
            if value is not None:
                entry[key] = value
        if record.exc_info:
            entry["error"] = self.formatException(record.exc_info)
        return json.dumps(entry, separators=(",", ":"))


def config(*, fmt: str = "text", level: str = "INFO") -> dict[str, Any]:
    """A dictConfig for the app's and uvicorn's loggers (also given to uvicorn as log_config)."""
    formatter = (
        {"()": Json}
        if fmt == "json"
        else {
            "()": Text,
            "format": "%(asctime)s %(levelname)s %(name)s: %(message)s",
        }
    )
    handler = {
        "class": "logging.StreamHandler",
        "formatter": "line",
        "filters": ["context"],
        "stream": "ext://sys.stderr",
    }
    return {
        "version": 1,
        "disable_existing_loggers": False,
        "filters": {"context": {"()": Context}},
        "formatters": {"line": formatter},
        "handlers": {"line": handler},
        "loggers": {
            "insitu": {"handlers": ["line"], "level": level, "propagate": False},
            "uvicorn": {"handlers": ["line"], "level": level, "propagate": False},
            "uvicorn.access": {"handlers": ["line"], "level": "WARNING", "propagate": False},
        },
        "root": {"handlers": ["line"], "level": "WARNING"},
    }


def configure(*, fmt: str = "text", level: str = "INFO") -> dict[str, Any]:
    settings = config(fmt=fmt, level=level)
    logging.config.dictConfig(settings)
    return settings
