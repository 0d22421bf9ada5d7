"""A simulated study, made once per run: `insitu simulate`'s database with the test accounts."""

from __future__ import annotations

import asyncio
import shutil
from collections.abc import Iterator
from pathlib import Path

import pytest

from app.auth import service as staff_service
from app.db import create_engine, create_sessionmaker, transaction
from app.sessions.models import Condition
from app.scenarios.c25k.simulation.run import run
from tests.conftest import STAFF


async def _add_staff(url: str) -> None:
    engine = create_engine(url)
    async with transaction(create_sessionmaker(engine)) as session:
        for role, (email, password) in STAFF.items():
            await staff_service.create_staff(session, email=email, password=password, role=role)
    await engine.dispose()


@pytest.fixture(scope="session")
def simulated_study(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """Two simulated people, one supervised (ML-S) and one autonomous (ML-A) session each."""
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
    yield database


@pytest.fixture
def study_url(simulated_study: Path, tmp_path: Path) -> str:
    """A copy of the simulated study for one test."""
    copy = tmp_path / "study.db"
    shutil.copyfile(simulated_study, copy)
    return f"sqlite+aiosqlite:///{copy}"
