"""Channels (`session:<id>`) and their subscribers, in memory.

The domain publishes after its transaction commits; a subscriber is anything with a
non-blocking `push`. A connection that cannot keep up drops itself; the hub never waits.
"""

from __future__ import annotations

import logging
from collections import defaultdict
from typing import Any, Protocol

log = logging.getLogger("insitu.realtime")


class Subscriber(Protocol):
    def push(self, channel: str, message: dict[str, Any]) -> None: ...


class Hub:
    def __init__(self) -> None:
        self._subscribers: defaultdict[str, set[Subscriber]] = defaultdict(set)

    def subscribe(self, channel: str, subscriber: Subscriber) -> None:
        self._subscribers[channel].add(subscriber)

    def unsubscribe(self, channel: str, subscriber: Subscriber) -> None:
        subscribers = self._subscribers.get(channel)
        if subscribers is not None:
            subscribers.discard(subscriber)
            if not subscribers:
                del self._subscribers[channel]

    def unsubscribe_all(self, subscriber: Subscriber) -> None:
        for channel in list(self._subscribers):
            self.unsubscribe(channel, subscriber)

    def publish(self, channel: str, message: dict[str, Any]) -> None:
        for subscriber in list(self._subscribers.get(channel, ())):
            try:
                subscriber.push(channel, message)
            except Exception:  # one subscriber's fault must not reach the publisher's loop
                log.exception("a subscriber of %s failed; it is unsubscribed", channel)
                self.unsubscribe(channel, subscriber)

    def moved(self, session_id: int) -> None:
        """A session this process ran is now another process's (several processes, taken
        over): nothing to do with one process (`RedisHub` relays its commands on)."""

    def subscribers(self) -> int:
        """Distinct subscribers of any channel (the metrics' websocket clients)."""
        return len(set().union(*self._subscribers.values()))

    def subscriber_count(self, channel: str) -> int:
        return len(self._subscribers.get(channel, ()))
