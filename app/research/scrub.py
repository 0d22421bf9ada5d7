"""Names out of exported events, field by field: the fields that hold a name, and the words
the robot said.

A participant may have been renamed: the names they had are the current one and those their
own sessions recorded when they started (`session_started` carries `display_name`, or `name`
for the tutor and the companion). In the fields that name the participant the value becomes
`[name]` (`display_name` is dropped, as before); in the fields that hold what was said, each of
those names is replaced where it stands as a whole word. Nothing else is touched: a name is never
searched for in keys, in other fields or in serialised JSON (a participant called `e` once
broke 17 of 22 payloads that way).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from typing import Any

from sqlalchemy import select
from sqlalchemy.ext.asyncio import AsyncSession

from app.participants.models import Participant
from app.sessions.models import Session, SessionEvent

NAME_MARK = "[name]"
# Event fields that are the participant's name.
NAME_FIELDS = {"session_started": ("name",)}
DROPPED = ("display_name",)
# Fields that hold what the robot said or showed, or the card told the instructor (a
# suggestion's `words`, which name the participant; docs/protocol.md, "Events").
SPOKEN_FIELDS = ("utterance", "text", "question", "words")
SAY = "say"  # in `commands` ([command, argument] pairs): the argument is spoken


class Names:
    """Each participant's names, and a whole-word pattern for them."""

    def __init__(self, names: dict[int, set[str]]) -> None:
        self._patterns: dict[int, re.Pattern[str] | None] = {
            pid: _pattern(found) for pid, found in names.items()
        }

    def pattern(self, participant_id: int) -> re.Pattern[str] | None:
        return self._patterns.get(participant_id)


def _pattern(names: Iterable[str]) -> re.Pattern[str] | None:
    words = sorted({n.strip() for n in names if n and n.strip()}, key=len, reverse=True)
    if not words:
        return None
    # Whole words: no letter, digit or underscore on either side (longest names first, so
    # "Anna Maria" goes before "Anna").
    return re.compile(r"(?<!\w)(?:" + "|".join(re.escape(w) for w in words) + r")(?!\w)")


async def names_of(db: AsyncSession, *, participant_code: str | None = None) -> Names:
    """Every name each participant (or the one with this code) has had."""
    found: dict[int, set[str]] = {}
    people = select(Participant.id, Participant.display_name)
    started = (
        select(Session.participant_id, SessionEvent.payload)
        .join(Session, Session.id == SessionEvent.session_id)
        .where(SessionEvent.type == "session_started")
    )
    if participant_code is not None:
        people = people.where(Participant.code == participant_code)
        started = started.join(Participant, Participant.id == Session.participant_id).where(
            Participant.code == participant_code
        )
    for pid, name in await db.execute(people):
        found.setdefault(pid, set()).add(name)
    for pid, payload in await db.execute(started):
        for key in ("display_name", "name"):
            value = payload.get(key) if isinstance(payload, dict) else None
            if isinstance(value, str):
                found.setdefault(pid, set()).add(value)
    return Names(found)


def scrub(event_type: str, payload: dict[str, Any], pattern: re.Pattern[str] | None) -> Any:
    """The payload with the participant's names out of its name and speech fields."""
    clean = {k: v for k, v in payload.items() if k not in DROPPED}
    for key in NAME_FIELDS.get(event_type, ()):
        if key in clean:
            clean[key] = NAME_MARK
    if pattern is None:
        return clean
    for key in SPOKEN_FIELDS:
        if isinstance(clean.get(key), str):
            clean[key] = pattern.sub(NAME_MARK, clean[key])
    commands = clean.get("commands")
    if isinstance(commands, list):
        clean["commands"] = [
            [c[0], pattern.sub(NAME_MARK, c[1])]
            if isinstance(c, list) and len(c) == 2 and c[0] == SAY and isinstance(c[1], str)
            else c
            for c in commands
        ]
    return clean
