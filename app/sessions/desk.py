"""A scenario's desk: its live sessions in this process, behind one protocol (start, get,
stop_all, busy) for the three scenarios, and `Desks`, every desk of the app, which says who is
in a live session whichever scenario runs it (one live session per participant)."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, ClassVar, Generic, Protocol, TypeVar

from sqlalchemy.exc import IntegrityError
from sqlalchemy.ext.asyncio import AsyncSession

from app.kit.errors import DomainError
from app.participants.models import Participant
from app.sessions.engine import Engine
from app.sessions.kinds import Scenario, Status
from app.sessions.models import Session
from app.sessions.scenario import Event, ScenarioRunner, stop_every

T_co = TypeVar("T_co", covariant=True)


class Desk(Protocol[T_co]):
    """What the app and the other scenarios need of any scenario's desk (`T_co`: its runner)."""

    def busy(self) -> set[int]:
        """The participants in one of this desk's live sessions."""
        ...

    def get(self, session_id: int) -> T_co: ...

    def runs(self, session_id: int) -> bool:
        """Whether this session is one of this desk's live ones, here."""
        ...

    def names(self) -> dict[int, str]:
        """Each live session's id here and its participant's name (the robot page's picker)."""
        ...

    async def stop_all(self, *, reason: str) -> None: ...


@dataclass
class Desks:
    """Every scenario's desk, by scenario: what the app shares as `DESKS` (app/sessions/keys.py)."""

    by_scenario: dict[str, Desk[Any]] = field(default_factory=dict)

    def add(self, scenario: str, desk: Desk[Any]) -> None:
        self.by_scenario[scenario] = desk

    def busy(self) -> set[int]:
        """Participants in a live session of any scenario here."""
        return set().union(*(desk.busy() for desk in self.by_scenario.values()))

    def runs(self, session_id: int) -> bool:
        """Whether a session of any scenario is live in this process (a relayed command for
        it is this process's to answer)."""
        return any(desk.runs(session_id) for desk in self.by_scenario.values())

    def __iter__(self) -> Iterator[tuple[str, Desk[Any]]]:
        return iter(self.by_scenario.items())


R = TypeVar("R", bound="DeskRunner[Any]")


@dataclass
class ScenarioDesk(Generic[R]):
    """What the tutor's and the companion's desks share; each is a dataclass that adds its
    settings."""

    scenario: ClassVar[Scenario]
    refusal: ClassVar[type[DomainError]]  # the scenario's own refusal, e.g. TutorError
    engine: Engine
    live: dict[int, R] = field(default_factory=dict)
    # The app's; None: a desk alone (its own and the coach's sessions).
    desks: Desks | None = field(default=None, kw_only=True)

    def __post_init__(self) -> None:
        if self.desks is not None:
            self.desks.add(self.scenario.value, self)

    def busy(self) -> set[int]:
        return {r.participant_id for r in self.live.values()}

    def names(self) -> dict[int, str]:
        return {r.id: r.name for r in self.live.values()}

    def everyone_busy(self) -> set[int]:
        if self.desks is not None:
            return self.desks.busy()
        return self.busy() | {r.participant_id for r in self.engine.live.values()}

    def runs(self, session_id: int) -> bool:
        return session_id in self.live

    def get(self, session_id: int) -> R:
        runner = self.live.get(session_id)
        if runner is None:
            raise self.refusal("not_found", f"no live {self.scenario.value} session {session_id}")
        return runner

    async def stop_all(self, *, reason: str) -> None:
        await stop_every(list(self.live.values()), reason=reason)

    async def run(self, runner: R) -> R:
        """Keep the new session's runner, log its start, and set its loop going."""
        self.live[runner.id] = runner
        await runner.begin()
        runner.launch()
        return runner

    def refuse_if_busy(self, participant_id: int) -> None:
        if participant_id in self.everyone_busy():
            raise self.refusal(
                "already_running", f"participant {participant_id} is in a session now"
            )

    async def participant(self, db: AsyncSession, participant_id: int) -> Participant:
        participant = await db.get(Participant, participant_id)
        if participant is None:
            raise self.refusal("unknown_participant", f"no participant {participant_id}")
        return participant

    async def open(self, db: AsyncSession, *, participant_id: int, condition: str) -> Session:
        """The session's row, running from now; the database refuses a second live session
        for the participant (issue 17's partial unique index), whichever process starts it."""
        session = Session(
            participant_id=participant_id,
            scenario=self.scenario.value,
            condition=condition,
            status=Status.RUNNING.value,
            started_at=self.engine.clock.wall(),
        )
        db.add(session)
        try:
            await db.flush()
        except IntegrityError as error:  # one live session per participant (the database's)
            raise self.refusal(
                "already_running", f"participant {participant_id} is in a session now"
            ) from error
        return session


class Machine(Protocol):
    """A scenario's pure state machine as its runner drives it: its methods return events."""

    done: bool

    def start(self, now: float) -> list[Event]: ...

    def tick(self, now: float) -> list[Event]: ...


M = TypeVar("M", bound=Machine)


class DeskRunner(ScenarioRunner, Generic[M]):
    """The runner of a session its desk keeps while it runs (the tutor's, the companion's): it
    drives the scenario's state machine, leaves the desk when it closes, and its log opens with
    `session_started`."""

    def __init__(
        self, desk: ScenarioDesk[Any], *, session: Session, participant: Participant, machine: M
    ) -> None:
        super().__init__(
            desk.engine,
            session=session,
            participant_id=participant.id,
            name=participant.display_name,
            on_close=lambda sid: desk.live.pop(sid, None),
        )
        self.machine = machine
        self.scenario = desk.scenario
        self.refusal = desk.refusal  # the scenario's own, e.g. TutorError

    def tick(self, now: float) -> list[Event]:
        return self.machine.tick(now)

    @property
    def finished(self) -> bool:
        return self.machine.done

    def closed_error(self) -> Exception:
        return self.refusal("not_running", "the session has ended")

    async def begin(self) -> None:
        started: Event = ("session_started", {"scenario": self.scenario.value, "name": self.name})
        await self.apply(lambda now: [started, *self.machine.start(now)])
