"""`help.call`: the participant's "I need to stop" or "I need help", from the kiosk to the
instructor's tablet (issue 33, item 16: a kiosk had no way to say either).

The call is an event of the session's log, `help_called`, committed before anyone is told (the
tablet sees it as it sees every event of a session it follows). Only the session's own kiosk
may call, its authority re-checked as every command's is; the call carries no words of its own,
only which of the two it is, and a repeat of the same call within `REPEAT_S` is the call already
made (a tap held or hammered logs one event, not a hundred).
"""

from __future__ import annotations

from typing import Any, Literal

from app.kit.errors import DomainError
from app.kit.ids import Id
from app.kit.roles import KIOSK
from app.kit.state import AppState, Key
from app.realtime.protocol import Command, CommandError, Commands, Context, Registry
from app.sessions import kiosks
from app.sessions.keys import DESKS

REPEAT_S = 10.0  # the same call again this soon is the one already made, not a new event
NEEDS = ("stop", "help")

commands = Commands()


def register(registry: Registry) -> None:
    """Add `help.call` to the app's registry; its event is one the kiosk may see."""
    commands.register(registry)
    kiosks.view.show({"help_called"})


class HelpCall(Command):
    session_id: Id
    need: Literal["stop", "help"]


# Per session, per need: when (on the session's clock) the call was last logged, and its seq.
CALLS: Key[dict[tuple[int, str], tuple[float, int]]] = Key("help_calls")


def _runner(context: Context, session_id: int) -> Any:
    """The live session, whichever scenario runs it (not_found: another process may run it)."""
    for _, desk in context.state[DESKS]:
        try:
            return desk.get(session_id)
        except DomainError as error:
            if error.code != "not_found":
                raise
    raise CommandError("not_found", f"no live session {session_id}")


@commands.command("help.call", HelpCall, roles=KIOSK)
async def call_for_help(context: Context, command: HelpCall) -> dict[str, Any]:
    """Log the call, then it reaches the tablet; `seq` is the event that says it."""
    runner = _runner(context, command.session_id)
    kiosks.own(context, command.session_id)
    calls = AppState(context.app).setdefault(CALLS, dict)
    key = (command.session_id, command.need)
    async with runner.lock:
        if runner.done.is_set():
            raise CommandError("ended", f"session {command.session_id} has ended")
        now = runner.engine.clock.now()
        last = calls.get(key)
        if last is not None and now - last[0] < REPEAT_S:
            return {"need": command.need, "seq": last[1], "repeated": True}
        # No training instance rides on it, so no feature schema is stored with it (0).
        await runner.log.commit(
            [("help_called", {"need": command.need}, ())],
            at=runner.engine.clock.wall(),
            feature_schema_version=0,
        )
        calls[key] = (now, runner.log.seq)
    for other in [k for k in calls if k[0] not in _live(context)]:
        del calls[other]  # a call of a session that has ended is of no use any more
    return {"need": command.need, "seq": calls[key][1], "repeated": False}


def _live(context: Context) -> set[int]:
    return {sid for _, desk in context.state[DESKS] for sid in desk.names()}
