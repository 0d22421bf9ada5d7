"""The coach's desk, with the protocol of the tutor's and the companion's desks (start, get,
stop_all, busy): its runners live in the shared engine, which leases and relearn read."""

from __future__ import annotations

from dataclasses import dataclass

from app.kit.state import Key
from app.scenarios.c25k import live
from app.scenarios.c25k.desk import runner, runners
from app.scenarios.c25k.runner import SessionRunner
from app.sessions.desk import Desks
from app.sessions.engine import Engine
from app.sessions.kinds import Condition, Scenario


@dataclass
class CoachDesk:
    """Every live coach session of this process."""

    engine: Engine
    desks: Desks | None = None

    def __post_init__(self) -> None:
        if self.desks is not None:
            self.desks.add(Scenario.C25K.value, self)

    def busy(self) -> set[int]:
        return {r.participant_id for r in runners(self.engine)}

    def runs(self, session_id: int) -> bool:
        return runner(self.engine, session_id) is not None

    def names(self) -> dict[int, str]:
        return {r.id: r.name for r in runners(self.engine)}

    def get(self, session_id: int) -> SessionRunner:
        found = runner(self.engine, session_id)
        if found is None:  # not_found: another process may run it (the registry relays it)
            raise live.SessionError("not_found", f"no live session {session_id}")
        return found

    async def start(
        self,
        *,
        participant_id: int,
        condition: Condition | None = None,
        week: int | None = None,
        run: int | None = None,
    ) -> SessionRunner:
        elsewhere = frozenset(self.desks.busy() if self.desks is not None else ())
        return await live.start(
            self.engine,
            participant_id=participant_id,
            condition=condition,
            week=week,
            run=run,
            elsewhere=elsewhere,
        )

    async def stop_all(self, *, reason: str) -> None:
        await live.stop_all(self.engine, reason=reason)


COACH: Key[CoachDesk] = Key("coach")  # the app's coach desk, set when it starts
