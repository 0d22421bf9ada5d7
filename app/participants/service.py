"""Participants: list, create, read, update, delete, and the dynamic record after a run."""

from __future__ import annotations

from collections.abc import Callable, Sequence

from sqlalchemy import select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.ext.asyncio import AsyncSession

from app.participants.models import Participant
from app.participants.record import DynamicRecord, after_run
from app.participants.schemas import ParticipantCreate, ParticipantUpdate


class DuplicateCode(ValueError):
    """Another participant already has this code."""


class PictureTaken(ValueError):
    """Another participant has the same picture and initial: the kiosk's tile for both would be
    the same (issue 33, item 12)."""

    def __init__(self, icon: str, initial: str, code: str) -> None:
        super().__init__(
            f"participant {code} already has the {icon} with the initial {initial}: the kiosk"
            " could not tell them apart, so pick another picture"
        )


class HasSessions(ValueError):
    """The participant has sessions on record; their log must not lose its subject."""


async def list_participants(session: AsyncSession) -> Sequence[Participant]:
    """Every participant, by code."""
    return (await session.scalars(select(Participant).order_by(Participant.code))).all()


async def get(session: AsyncSession, participant_id: int) -> Participant | None:
    """One participant, or None."""
    return await session.get(Participant, participant_id)


async def _code_taken(session: AsyncSession, *, code: str, other_than: int | None = None) -> bool:
    query = select(Participant.id).where(Participant.code == code)
    if other_than is not None:
        query = query.where(Participant.id != other_than)
    return (await session.scalar(query)) is not None


def initial(name: str) -> str:
    """The first letter of a name, as the kiosk shows it under the picture (frontend/people.js)."""
    return name.strip()[:1].upper()


async def refuse_taken_picture(
    session: AsyncSession, *, icon: str, name: str, other_than: int | None = None
) -> None:
    """Refuse a picture another participant has with the same initial: the kiosk shows a
    picture and an initial, never a name, so those two must tell people apart. Pictures alone
    are 25: a gym (and the 500-session bench) has more people than that. The API's enrolment
    asks this; headless simulations, whose people no kiosk shows, do not."""
    query = select(Participant.code, Participant.display_name).where(Participant.icon == icon)
    if other_than is not None:
        query = query.where(Participant.id != other_than)
    for code, other in (await session.execute(query)).all():
        if initial(other) == initial(name):
            raise PictureTaken(icon, initial(name), code)


async def create(session: AsyncSession, *, data: ParticipantCreate) -> Participant:
    """A new participant with an empty dynamic record; refuses a taken code."""
    if await _code_taken(session, code=data.code):
        raise DuplicateCode(data.code)
    participant = Participant(**data.model_dump(), time_on_programme_s=0.0, runs_completed=0)
    await _write(session, data.code, lambda: session.add(participant))
    return participant


async def _write(
    session: AsyncSession, code: str, change: Callable[[], None], *, other_than: int | None = None
) -> None:
    """Make the change and write it in a savepoint (made inside it: `begin_nested` would write
    a change made before it outside); a code another request took since it was checked is a
    DuplicateCode too (one code sent twice at once: the second was a 500)."""
    try:
        async with session.begin_nested():
            change()
            await session.flush()
    except IntegrityError as error:
        if await _code_taken(session, code=code, other_than=other_than):
            raise DuplicateCode(code) from error
        raise  # another constraint: the schema should have refused it, so a bug to see


async def update(
    session: AsyncSession, *, participant: Participant, data: ParticipantUpdate
) -> Participant:
    """Apply the fields that were sent; refuses a code another participant has, and (for a
    new picture or name) a picture and initial another participant has."""
    changes = data.model_dump(exclude_unset=True)
    if changes.get("code") is not None and await _code_taken(
        session, code=changes["code"], other_than=participant.id
    ):
        raise DuplicateCode(changes["code"])
    if "icon" in changes or "display_name" in changes:
        await refuse_taken_picture(
            session,
            icon=changes.get("icon", participant.icon),
            name=changes.get("display_name", participant.display_name),
            other_than=participant.id,
        )

    def apply() -> None:
        for field, value in changes.items():
            setattr(participant, field, value)

    code, own = changes.get("code") or participant.code, participant.id
    await _write(session, code, apply, other_than=own)
    return participant


async def delete(session: AsyncSession, *, participant: Participant) -> None:
    """Remove a participant who has no sessions: the sessions' `RESTRICT` foreign key refuses
    the others, so this part need not know what a session is."""
    try:
        async with session.begin_nested():  # a refused delete undoes only itself
            await session.delete(participant)
            await session.flush()
    except IntegrityError as error:
        raise HasSessions(participant.code) from error


async def record_run(
    session: AsyncSession,
    *,
    participant: Participant,
    seconds: float,
    mean_speed_kmh: float,
    top_speed_kmh: float,
) -> Participant:
    """Fold a finished run into the participant's dynamic record."""
    updated = after_run(
        DynamicRecord(
            participant.time_on_programme_s,
            participant.average_speed_kmh,
            participant.best_speed_kmh,
            participant.runs_completed,
        ),
        seconds=seconds,
        mean_speed_kmh=mean_speed_kmh,
        top_speed_kmh=top_speed_kmh,
    )
    participant.time_on_programme_s = updated.time_on_programme_s
    participant.average_speed_kmh = updated.average_speed_kmh
    participant.best_speed_kmh = updated.best_speed_kmh
    participant.runs_completed = updated.runs_completed
    await session.flush()
    return participant
