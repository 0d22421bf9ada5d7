"""A simulated study, made once per run: `insitu simulate`'s database with the test accounts."""

from __future__ import annotations

import asyncio
import shutil
from collections.abc import Iterator
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any

import pytest
from sqlalchemy import insert, select

from app.db import create_engine, create_sessionmaker, transaction
from app.participants.models import Participant
from app.scenarios.c25k.simulation.run import run
from app.scenarios.companion.models import SurveyRating
from app.scenarios.nonogram.puzzles import EMPTY
from app.scenarios.nonogram.simulation import STEP_S, make_solver
from app.scenarios.nonogram.tutor import Tutor, TutorCondition
from app.sessions.kinds import Condition
from app.sessions.models import Session, SessionEvent
from tests.conftest import add_test_staff

T0 = datetime(2026, 2, 2, 10, tzinfo=UTC)
# The companion user's survey and the rewards their sessions logged, in order. Eq. 3 with
# alpha 0.5 from Q = 5: animals 5 -> 3: 4.0, then -> 1: 2.5; noise 5 -> 0: 2.5; the rest stay 5.
SURVEY = {"animals": 2, "noise": 1, "latin": 4}
REWARDS = [("animals", 3.0), ("noise", 0.0), ("animals", 1.0)]
Q_BEFORE_AFTER = [(5.0, 4.0, 1), (5.0, 2.5, 1), (4.0, 2.5, 2)]  # and the activity's updates
LEARNED = {"animals": 2.5, "noise": 2.5, "latin": 5.0}


def _tutored(seed: int) -> tuple[list[tuple[str, dict[str, Any]]], dict[str, Any], float]:
    """One simulated solver through paper 001's protocol with the tutor's own state machine:
    every event it gives, its summary and the seconds it took."""
    solver = make_solver(seed)
    tutor = Tutor(condition=TutorCondition.PERSONALISED, seed=seed)
    now = 0.0
    logged = [(now, *e) for e in tutor.start(now)]
    due = now + solver.gap()
    while not tutor.done:
        now += STEP_S
        events = tutor.tick(now)
        if now >= due:
            r, c, mark = solver.next_move(tutor)
            if mark == "fill" and tutor.board[r][c] == EMPTY:
                mark = "fill"
            events += tutor.move(now, row=r, column=c, mark=mark)
            due = now + solver.gap()
        for kind, payload in events:
            if kind == "support_given":
                solver.supported(payload["category"])
        logged += [(now, k, p) for k, p in events]
    return [(k, {**p, "_at": t}) for t, k, p in logged], tutor.summary(), now


async def _other_scenarios(url: str) -> None:
    """A nonogram session and a companion user beside the C25K sessions, for their datasets."""
    engine = create_engine(url)
    async with transaction(create_sessionmaker(engine)) as db:
        pid = await db.scalar(select(Participant.id).where(Participant.code == "S001"))
        events, summary, seconds = _tutored(seed=3)
        tutored = Session(
            participant_id=pid,
            scenario="nonogram",
            condition="personalised",
            status="completed",
            started_at=T0,
            ended_at=T0 + timedelta(seconds=seconds),
            summary=summary,
        )
        companion = Session(
            participant_id=pid,
            scenario="companion",
            condition="explicit",
            status="completed",
            started_at=T0 + timedelta(hours=1),
            summary={"seconds": 1200.0},
        )
        db.add_all([tutored, companion])
        await db.flush()
        opening = ("session_started", {"scenario": "nonogram", "name": "[name]", "_at": 0.0})
        rows = [
            {
                "session_id": tutored.id,
                "seq": n,
                "at": T0 + timedelta(seconds=payload.pop("_at")),
                "type": kind,
                "payload": payload,
            }
            for n, (kind, payload) in enumerate([opening, *events], start=1)
        ]
        rows += [
            {
                "session_id": companion.id,
                "seq": n,
                "at": T0 + timedelta(hours=1, minutes=n),
                "type": "q_updated",
                "payload": {
                    **{"activity": activity, "by": "user", "completed": True},
                    **{"execution_s": 60.0, "typical_time": True, "asked": True},
                    **{"explicit": reward, "implicit": None, "reward": reward},
                    **{"q_before": before, "q_after": after, "updates": count},
                },
            }
            for n, ((activity, reward), (before, after, count)) in enumerate(
                zip(REWARDS, Q_BEFORE_AFTER, strict=True), start=1
            )
        ]
        await db.execute(insert(SessionEvent), rows)
        db.add_all(
            SurveyRating(participant_id=pid, activity=a, rating=r) for a, r in SURVEY.items()
        )
    await engine.dispose()


async def _add_staff(url: str) -> None:
    engine = create_engine(url)
    async with transaction(create_sessionmaker(engine)) as session:
        await add_test_staff(session)
    await engine.dispose()


@pytest.fixture(scope="session")
def simulated_study(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """Two simulated people, one supervised (ML-S) and one autonomous (ML-A) session each; the
    first also tutored at nonograms once and a companion user (explicit feedback)."""
    out = tmp_path_factory.mktemp("study")
    run(
        participants_n=2,
        sessions=1,
        autonomous=1,
        condition=Condition.SUPERVISED,
        seed=0,
        out=out,
        quiet=True,
    )
    database = out / "insitu.db"
    asyncio.run(_add_staff(f"sqlite+aiosqlite:///{database}"))
    asyncio.run(_other_scenarios(f"sqlite+aiosqlite:///{database}"))
    yield database


@pytest.fixture
def study_url(simulated_study: Path, tmp_path: Path) -> str:
    """A copy of the simulated study for one test."""
    copy = tmp_path / "study.db"
    shutil.copyfile(simulated_study, copy)
    return f"sqlite+aiosqlite:///{copy}"
