"""Worker threads for the work the live loop must not do.

Two pools, because of the GIL. Python work (body checks, analyses, replay pages) holds the GIL
in a worker as on the loop; CPython hands it to a thread that asks for it within 5 ms (the
switch interval), but only if the thread holding it gets a core to let go of it. So these
workers run at the loop's own priority: at nice 10 a worker holding the GIL waits out its turn
on a loaded machine while the loop, which asked for the GIL, waits for it; on two cores at load
13 the live loop stood still for up to 1 s with 2 ms of its own work to do (issue 31, row 5).

C work that lets go of the GIL (argon2: argon2-cffi releases it, and its 4 lanes are threads
of their own) takes a core and nothing else, so `run_gil_free` runs it at nice 10: when the
loop's thread wants a core it gets about nine turns to their one (Linux's weights for nice 0
and 10: 1024 and 110). Its few Python steps around the C call are short. Linux keeps a nice
value per thread, and threads started by a thread inherit it; elsewhere the call fails and the
workers keep the process's priority.

And a thread that asks for the GIL waits for the holder's switch interval, 5 ms by default,
each time: the loop lets go of the GIL at every send to a socket, so while a worker encodes,
each of a turn's 64 sends could cost the loop 5 ms (the convoy of CPython's bpo-7946). The
server asks for 1 ms (`prefer_the_loop`), and Python work gets 2 threads, not more: the GIL
runs one at a time anyway, and each more is one more to wait for.
"""

from __future__ import annotations

import asyncio
import contextlib
import functools
import os
import sys
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any, TypeVar

T = TypeVar("T")
NICE = 10
WORKERS = 2  # behind the gates: 2 analyses, 4 replay pages, the odd-text checks
SWITCH_INTERVAL_S = 0.001  # CPython's default is 0.005
GIL_FREE_WORKERS = 1  # the gate in front of it lets through 1 hash


def lower_priority() -> None:
    """This thread (and any it starts) at nice NICE, where the system allows it."""
    with contextlib.suppress(AttributeError, OSError):  # not Linux, or not allowed: as it is
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), NICE)


def prefer_the_loop() -> None:
    """The GIL handed over within 1 ms rather than 5 (process-wide: the server's own)."""
    sys.setswitchinterval(SWITCH_INTERVAL_S)


_pool = ThreadPoolExecutor(WORKERS, thread_name_prefix="worker")
_gil_free = ThreadPoolExecutor(
    GIL_FREE_WORKERS, thread_name_prefix="worker-c", initializer=lower_priority
)


async def run(work: Callable[..., T], *args: Any, **kwargs: Any) -> T:
    """`work(*args, **kwargs)` (Python work, holding the GIL) in a worker thread."""
    call = functools.partial(work, *args, **kwargs)
    return await asyncio.get_running_loop().run_in_executor(_pool, call)


async def run_gil_free(work: Callable[..., T], *args: Any, **kwargs: Any) -> T:
    """`work(*args, **kwargs)`, C work that lets go of the GIL, in a low-priority thread."""
    call = functools.partial(work, *args, **kwargs)
    return await asyncio.get_running_loop().run_in_executor(_gil_free, call)
