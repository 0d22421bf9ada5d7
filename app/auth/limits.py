"""Login attempts, limited: a password cannot be guessed faster than a person could type it.

Failed sign-ins are counted per email and per client address over a sliding window; once either
count reaches its limit, sign-in is refused (429, with Retry-After) until the oldest failure in
the window has aged out, even with the right password. A success clears the email's count.

One process counts in memory (`LoginLimiter`). Several (APP_REDIS_URL) count in Redis
(`SharedLoginLimiter`): in memory, N replicas behind a proxy let N x 5 guesses per email through.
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

    async def failed(self, *, email: str, address: str) -> None:
        now = self.clock()
        for key in (f"email:{normalise_email(email)}", f"ip:{address}"):
            self._recent(key, now).append(now)
        if len(self._failures) > 10_000:  # forget idle keys so that memory stays bounded
            for key in [k for k, v in self._failures.items() if not v]:
                del self._failures[key]

    async def succeeded(self, *, email: str) -> None:
        self._failures.pop(f"email:{normalise_email(email)}", None)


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

    async def failed(self, *, email: str, address: str) -> None:
        now = self.clock()
        async with self.client.pipeline(transaction=True) as pipe:
            for key in (f"email:{normalise_email(email)}", f"ip:{address}"):
                pipe.zadd(self._key(key), {uuid.uuid4().hex: now})
                pipe.expire(self._key(key), math.ceil(self.window_s))  # idle keys go by themselves
            await pipe.execute()

    async def succeeded(self, *, email: str) -> None:
        await self.client.delete(self._key(f"email:{normalise_email(email)}"))
