"""Worker threads for the work the live loop must not do, at a lower CPU priority than it.

A worker thread takes the work off the event loop, but on the gym's two cores it still takes a
core from it: argon2 alone runs 4 lanes in threads of its own. These threads (and the threads
they start, which inherit it) run at nice 10, so when the loop's thread wants a core it gets
about nine turns to their one (Linux's weights for nice 0 and 10: 1024 and 110). Linux keeps a
nice value per thread; elsewhere the call fails and the workers keep the process's priority.
"""

from __future__ import annotations

import asyncio
import contextlib
import functools
import os
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any, TypeVar

T = TypeVar("T")
NICE = 10
WORKERS = 4  # the gates in front of them let through 1 hash, 2 analyses, 4 replay pages


def lower_priority() -> None:
    """This thread (and any it starts) at nice NICE, where the system allows it."""
    with contextlib.suppress(AttributeError, OSError):  # not Linux, or not allowed: as it is
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), NICE)


_pool = ThreadPoolExecutor(WORKERS, thread_name_prefix="worker", initializer=lower_priority)


async def run(work: Callable[..., T], *args: Any, **kwargs: Any) -> T:
    """`work(*args, **kwargs)` in a low-priority worker thread, awaited from the loop."""
    call = functools.partial(work, *args, **kwargs)
    return await asyncio.get_running_loop().run_in_executor(_pool, call)
