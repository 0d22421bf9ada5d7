"""Which utterance a participant heard last, per {action, style}, read back from the log."""

from __future__ import annotations

from datetime import UTC, datetime

from fastapi import FastAPI

from app.participants.models import Participant
from app.sessions import service
from app.sessions.kinds import Condition, Status


async def test_the_last_heard_entry_is_found_across_sessions(app: FastAPI):
    at = datetime(2026, 1, 5, tzinfo=UTC)
    async with app.state.sessionmaker() as db, db.begin():
        person = Participant(
            code="U1",
            display_name="U",
            icon="fox",
            extroversion=0.5,
            agreeableness=0.5,
            conscientiousness=0.5,
            emotional_stability=0.5,
            openness=0.5,
            activity_level=0.5,
            elaboration_self=0.5,
            elaboration_expert=0.5,
            resting_heart_rate=60,
            time_on_programme_s=0,
            runs_completed=0,
        )
        db.add(person)
        await db.flush()
        for seqs in (
            [("praise", "positive", 0), ("time", "positive", 0), ("praise", "positive", 1)],
            [("praise", "positive", 2), ("walk", "neutral", None), ("walk", "neutral", 4)],
            # the warm-up's cue: the walk action, the warm-up's line (`dialogue`)
            [("walk/warmup", "neutral", 3)],
        ):
            session = await service.create(
                db, participant_id=person.id, programme_run_id=1, condition=Condition.SUPERVISED
            )
            session.status = Status.COMPLETED.value  # past sessions: one live at a time
            await db.flush()
            for seq, (action, style, index) in enumerate(seqs, start=1):
                await service.append(
                    db,
                    session_id=session.id,
                    seq=seq,
                    at=at,
                    type="action_executed",
                    payload={
                        "action": action.split("/")[0],
                        "style": style,
                        "utterance_index": index,
                    }
                    | ({"dialogue": action.split("/")[1]} if "/" in action else {}),
                )
        pid = person.id
    async with app.state.sessionmaker() as db:
        heard = await service.last_utterances(db, participant_id=pid)
    assert heard == {
        ("praise", "positive"): 2,
        ("time", "positive"): 0,
        ("walk", "neutral"): 4,  # an older log's entry, without `dialogue`: the action's
        ("warmup", "neutral"): 3,  # not the walk's
    }
