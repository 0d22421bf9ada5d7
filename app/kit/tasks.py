"""Background tasks that cannot fail unseen."""

from __future__ import annotations

import asyncio
import logging

log = logging.getLogger("insitu")


def never_silent(task: asyncio.Task[None]) -> None:
    """A done-callback: a background task that ends with an error says so in the log (asyncio
    would otherwise keep it until the task is collected, if ever)."""
    if not task.cancelled() and task.exception() is not None:
        log.error("background task %s failed", task.get_name(), exc_info=task.exception())
