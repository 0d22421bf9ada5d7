"""One kind of refusal for every part: a stable `code` for clients and a message for people.

The websocket registry turns any `DomainError` a handler lets through into an error envelope
(`app/realtime/protocol.py`), and the REST app into a 409 with the same code and message
(`app/main.py`); a part raises its own subclass and translates nothing itself."""

from __future__ import annotations


class DomainError(ValueError):
    """A command the domain refuses; `code` is the envelope's error code."""

    def __init__(self, code: str, message: str) -> None:
        super().__init__(message)
        self.code = code
