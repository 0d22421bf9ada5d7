"""The Python client's refusals: one exception type per error code of docs/protocol.md."""

from __future__ import annotations


class CommandError(Exception):
    """The server refused a command; `code` is the protocol's (docs/protocol.md, Errors). Each
    code has its own subclass (`NotFound`, `AlreadyResolved`, ...): `refusal` makes the right
    one, and a code this client does not know stays a plain CommandError."""

    code = ""

    def __init__(self, code: str, message: str) -> None:
        super().__init__(f"{code}: {message}")
        self.code = code
        self.message = message


class InvalidJson(CommandError): ...


class InvalidFormat(CommandError): ...


class TooLarge(CommandError): ...


class UnknownCommand(CommandError): ...


class Unauthorized(CommandError): ...


class Unpaired(CommandError): ...


class InternalError(CommandError): ...


class Forbidden(CommandError): ...


class NotFound(CommandError): ...


class UnknownAction(CommandError): ...


class TaskKeepsTime(CommandError): ...


class UnknownSuggestion(CommandError): ...


class AlreadyResolved(CommandError): ...


class Starting(CommandError): ...


class NotSupervised(CommandError): ...


class UnknownParticipant(CommandError): ...


class UnknownRun(CommandError): ...


class AlreadyRunning(CommandError): ...


class ScheduleComplete(CommandError): ...


class BadMode(CommandError): ...


class Heuristic(CommandError): ...


class Ended(CommandError): ...


class NothingToUndo(CommandError): ...


class TooLate(CommandError): ...


class InvalidMove(CommandError): ...


class NotRunning(CommandError): ...


class NotYourTurn(CommandError): ...


class UnknownActivity(CommandError): ...


class NothingRunning(CommandError): ...


class NothingToConfirm(CommandError): ...


class NotAsked(CommandError): ...


class InvalidRating(CommandError): ...


class OutOfRange(CommandError): ...


class LowConfidence(CommandError): ...


class ReadingFromTheFuture(CommandError):
    refuses = "future"  # a reading stamped ahead of the server's clock


class OutOfOrder(CommandError): ...


class BadTime(CommandError): ...


def _code(kind: type[CommandError]) -> str:
    """NotFound -> not_found: the class's name is the code's."""
    return "".join(f"_{c.lower()}" if c.isupper() else c for c in kind.__name__).lstrip("_")


REFUSALS: dict[str, type[CommandError]] = {
    getattr(kind, "refuses", None) or _code(kind): kind for kind in CommandError.__subclasses__()
}


def refusal(code: str, message: str) -> CommandError:
    """The exception for a refusal: its code's own class."""
    return REFUSALS.get(code, CommandError)(code, message)
