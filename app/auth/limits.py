"""Login attempts, limited: a password cannot be guessed faster than a person could type it.

Failed sign-ins are counted per email and per client address over a sliding window; once either
count reaches its limit, sign-in is refused (429, with Retry-After) until the oldest failure in
the window has aged out, even with the right password. A success clears the email's count.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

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

    def retry_after(self, *, email: str, address: str) -> float | None:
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

    def failed(self, *, email: str, address: str) -> None:
        now = self.clock()
        for key in (f"email:{normalise_email(email)}", f"ip:{address}"):
            self._recent(key, now).append(now)
        if len(self._failures) > 10_000:  # forget idle keys so that memory stays bounded
            for key in [k for k, v in self._failures.items() if not v]:
                del self._failures[key]

    def succeeded(self, *, email: str) -> None:
        self._failures.pop(f"email:{normalise_email(email)}", None)
