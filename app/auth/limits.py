"""Login attempts, limited: a password cannot be guessed faster than a person could type it.

Failed sign-ins are counted per email and per client address over a sliding window; once either
count reaches its limit, sign-in is refused (429, with Retry-After) until the oldest failure in
the window has aged out, even with the right password. A success clears the email's count.

One process counts in memory (`LoginLimiter`). Several (APP_REDIS_URL) count in Redis
(`SharedLoginLimiter`): in memory, N replicas behind a proxy let N x 5 guesses per email through.

Sign-in `reserve`s its attempt before anything waits: the attempt counts as a failure from the
moment it is let through, and a success takes it back (issue 31: read before an await and
written after, 100 concurrent wrong passwords were all checked against a limit of 5).
"""

from __future__ import annotations

import math
import time
import uuid
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import redis.asyncio as redis

from app.auth.service import normalise_email


@dataclass(frozen=True)
class Attempt:
    """A sign-in let through, counted as a failure until it succeeds (`LoginLimiter.succeeded`)."""

    email: str
    address: str
    at: float
    token: str = field(default_factory=lambda: uuid.uuid4().hex)


@dataclass
class LoginLimiter:
    per_email: int = 5
    per_address: int = 20
    window_s: float = 60.0
    clock: Callable[[], float] = time.monotonic
    _failures: dict[str, deque[float]] = field(default_factory=dict)

    def _recent(self, key: str, now: float) -> deque[float]:
        failures = self._failures.setdefault(key, deque())
        while failures and now - failures[0] >= self.window_s:
            failures.popleft()
        return failures

    async def retry_after(self, *, email: str, address: str) -> float | None:
        """Seconds to wait before trying again, or None if an attempt may go ahead."""
        now = self.clock()
        waits = []
        for key, limit in (
            (f"email:{normalise_email(email)}", self.per_email),
            (f"ip:{address}", self.per_address),
        ):
            failures = self._recent(key, now)
            if len(failures) >= limit:
                waits.append(self.window_s - (now - failures[0]))
        return max(waits) if waits else None

    async def reserve(self, *, email: str, address: str) -> Attempt | float:
        """The attempt, already counted, or the seconds to wait. No await inside: concurrent
        sign-ins are checked and counted one at a time, each seeing the ones before it."""
        wait = await self.retry_after(email=email, address=address)  # never suspends
        if wait is not None:
            return wait
        attempt = Attempt(email, address, self.clock())
        self._count(attempt.email, attempt.address, attempt.at)
        return attempt

    async def failed(self, *, email: str, address: str) -> None:
        self._count(email, address, self.clock())

    def _count(self, email: str, address: str, now: float) -> None:
        for key in (f"email:{normalise_email(email)}", f"ip:{address}"):
            self._recent(key, now).append(now)
        if len(self._failures) > 10_000:  # forget idle keys so that memory stays bounded
            for key in [k for k, v in self._failures.items() if not v]:
                del self._failures[key]

    async def succeeded(self, *, email: str, attempt: Attempt | None = None) -> None:
        """Clears the email's failures, and takes back the address's count of `attempt`."""
        self._failures.pop(f"email:{normalise_email(email)}", None)
        if attempt is not None:
            failures = self._failures.get(f"ip:{attempt.address}")
            if failures is not None and attempt.at in failures:
                failures.remove(attempt.at)

    async def release(self, attempt: Attempt) -> None:
        """Takes `attempt` back from both counts: it was never tried (the server was busy)."""
        for key in (f"email:{normalise_email(attempt.email)}", f"ip:{attempt.address}"):
            failures = self._failures.get(key)
            if failures is not None and attempt.at in failures:
                failures.remove(attempt.at)


@dataclass
class SharedLoginLimiter:
    """The same limits, counted in Redis so that every process sees every failure.

    Each key is a sorted set of failure times; times are wall-clock seconds (`clock`), the only
    clock the processes share."""

    client: redis.Redis
    prefix: str
    per_email: int = 5
    per_address: int = 20
    window_s: float = 60.0
    clock: Callable[[], float] = time.time

    def _key(self, key: str) -> str:
        return f"{self.prefix}:limits:{key}"

    async def retry_after(self, *, email: str, address: str) -> float | None:
        """Seconds to wait before trying again, or None if an attempt may go ahead."""
        now = self.clock()
        pairs = (
            (f"email:{normalise_email(email)}", self.per_email),
            (f"ip:{address}", self.per_address),
        )
        async with self.client.pipeline(transaction=True) as pipe:
            for key, _ in pairs:
                pipe.zremrangebyscore(self._key(key), "-inf", now - self.window_s)
                pipe.zcard(self._key(key))
                pipe.zrange(self._key(key), 0, 0, withscores=True)
            answers = await pipe.execute()
        waits = []
        for n, (_, limit) in enumerate(pairs):
            count, oldest = answers[3 * n + 1], answers[3 * n + 2]
            if count >= limit:
                waits.append(self.window_s - (now - float(oldest[0][1])))
        return max(waits) if waits else None

    async def reserve(self, *, email: str, address: str) -> Attempt | float:
        """The attempt, already counted, or the seconds to wait: one MULTI adds it and counts,
        so of N concurrent attempts on any processes exactly the limit see room."""
        attempt = Attempt(email, address, self.clock())
        now = attempt.at
        pairs = (
            (self._key(f"email:{normalise_email(email)}"), self.per_email),
            (self._key(f"ip:{address}"), self.per_address),
        )
        async with self.client.pipeline(transaction=True) as pipe:
            for key, _ in pairs:
                pipe.zremrangebyscore(key, "-inf", now - self.window_s)
                pipe.zadd(key, {attempt.token: now})
                pipe.expire(key, math.ceil(self.window_s))  # idle keys go by themselves
                pipe.zcard(key)
                pipe.zrange(key, 0, 0, withscores=True)
            answers = await pipe.execute()
        waits = []
        for n, (_, limit) in enumerate(pairs):
            count, oldest = answers[5 * n + 3], answers[5 * n + 4]
            if count > limit:  # over with this one: it takes itself back
                waits.append(max(0.0, self.window_s - (now - float(oldest[0][1]))))
        if not waits:
            return attempt
        async with self.client.pipeline(transaction=True) as pipe:
            for key, _ in pairs:
                pipe.zrem(key, attempt.token)
            await pipe.execute()
        return max(waits)

    async def failed(self, *, email: str, address: str) -> None:
        now = self.clock()
        async with self.client.pipeline(transaction=True) as pipe:
            for key in (f"email:{normalise_email(email)}", f"ip:{address}"):
                pipe.zadd(self._key(key), {uuid.uuid4().hex: now})
                pipe.expire(self._key(key), math.ceil(self.window_s))  # idle keys go by themselves
            await pipe.execute()

    async def succeeded(self, *, email: str, attempt: Attempt | None = None) -> None:
        """Clears the email's failures, and takes back the address's count of `attempt`."""
        await self.client.delete(self._key(f"email:{normalise_email(email)}"))
        if attempt is not None:
            await self.client.zrem(self._key(f"ip:{attempt.address}"), attempt.token)

    async def release(self, attempt: Attempt) -> None:
        """Takes `attempt` back from both counts: it was never tried (the server was busy)."""
        async with self.client.pipeline(transaction=True) as pipe:
            for key in (f"email:{normalise_email(attempt.email)}", f"ip:{attempt.address}"):
                pipe.zrem(self._key(key), attempt.token)
            await pipe.execute()
