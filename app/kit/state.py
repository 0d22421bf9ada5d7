"""The application's shared objects, typed: each under a `Key[T]` that the part owning `T`
declares (after Home Assistant's `HassKey`), so `state[HUB]` is a `Hub` to mypy.

One object cannot name every type: its readers sit on floors 4 to 12 of the part map and the
types on floors 2 to 11, and a part imports only lower floors. So a part that needs something of
a higher floor declares a key of its own, typed by a small protocol or a callable (the sensors'
`READING_SINKS`, the participants' `BUSY`), and the app fills it at start (`app/main.py`).
The values live in Starlette's `app.state` under the keys' names: one store, written at start,
read through the keys everywhere in `app/`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Generic, Protocol, TypeVar, cast

T = TypeVar("T")


class Key(Generic[T]):
    """The name of one shared object and, to the type checker, its type."""

    __slots__ = ("name",)

    def __init__(self, name: str) -> None:
        self.name = name

    def __repr__(self) -> str:
        return f"Key({self.name!r})"


class HasState(Protocol):
    """A Starlette or FastAPI app: what the state is kept in."""

    state: Any


class AppState:
    """An app's shared objects, read and written through typed keys."""

    __slots__ = ("_store",)

    def __init__(self, app: HasState) -> None:
        self._store = app.state

    def __getitem__(self, key: Key[T]) -> T:
        try:
            return cast(T, getattr(self._store, key.name))
        except AttributeError:  # set at start: the app has not started, or not that part
            raise LookupError(f"the app's state has no {key.name!r} yet") from None

    def __setitem__(self, key: Key[T], value: T) -> None:
        setattr(self._store, key.name, value)

    def __contains__(self, key: Key[Any]) -> bool:
        return hasattr(self._store, key.name)

    def get(self, key: Key[T]) -> T | None:
        """The object, or None before the part that makes it has started."""
        return cast(T | None, getattr(self._store, key.name, None))

    def setdefault(self, key: Key[T], make: Callable[[], T]) -> T:
        """The object, made on first use (a part's own per-app bookkeeping)."""
        if key not in self:
            self[key] = make()
        return self[key]
