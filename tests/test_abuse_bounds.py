"""Issue 31's bounds, one by one and without a server: the raw-bytes odd-text scan, sign-in
attempts reserved before any await (in memory and in Redis), the gates, Figs. 4-5's caps."""

from __future__ import annotations

import asyncio
import time

import pytest
import redis.asyncio as redis

from app.auth.limits import Attempt, LoginLimiter, SharedLoginLimiter
from app.kit.gates import Busy, Gate, PerKey
from app.research import imports
from app.web.text import suspect_form, suspect_json
from tests.test_redis_hub import REDIS, redis_or_skip

NUL = "text may not contain NUL (U+0000)"
LONE = "text may not contain a lone surrogate (U+D800 to U+DFFF)"


class TestRawScan:
    @pytest.mark.parametrize(
        ("body", "found"),
        [
            (rb'{"a": "\ud800"}', LONE),
            (rb'{"a": "\ude00"}', LONE),  # a low one alone
            (rb'{"a": "\ud83d\ud83d\ude00"}', LONE),  # a high one followed by a pair
            (rb'{"a": "\ud83d\ude00\ude00"}', LONE),  # a pair, then a low one alone
            (rb'{"a": "\u0000"}', NUL),
            (rb'{"a": "\\\u0000"}', NUL),  # an escaped backslash, then a NUL
            (b'{"a": "\x00"}', NUL),
            ('{"a": "\udc80"}'.encode("utf-8", "surrogatepass"), LONE),  # raw, not escaped
            (rb'{"a": "\\ud800"}', None),  # an escaped backslash and the text "ud800"
            (rb'{"a": "\\\\u0000"}', None),
            (rb'{"a": "\ud83d\ude00", "b": "\uD83D\uDE00"}', None),  # valid pairs, any case
            ('{"a": "한 é"}'.encode(), None),  # \xed in Hangul: not a surrogate
            (rb'{"a": "\u00e9"}', None),
        ],
    )
    def test_finds_what_json_would_decode_to_odd_text(self, body: bytes, found: str | None):
        assert suspect_json(body) == found

    def test_a_16_mib_body_of_empty_strings_is_ruled_out_at_memory_speed(self):
        body = b"[" + b'"",' * (16 * 2**20 // 3 - 1) + b'""]'
        began = time.perf_counter()
        assert suspect_json(body) is None
        # json.loads and a walk over its 5.6 M strings took 26 s here before (issue 31)
        assert time.perf_counter() - began < 2.0

    def test_a_form_holds_odd_text_only_as_a_nul(self):
        assert suspect_form(b"username=a%00b&password=x") == NUL
        assert suspect_form(b"username=a%ED%A0%80") is None  # parse_qsl replaces it: U+FFFD


async def reserve_many(limiter: LoginLimiter | SharedLoginLimiter, n: int) -> list[object]:
    return list(
        await asyncio.gather(
            *(limiter.reserve(email="Ann@x.org", address="10.0.0.1") for _ in range(n))
        )
    )


class TestSignInReserved:
    async def test_of_100_at_once_exactly_the_limit_go_ahead(self):
        limiter = LoginLimiter(per_email=5, per_address=20)
        results = await reserve_many(limiter, 100)
        assert sum(isinstance(r, Attempt) for r in results) == 5
        assert all(isinstance(r, float) and 59 < r <= 60 for r in results[5:])

    async def test_a_success_takes_its_attempt_back_from_the_address(self):
        limiter = LoginLimiter(per_email=5, per_address=2)
        first = await limiter.reserve(email="a@x.org", address="10.0.0.1")
        assert isinstance(first, Attempt)
        await limiter.succeeded(email="a@x.org", attempt=first)
        for name in ("b", "c"):  # the address's two places are both free again
            assert isinstance(
                await limiter.reserve(email=f"{name}@x.org", address="10.0.0.1"), Attempt
            )
        assert isinstance(await limiter.reserve(email="d@x.org", address="10.0.0.1"), float)

    async def test_in_redis_too(self):
        await redis_or_skip()
        client = redis.from_url(REDIS)
        prefix = f"insitu-reserve-{time.monotonic_ns()}"
        try:
            limiters = [SharedLoginLimiter(client, prefix) for _ in range(2)]  # two processes
            results = await asyncio.gather(
                *(
                    limiters[n % 2].reserve(email="ann@x.org", address="10.0.0.1")
                    for n in range(100)
                )
            )
            assert sum(isinstance(r, Attempt) for r in results) == 5
            refused = next(r for r in results if not isinstance(r, Attempt))
            await limiters[0].release(next(r for r in results if isinstance(r, Attempt)))
            assert isinstance(refused, float)
            again = await limiters[1].reserve(email="ann@x.org", address="10.0.0.1")
            assert isinstance(again, Attempt)  # the place given back
        finally:
            async for key in client.scan_iter(match=f"{prefix}:*"):
                await client.delete(key)
            await client.aclose()


class TestGates:
    async def test_at_once_then_waiting_then_busy(self):
        gate = Gate(at_once=1, waiting=1)
        release = asyncio.Event()

        async def hold() -> None:
            async with gate.enter():
                await release.wait()

        first = asyncio.create_task(hold())
        second = asyncio.create_task(hold())
        await asyncio.sleep(0)
        with pytest.raises(Busy):
            async with gate.enter():
                pass
        release.set()
        await asyncio.gather(first, second)
        async with gate.enter():  # free again
            pass

    async def test_per_key_holds_each_principal_to_its_share(self):
        places = PerKey(limit=2)
        async with places.enter(1), places.enter(1):
            with pytest.raises(Busy):
                async with places.enter(1):
                    pass
            async with places.enter(2):  # another account is not held back
                pass
        async with places.enter(1):
            pass


class TestFigureCaps:
    def logged(self, groups: int, labels: int) -> list[imports.Logged]:
        events = []
        for n in range(groups):
            events.append(imports.Logged(n, f"P{n}", "session_started", {"condition": "x"}))
            kind = f"kind{n % labels}"
            events.append(imports.Logged(n, f"P{n}", "action_executed", {"action_type": kind}))
        return events

    def test_1000_groups_and_64_labels_are_shown(self):
        shown = imports.distributions(self.logged(1000, 64), by="participant")
        assert len(shown["groups"]) == 1000 and len(shown["labels"]) == 64

    def test_more_are_refused(self):
        with pytest.raises(imports.TooMany, match="1001 groups"):
            imports.distributions(self.logged(1001, 1), by="participant")
        with pytest.raises(imports.TooMany, match="65 action labels"):
            imports.distributions(self.logged(65, 65), by="condition")
