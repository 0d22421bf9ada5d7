"""Issue 18: with APP_REDIS_URL, sign-in limits and pairing codes are one for every process.
Two limiters (or two code books) on one Redis prefix stand for two replicas behind a proxy."""

from __future__ import annotations

import uuid
from collections.abc import AsyncIterator

import pytest
import redis.asyncio as redis

from app.auth.limits import SharedLoginLimiter
from app.auth.pairing import GUESSES_PER_CODE, WRONG_PER_ADDRESS, SharedPairingCodes
from tests.test_redis_hub import REDIS, redis_or_skip


class Clock:
    def __init__(self) -> None:
        self.t = 1_000_000.0

    def __call__(self) -> float:
        return self.t


@pytest.fixture
async def client() -> AsyncIterator[redis.Redis]:
    await redis_or_skip()
    connection = redis.from_url(REDIS)
    prefix = f"insitu-limits-{uuid.uuid4().hex[:8]}"
    connection.test_prefix = prefix  # type: ignore[attr-defined]
    yield connection
    async for key in connection.scan_iter(match=f"{prefix}:*"):
        await connection.delete(key)
    await connection.aclose()


def limiters(client: redis.Redis, clock: Clock) -> tuple[SharedLoginLimiter, SharedLoginLimiter]:
    prefix = client.test_prefix  # type: ignore[attr-defined]
    return (
        SharedLoginLimiter(client, prefix, per_email=5, per_address=20, window_s=60, clock=clock),
        SharedLoginLimiter(client, prefix, per_email=5, per_address=20, window_s=60, clock=clock),
    )


class TestSharedSignInLimits:
    async def test_failures_on_either_process_count_against_one_email(self, client):
        clock = Clock()
        a, b = limiters(client, clock)
        for n in range(5):  # alternately, as a round-robin proxy sends them: 5, not 2 x 5
            assert await (a, b)[n % 2].retry_after(email="Ann@x.org", address="10.0.0.1") is None
            await (a, b)[n % 2].failed(email="ann@x.org", address="10.0.0.1")
            clock.t += 1
        # the oldest failure (t0) ages out at t0 + 60; it is t0 + 5 now
        assert await a.retry_after(email="ann@x.org", address="10.0.0.2") == pytest.approx(55)
        assert await b.retry_after(email="bob@x.org", address="10.0.0.1") is None
        clock.t += 55
        assert await b.retry_after(email="ann@x.org", address="10.0.0.1") is None

    async def test_twenty_failures_from_one_address_lock_it_out_everywhere(self, client):
        clock = Clock()
        a, b = limiters(client, clock)
        for n in range(20):
            await (a, b)[n % 2].failed(email=f"u{n}@x.org", address="10.0.0.9")
        assert await a.retry_after(email="new@x.org", address="10.0.0.9") == pytest.approx(60)
        assert await b.retry_after(email="new@x.org", address="10.0.0.8") is None

    async def test_a_success_on_one_process_clears_the_email_for_both(self, client):
        clock = Clock()
        a, b = limiters(client, clock)
        for _ in range(4):
            await a.failed(email="ann@x.org", address="10.0.0.1")
        await b.succeeded(email="ann@x.org")
        await a.failed(email="ann@x.org", address="10.0.0.1")
        assert await a.retry_after(email="ann@x.org", address="10.0.0.3") is None


def books(client: redis.Redis, clock: Clock) -> tuple[SharedPairingCodes, SharedPairingCodes]:
    prefix = client.test_prefix  # type: ignore[attr-defined]
    return SharedPairingCodes(client, prefix, clock), SharedPairingCodes(client, prefix, clock)


class TestSharedPairingCodes:
    async def test_a_code_from_one_process_is_redeemed_once_on_another(self, client):
        a, b = books(client, Clock())
        code = await a.issue(name="kiosk 2", role="kiosk")
        pending = await b.redeem(code)
        assert pending is not None and (pending.name, pending.role) == ("kiosk 2", "kiosk")
        assert await a.redeem(code) is None
        assert await b.redeem(code) is None

    async def test_a_code_expires_after_ten_minutes(self, client):
        clock = Clock()
        a, b = books(client, clock)
        code = await a.issue(name="robot", role="robot")
        clock.t += 600
        assert await b.redeem(code) is None

    async def test_wrong_codes_on_both_processes_block_the_address(self, client):
        a, b = books(client, Clock())
        for n in range(WRONG_PER_ADDRESS):
            assert not await (a, b)[n % 2].blocked("10.1.1.1")
            await (a, b)[n % 2].wrong("10.1.1.1")
        assert await a.blocked("10.1.1.1") and await b.blocked("10.1.1.1")
        assert not await a.blocked("10.1.1.2")

    async def test_a_code_is_void_after_its_wrong_guesses_from_everywhere(self, client):
        a, b = books(client, Clock())
        code = await a.issue(name="kiosk", role="kiosk")
        for n in range(GUESSES_PER_CODE):
            await (a, b)[n % 2].wrong(f"10.2.{n // 250}.{n % 250}")
        assert await b.redeem(code) is None

    async def test_a_code_survives_one_wrong_guess_fewer(self, client):
        a, b = books(client, Clock())
        code = await a.issue(name="kiosk", role="kiosk")
        for n in range(GUESSES_PER_CODE - 1):
            await (a, b)[n % 2].wrong(f"10.3.{n // 250}.{n % 250}")
        assert await b.redeem(code) is not None
