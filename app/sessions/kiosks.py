"""Which kiosk is a live session's screen: a kiosk answers and plays only its own session.

A session's kiosk is the kiosk that started it, or, for a session started from the tablet, the
first kiosk to subscribe to it. A paired kiosk is known by its device, so it keeps its sessions
when it reconnects; an unpaired development kiosk (`kiosk: true`) by its connection, so its
seat is free again once that socket has gone. Any kiosk may still watch a session (the kiosk's
view of its events); only the session's own kiosk may answer its PRE question, move, pick, rate.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

from app.kit.roles import DeviceRole
from app.kit.state import AppState, HasState, Key
from app.realtime.connection import Encoded
from app.realtime.protocol import CommandError, Context
from app.realtime.seats import Seats
from app.sessions.desk import Desk

# Fields a kiosk may not send to `session.start`: the study's schedule decides the condition
# and the programme the run (issue 17: an unpaired kiosk started a participant as autonomous,
# week 9 run 3).
STAFF_ONLY_START = frozenset({"condition", "week", "run"})


SEATS: Key[Seats] = Key("kiosk_seats")


def seats(app: HasState) -> Seats:
    return AppState(app).setdefault(SEATS, Seats)


def refuse_overrides(context: Context, fields: set[str]) -> None:
    """A kiosk starts the scheduled condition and the next run; the fields are for staff."""
    chosen = STAFF_ONLY_START & fields
    if context.connection.role == DeviceRole.KIOSK and chosen:
        raise CommandError(
            "forbidden",
            f"a kiosk starts the study's condition and the next run; {', '.join(sorted(chosen))}"
            " are for staff on the tablet",
        )


def started(context: Context, session_id: int) -> None:
    """The kiosk that started a session is its screen."""
    if context.connection.role == DeviceRole.KIOSK:
        seats(context.app).take(session_id, context.connection)


def subscribed(context: Context, session_id: int) -> None:
    """The first kiosk to subscribe to a session nobody's kiosk holds becomes its screen."""
    table = seats(context.app)
    if context.connection.role == DeviceRole.KIOSK and table.free(session_id):
        table.take(session_id, context.connection)


T = TypeVar("T")


def playing(context: Context, desk: Desk[T], session_id: int) -> T:
    """The live session a kiosk's command is for (a move, a pick, a PRE answer), from its
    scenario's desk: looked up first, so an unknown session is `not_found` to a kiosk as to
    staff, then refused if it is another kiosk's (`own`; staff pass)."""
    found = desk.get(session_id)
    own(context, session_id)
    return found


def own(context: Context, session_id: int) -> None:
    """Refuse a kiosk's command for a session that is not its own (staff pass)."""
    connection = context.connection
    if connection.role != DeviceRole.KIOSK:
        return
    table = seats(context.app)
    if not table.holds(session_id, connection):
        raise CommandError(
            "forbidden", f"session {session_id} is another kiosk's: a kiosk answers only its own"
        )


@dataclass
class KioskView:
    """Which events a kiosk may read, as each scenario declares them at its `register`: what
    the robot says and where the task is, never anyone's data or the answers."""

    shown: set[str] = field(default_factory=set)
    hidden: dict[str, tuple[str, ...]] = field(default_factory=dict)  # fields left out
    kept: dict[str, tuple[str, ...]] = field(default_factory=dict)  # only these fields
    # What a kiosk shows of a kept event: a live one that shows what the last did is not sent
    shows: dict[str, Callable[[dict[str, Any]], Hashable]] = field(default_factory=dict)

    def show(
        self,
        events: Iterable[str],
        *,
        hiding: Mapping[str, tuple[str, ...]] | None = None,
        keeping: Mapping[str, tuple[str, ...]] | None = None,
        showing: Mapping[str, Callable[[dict[str, Any]], Hashable]] | None = None,
    ) -> None:
        """A scenario's events a kiosk may see (`hiding` some fields, or `keeping` only some;
        `showing`: what the kiosk shows of a kept one, so that one showing the same is not sent:
        issue 35, the coach's state at 2 Hz where the kiosk's clocks show whole seconds)."""
        self.shown.update(events)
        self.hidden.update(hiding or {})
        self.kept.update(keeping or {})
        self.shows.update(showing or {})

    def __call__(self, message: dict[str, Any]) -> dict[str, Any] | None:
        """The message as the kiosk may see it, or None; a published event's is made once for
        every kiosk watching it."""
        if isinstance(message, Encoded):
            return message.derived(("kiosk", id(self)), lambda: self._shaped(message))
        return self._shaped(message)

    def _shaped(self, message: dict[str, Any]) -> Encoded | None:
        event = message["event"]
        kind = event["type"]
        if kind in self.shown:
            hidden = self.hidden.get(kind)
            if hidden:
                return Encoded(message, event={k: v for k, v in event.items() if k not in hidden})
            return message if isinstance(message, Encoded) else Encoded(message)
        kept = self.kept.get(kind)
        if kept is None:
            return None
        shaped = Encoded(message, event={k: event[k] for k in kept})
        shows = self.shows.get(kind)
        if shows is not None:
            shaped.shows = shows(shaped["event"])
        return shaped


view = KioskView()
# Every scenario's runner ends its session and speaks through app/sessions/: those two are shown.
view.show({"subtitle", "session_ended"}, hiding={"session_ended": ("summary",)})
