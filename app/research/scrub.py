"""Names out of exported events, field by field: the fields that hold a name, the words the
robot said, and the words staff typed.

A participant may have been renamed: the names they had are the current one and those their
own sessions recorded when they started (`session_started` carries `display_name`, or `name`
for the tutor and the companion). In the fields that name the participant the value becomes
`[name]` (`display_name` is dropped, as before); in the fields that hold what was said, each of
those names is replaced where it stands as a whole word. The words staff typed (a stop reason)
may name anyone, so every participant's names are taken out of them. Nothing else is touched: a
name is never searched for in keys, in other fields or in serialised JSON (a participant called
`e` once broke 17 of 22 payloads that way). Every string an export carries is in one of these
lists or in `FIXED` (a value of a fixed list, a code, an id, a time); a test fails on one that is
in none (tests/research/test_scrubbed.py).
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
# Fields that hold words a person typed (`session.stop`'s reason) or that may quote them (a
# robot's error, which may quote what it was to say): every participant's names come out.
TYPED_FIELDS = {"session_ended": ("reason",), "robot_error": ("message",)}
# Columns of the tabular exports that hold typed words, scrubbed as TYPED_FIELDS.
TYPED_COLUMNS = {"sessions": ("end_reason",)}
# Every other string field of a logged event (by its key, at any depth) and of an export's
# columns: a value of a fixed list (styles, outcomes, kinds, activities, rules, conditions), a
# code, an id or a time, written by the server and never by a person.
FIXED = frozenset(
    {
        *("at", "type", "action_type", "style", "action", "origin", "outcome", "validation"),
        *("mode", "pre", "kind", "label", "learner", "condition", "scenario", "status", "id"),
        *("segment_kind", "eye_colour", "dialogue", "command", "answer", "answers", "robot"),
        *("phase", "puzzle_id", "level", "mark", "by", "rule", "category", "arm", "reason"),
        *("activity", "source", "cell", "owner", "cause", "missing", "categories", "name"),
        *("participant_code", "started_at", "ended_at", "created_at", "event", "learned"),
        *("row_state", "column_state", "rows_state", "columns_state", "turn", "running"),
        *("suggestion_id", "payload", "state", "feature_schema_version", "pending"),
        *("why", "row", "column", "policy"),  # the learner's figures; a tutor's clue; Exp3
    }
)


class Names:
    """Each participant's names, and a whole-word pattern for them and for everyone's."""

    def __init__(self, names: dict[int, set[str]]) -> None:
        self._patterns: dict[int, re.Pattern[str] | None] = {
            pid: _pattern(found) for pid, found in names.items()
        }
        self.anyone = _pattern(n for found in names.values() for n in found)

    def pattern(self, participant_id: int) -> re.Pattern[str] | None:
        return self._patterns.get(participant_id)

    def typed(self, text: Any) -> Any:
        """Words a person typed, with every participant's names out of them."""
        if not isinstance(text, str) or self.anyone is None:
            return text
        return self.anyone.sub(NAME_MARK, text)


def _pattern(names: Iterable[str]) -> re.Pattern[str] | None:
    words = sorted({n.strip() for n in names if n and n.strip()}, key=len, reverse=True)
    if not words:
        return None
    # Whole words: no letter, digit or underscore on either side (longest names first, so
    # "Anna Maria" goes before "Anna").
    return re.compile(r"(?<!\w)(?:" + "|".join(re.escape(w) for w in words) + r")(?!\w)")


async def names_of(db: AsyncSession) -> Names:
    """Every name each participant has had (all of them: typed words may name anyone)."""
    found: dict[int, set[str]] = {}
    people = select(Participant.id, Participant.display_name)
    started = (
        select(Session.participant_id, SessionEvent.payload)
        .join(Session, Session.id == SessionEvent.session_id)
        .where(SessionEvent.type == "session_started")
    )
    for pid, name in await db.execute(people):
        found.setdefault(pid, set()).add(name)
    for pid, payload in await db.execute(started):
        for key in ("display_name", "name"):
            value = payload.get(key) if isinstance(payload, dict) else None
            if isinstance(value, str):
                found.setdefault(pid, set()).add(value)
    return Names(found)


def scrub(event_type: str, payload: dict[str, Any], names: Names, participant_id: int) -> Any:
    """The payload with the participant's names out of its name and speech fields, and
    everyone's out of the words staff typed."""
    clean = {k: v for k, v in payload.items() if k not in DROPPED}
    for key in NAME_FIELDS.get(event_type, ()):
        if key in clean:
            clean[key] = NAME_MARK
    for key in TYPED_FIELDS.get(event_type, ()):
        if key in clean:
            clean[key] = names.typed(clean[key])
    pattern = names.pattern(participant_id)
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
