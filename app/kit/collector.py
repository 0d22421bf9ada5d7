"""The garbage collector of a serving process: what it holds still, how often it scans the
rest, and how long the loop waited for it (issues 24 and 35).

Every collection holds the event loop, and with it every live session's tick, for as long as
it takes. Measured in `insitu bench --sessions 100` on the 2-core AMD EPYC (issue 35, a
collection's own CPU time), in the steady state: CPython's defaults (700, 10, 10) made about 5
young collections a second (0.5-1 ms each), a middle one every ~2 s (5-12 ms) and a full one
every ~20 s (61-90 ms, 130-170 ms of the loop's time on a loaded machine): each full one held
about 40 ticks, where a tick -> tablet p99 is 60 of 6,000 ticks.

- **What is held still.** At start everything made so far (the imports, the seeded programme,
  the app: ~190k objects) is collected once and then frozen out of the collector's sight, so a
  full collection scans only what the sessions made since (issue 24). Given back at the end.
- **How often.** The middle generation is collected every 5 young collections, not 10: half
  the objects each time, so a pause of about half (6-8 ms against 8-15 ms on the loaded
  machine). A full collection comes after 200 middle ones (1,000 young ones, some 3 minutes
  at 100 sessions) and, as CPython also requires, only once the objects that lived that long
  are a quarter of those it holds. What a full collection frees is the cyclic garbage that
  outlived two collections: 405-644 objects each there, so waiting longer for it keeps well
  under a megabyte more.
- **How long the loop waited.** Each collection's duration, by generation, for `/metrics`.
"""

from __future__ import annotations

import gc
import time
from dataclasses import dataclass, field
from typing import Any

THRESHOLDS = (700, 5, 200)  # young allocations; young collections per middle; middle per full
GENERATIONS = 3


@dataclass
class Pauses:
    """The collections of one generation since serving began: how many, and their time."""

    count: int = 0
    seconds: float = 0.0  # wall time, all of them: what the loop waited
    longest_s: float = 0.0


@dataclass
class Collector:
    """Freezes what exists, sets `THRESHOLDS`, and times every collection, from `start` until
    `stop` (which puts the thresholds back and unfreezes)."""

    thresholds: tuple[int, int, int] = THRESHOLDS
    pauses: list[Pauses] = field(default_factory=lambda: [Pauses() for _ in range(GENERATIONS)])
    _before: tuple[int, int, int] | None = None
    _began: float | None = None

    def start(self) -> None:
        gc.collect()
        gc.freeze()
        self._before = gc.get_threshold()
        gc.set_threshold(*self.thresholds)
        gc.callbacks.append(self._seen)

    def stop(self) -> None:
        if self._seen in gc.callbacks:
            gc.callbacks.remove(self._seen)
        if self._before is not None:
            gc.set_threshold(*self._before)
            self._before = None
        gc.unfreeze()  # what was frozen may be collected again (a test process goes on)

    def _seen(self, phase: str, info: dict[str, Any]) -> None:
        if phase == "start":
            self._began = time.perf_counter()
            return
        if self._began is None:
            return
        took = time.perf_counter() - self._began
        self._began = None
        pauses = self.pauses[info["generation"]]
        pauses.count += 1
        pauses.seconds += took
        pauses.longest_s = max(pauses.longest_s, took)
