"""Staff sign-in with the OAuth2 password flow, bearer tokens, and role checks."""

from __future__ import annotations

import httpx
import pytest
from argon2 import Parameters, Type, extract_parameters

from app.auth import passwords, tokens
from app.auth.models import Role
from app.auth.service import create_staff, get_by_email
from app.db import create_engine, create_sessionmaker, transaction
from tests.conftest import STAFF, TEST_SECRET, sign_in

# argon2-cffi's default (RFC 9106's low-memory choice): 64 MiB, 3 passes, 4 lanes, ~190 ms of a
# core per sign-in on the gym's server. The suite's own accounts are hashed cheaply
# (tests/conftest.py's CHEAP_HASHER); every account the app makes has these.
PRODUCTION = Parameters(
    type=Type.ID,
    version=19,
    salt_len=16,
    hash_len=32,
    time_cost=3,
    memory_cost=65536,
    parallelism=4,
)


class TestPasswordHashes:
    @pytest.mark.parametrize("backend", ["sqlite"], indirect=True)  # not about the database
    async def test_a_new_account_is_hashed_with_the_production_parameters(self, database_url: str):
        engine = create_engine(database_url)
        async with transaction(create_sessionmaker(engine)) as db:
            account = await create_staff(
                db, email="new@test.lab", password="new-pass-123", role=Role.INSTRUCTOR
            )
        await engine.dispose()
        assert extract_parameters(account.password_hash) == PRODUCTION
        assert passwords.verify_password(account.password_hash, "new-pass-123")
        assert not passwords.verify_password(account.password_hash, "new-pass-124")

    @pytest.mark.production_hashes  # the suite's own stand-in is cheap (tests/conftest.py)
    def test_an_unknown_email_costs_one_production_verification(self):
        assert extract_parameters(passwords.dummy_hash()) == PRODUCTION
        assert not passwords.verify_password(None, "insitu-no-such-account")


class TestLogin:
    async def test_login_answers_a_bearer_token(self, client: httpx.AsyncClient):
        email, password = STAFF[Role.INSTRUCTOR]
        answer = await client.post(
            "/api/auth/login", data={"username": email, "password": password}
        )
        assert answer.status_code == 200
        body = answer.json()
        assert body["token_type"] == "bearer"
        me = await client.get(
            "/api/auth/me", headers={"Authorization": f"Bearer {body['access_token']}"}
        )
        assert me.json() == {"id": me.json()["id"], "email": email, "role": "instructor"}

    async def test_email_is_matched_without_case(self, client: httpx.AsyncClient):
        email, password = STAFF[Role.ADMIN]
        answer = await client.post(
            "/api/auth/login", data={"username": email.upper(), "password": password}
        )
        assert answer.status_code == 200

    async def test_wrong_password_is_401(self, client: httpx.AsyncClient):
        email, _ = STAFF[Role.INSTRUCTOR]
        answer = await client.post("/api/auth/login", data={"username": email, "password": "nope"})
        assert answer.status_code == 401
        assert answer.headers["www-authenticate"] == "Bearer"

    async def test_unknown_email_is_401(self, client: httpx.AsyncClient):
        answer = await client.post(
            "/api/auth/login", data={"username": "ghost@test.lab", "password": "whatever1"}
        )
        assert answer.status_code == 401

    async def test_login_without_the_form_fields_is_422(self, client: httpx.AsyncClient):
        answer = await client.post("/api/auth/login", data={"username": "x@y.z"})
        assert answer.status_code == 422
        assert ["body", "password"] in [e["loc"] for e in answer.json()["detail"]]


class TestTokens:
    async def test_no_token_is_401(self, client: httpx.AsyncClient):
        assert (await client.get("/api/auth/me")).status_code == 401

    async def test_an_expired_token_is_401(self, client: httpx.AsyncClient):
        headers = await sign_in(client, Role.ADMIN)
        staff_id = (await client.get("/api/auth/me", headers=headers)).json()["id"]
        expired = tokens.issue(
            staff_id=staff_id, role="admin", key="k", secret=TEST_SECRET, minutes=-1
        )
        answer = await client.get("/api/auth/me", headers={"Authorization": f"Bearer {expired}"})
        assert answer.status_code == 401

    async def test_a_token_signed_with_another_secret_is_401(self, client: httpx.AsyncClient):
        forged = tokens.issue(staff_id=1, role="admin", key="k", secret="x" * 40, minutes=5)
        answer = await client.get("/api/auth/me", headers={"Authorization": f"Bearer {forged}"})
        assert answer.status_code == 401

    async def test_garbage_in_the_header_is_401(self, client: httpx.AsyncClient):
        answer = await client.get("/api/auth/me", headers={"Authorization": "Bearer not.a.jwt"})
        assert answer.status_code == 401


async def _instructor_hash(database_url: str) -> str:
    engine = create_engine(database_url)
    async with create_sessionmaker(engine)() as db:
        account = await get_by_email(db, email=STAFF[Role.INSTRUCTOR][0])
    await engine.dispose()
    assert account is not None
    return account.password_hash


class TestTheSuitesAccounts:
    @pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
    async def test_are_hashed_cheaply(self, database_url: str):
        assert extract_parameters(await _instructor_hash(database_url)).time_cost == 1

    @pytest.mark.production_hashes  # as the abuse rows' are (tests/conftest.py)
    async def test_marked_they_have_the_production_parameters(self, database_url: str):
        assert extract_parameters(await _instructor_hash(database_url)) == PRODUCTION
