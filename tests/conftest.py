"""Shared fixtures: a migrated database on SQLite and on PostgreSQL, the app, an HTTP client."""

from __future__ import annotations

import asyncio
import os
import shutil
import tempfile
import uuid
from collections.abc import AsyncIterator, Awaitable, Iterator
from pathlib import Path

import asyncpg
import httpx
import pytest
from argon2 import PasswordHasher
from fastapi import FastAPI
from sqlalchemy.ext.asyncio import AsyncSession

from app import migrate
from app.auth import passwords
from app.auth import service as staff_service
from app.auth.models import Role
from app.auth.passwords import hash_password
from app.db import create_engine, create_sessionmaker, transaction
from app.main import create_app
from app.seeding import seed_empty
from app.settings import AuthSettings, Settings, WebSettings

POSTGRES_ADMIN_DSN = os.environ.get(
    "APP_TEST_POSTGRES_DSN", "postgresql://postgres@127.0.0.1:5432/postgres"
)
TEST_SECRET = "test-secret-that-is-long-enough-for-hs256-0123456789"
TEST_HOSTS = ("testserver", "insitu.test")
IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")
# The SQLite test databases live in memory-backed files where the machine has them: the app
# still runs them in WAL mode with synchronous=FULL (tests/test_settings.py pins that on a
# disk), but an fsync there costs nothing, and a live session commits every tick (a week-1
# session end to end waited on 3,600 of them).
MEMORY = "/dev/shm" if os.access("/dev/shm", os.W_OK) else None


def _admin_connect() -> Awaitable[asyncpg.Connection]:
    return asyncpg.connect(POSTGRES_ADMIN_DSN, timeout=5)


def _postgres_url(name: str) -> str:
    base = POSTGRES_ADMIN_DSN.rsplit("/", 1)[0].replace("postgresql://", "postgresql+asyncpg://")
    return f"{base}/{name}"


async def _create_postgres_database(*, template: str | None = None) -> str:
    """A new PostgreSQL database (empty, or a copy of `template`); its name."""
    name = f"insitu_test_{uuid.uuid4().hex[:12]}"
    try:
        admin = await _admin_connect()
    except (OSError, asyncpg.PostgresError) as error:
        if IN_CI:
            pytest.fail(f"CI must run the database tests on PostgreSQL: {error}")
        pytest.skip(f"no PostgreSQL at {POSTGRES_ADMIN_DSN}: {error}")
    suffix = f' TEMPLATE "{template}"' if template else ""
    await admin.execute(f'CREATE DATABASE "{name}"{suffix}')
    # A commit waits for no WAL flush (a setting of the database, not copied from a template):
    # what one connection committed is seen by every other at once as before; only a crash of
    # the PostgreSQL server itself could lose the newest commits, and no test makes one. Each
    # tick of a live session commits: a week-1 session's 3,600 flushes waited on the disk.
    await admin.execute(f'ALTER DATABASE "{name}" SET synchronous_commit = off')
    await admin.close()
    return name


async def _drop_postgres_database(name: str) -> None:
    admin = await _admin_connect()
    await admin.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')
    await admin.close()


@pytest.fixture(params=["sqlite", "postgres"])
def backend(request: pytest.FixtureRequest) -> str:
    """Each database test runs on SQLite and on PostgreSQL."""
    return str(request.param)


@pytest.fixture
async def empty_database_url(backend: str, tmp_path: Path) -> AsyncIterator[str]:
    """The URL of an empty database."""
    if backend == "sqlite":
        yield f"sqlite+aiosqlite:///{tmp_path / 'insitu.db'}"
        return
    name = await _create_postgres_database()
    try:
        yield _postgres_url(name)
    finally:
        await _drop_postgres_database(name)


STAFF = {
    Role.INSTRUCTOR: ("instructor@test.lab", "instructor-pass"),
    Role.RESEARCHER: ("researcher@test.lab", "researcher-pass"),
    Role.ADMIN: ("admin@test.lab", "admin-pass-123"),
}


# The test accounts' hashes: argon2id at its least cost. A sign-in verifies with the stored hash's
# own parameters, so the suite's ~hundreds of sign-ins cost microseconds, not ~190 ms of a core
# each; new accounts still get the production parameters (tests/test_auth.py pins them), and
# so do the test accounts of a test marked `production_hashes` (the abuse rows, which time them),
# and the hash an unknown email is verified against.
CHEAP_HASHER = PasswordHasher(time_cost=1, memory_cost=8, parallelism=1)


CHEAP_DUMMY = CHEAP_HASHER.hash("insitu-no-such-account")


@pytest.fixture(autouse=True)
def cheap_unknown_emails(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> None:
    """An unknown email costs what the suite's known ones do: one cheap verification."""
    if request.node.get_closest_marker("production_hashes") is None:
        monkeypatch.setattr(passwords, "dummy_hash", lambda: CHEAP_DUMMY)


async def add_test_staff(session: AsyncSession) -> None:
    """One staff account per role (`STAFF`), hashed cheaply."""
    for role, (email, password) in STAFF.items():
        account = await staff_service.create_staff(
            session, email=email, password=password, role=role
        )
        account.password_hash = CHEAP_HASHER.hash(password)


async def _fill_template(url: str) -> None:
    await asyncio.to_thread(migrate.upgrade, url)
    engine = create_engine(url)
    async with transaction(create_sessionmaker(engine)) as session:
        await seed_empty(session, demo=False)
        await add_test_staff(session)
    await engine.dispose()


@pytest.fixture(scope="session")
def templates(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, str]]:
    """Migrated, seeded databases made once per run; each test gets a copy.

    Migrating and hashing three passwords per test would cost most of the suite's time.
    """
    made: dict[str, str] = {}
    sqlite_file = tmp_path_factory.mktemp("template") / "template.db"
    asyncio.run(_fill_template(f"sqlite+aiosqlite:///{sqlite_file}"))
    made["sqlite"] = str(sqlite_file)
    yield made
    if "postgres" in made:
        asyncio.run(_drop_postgres_database(made["postgres"]))


async def _production_hashes(url: str) -> None:
    """The test accounts hashed again with the production parameters (`production_hashes`)."""
    engine = create_engine(url)
    async with transaction(create_sessionmaker(engine)) as session:
        for email, password in STAFF.values():
            account = await staff_service.get_by_email(session, email=email)
            assert account is not None
            account.password_hash = await asyncio.to_thread(hash_password, password)
    await engine.dispose()


@pytest.fixture
async def database_url(
    backend: str, templates: dict[str, str], tmp_path: Path, request: pytest.FixtureRequest
) -> AsyncIterator[str]:
    """A migrated database holding the programme and one staff account per role."""
    production = request.node.get_closest_marker("production_hashes") is not None
    if backend == "sqlite":
        folder = Path(tempfile.mkdtemp(prefix="insitu-test-", dir=MEMORY)) if MEMORY else tmp_path
        copy = folder / "insitu.db"
        shutil.copyfile(templates["sqlite"], copy)
        url = f"sqlite+aiosqlite:///{copy}"
        try:
            if production:
                await _production_hashes(url)
            yield url
        finally:
            if MEMORY:
                shutil.rmtree(folder, ignore_errors=True)
        return
    if "postgres" not in templates:
        name = await _create_postgres_database()
        await _fill_template(_postgres_url(name))
        templates["postgres"] = name
    name = await _create_postgres_database(template=templates["postgres"])
    try:
        url = _postgres_url(name)
        if production:
            await _production_hashes(url)
        yield url
    finally:
        await _drop_postgres_database(name)


def make_settings(database_url: str, **overrides: object) -> Settings:
    """Test settings: the test environment with a secret of its own."""
    values: dict[str, object] = {
        "environment": "test",
        "database_url": database_url,
        "auth": AuthSettings(secret_key=TEST_SECRET),
        # httpx's ASGI clients ask for these (the fixture's base_url, httpx's default)
        "web": WebSettings(allowed_hosts=[*WebSettings().allowed_hosts, *TEST_HOSTS]),
    }
    values.update(overrides)
    return Settings.model_validate(values)


@pytest.fixture
async def app(database_url: str) -> AsyncIterator[FastAPI]:
    """The app on that database."""
    application = create_app(make_settings(database_url))
    yield application
    await application.state.database.dispose()


@pytest.fixture
async def client(app: FastAPI) -> AsyncIterator[httpx.AsyncClient]:
    transport = httpx.ASGITransport(app=app)
    async with httpx.AsyncClient(transport=transport, base_url="http://insitu.test") as http:
        yield http


async def sign_in(client: httpx.AsyncClient, role: Role) -> dict[str, str]:
    """Authorization headers for the test account of `role`."""
    email, password = STAFF[role]
    answer = await client.post("/api/auth/login", data={"username": email, "password": password})
    assert answer.status_code == 200, answer.text
    return {"Authorization": f"Bearer {answer.json()['access_token']}"}


ROOT = Path(__file__).resolve().parent.parent
# The tests that hold something to the real clock: a gap between 2 Hz states, a latency, a count
# of beats in a wall-clock window, a deadline of a second or two. `make test` runs the rest on
# two workers, then these in a second pytest with no worker beside them (`alone`), so that the
# other worker's CPU is never in what they time. A file, or one test of a file by name.
ALONE = {
    "tests/test_abuse.py": "issue 31's rows: no gap over HELD_S between states under attack",
    "tests/test_abuse_replay.py": "replays read slowly on the real clock, within bounds",
    "tests/test_abuse_bounds.py": "a 16 MiB body ruled out within 2 s of wall time",
    "tests/test_chaos.py": "20 s of chaos per database: no gap over 1.5 s in the 2 Hz beat",
    "tests/test_takeover.py": "kill -9 to session_resumed, and a bench's beats on two processes",
    "tests/test_handover.py": "SIGTERM to session_resumed on the other process within 3 s",
    "tests/test_redis_relay_takeover.py": "a relayed command answered within CLAIM_S + 1 s",
    "tests/test_redis_hub.py": "a busy owner held for CLAIM_S + 1 s, answered once",
    "tests/test_socket_authority.py": "a 4 s token must still be valid when `auth` is answered",
    "tests/robot/test_ros.py": "the robot's answers within 0.5-1 s, not its 5 s timeout",
    "tests/research/test_compare_budget.py": "exact tests within 1 s; the loop's lag under 0.25 s",
    "tests/test_bench_floor.py::test_the_bare_push_reaches_its_sockets": "2-8 pushes in 1 s",
    "tests/test_cli.py::test_bench_server_measures_real_sessions_over_websockets": "4 s at 2 Hz",
    "tests/test_cli.py::test_bench_sweep_on_two_processes_relays_every_tablet_and_loses_nothing": (
        "3 s at 2 Hz per size, relayed between two processes"
    ),
    # The tablet reads a session quiet for 3 s of the real clock as stalled, and its banner
    # moves the grid; beside another worker's browser these walk-throughs failed so (issue 35's
    # sixth stop: the grid off screen at 1024x600, a card not yet drawn).
    "tests/browser/test_instructors_day.py": "a stall banner after 3 s of real time moves the grid",
    "tests/browser/test_teach_screens.py": "the card drawn within 5 s of real time",
    "tests/browser/test_teach_screens_autonomous.py": "the card drawn within 3-5 s of real time",
    "tests/browser/test_tablet_in_a_gym.py": "the counts drawn before they are read",
}


def _check_alone() -> None:
    """Every `ALONE` entry names a file and a test that exist: a rename must not quietly put a
    timed test back beside another worker."""
    for entry in ALONE:
        file, _, name = entry.partition("::")
        path = ROOT / file
        if not path.is_file() or (name and f"def {name}(" not in path.read_text()):
            raise pytest.UsageError(f"tests/conftest.py ALONE names {entry}, which is not there")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """A browser test is a slow one: `make test-fast` leaves both out. The abuse rows time real
    sign-ins (wrong passwords at once for a known email): their accounts cost what a gym's do.
    The tests of `ALONE` are marked `alone`."""
    _check_alone()
    for item in items:
        if item.get_closest_marker("browser") is not None:
            item.add_marker(pytest.mark.slow)
        if item.path.name.startswith("test_abuse"):
            item.add_marker(pytest.mark.production_hashes)
        file = item.path.relative_to(ROOT).as_posix()
        name = getattr(item, "originalname", item.name)  # without its parameters
        if file in ALONE or f"{file}::{name}" in ALONE:
            item.add_marker(pytest.mark.alone)


def pytest_collection_finish(session: pytest.Session) -> None:
    """A test marked `alone` never runs beside another xdist worker: `pytest -n 2` must leave
    them out (`-m 'not alone'`), as `make test` does, and run them after with no `-n`."""
    workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    alone = [item.nodeid for item in session.items if item.get_closest_marker("alone")]
    if workers > 1 and alone:
        raise pytest.UsageError(
            f"{len(alone)} tests marked alone (tests/conftest.py ALONE) were chosen to run on"
            f" {workers} workers, {alone[0]} first: add -m 'not alone', and run -m alone"
            " without -n (make test runs both)"
        )
