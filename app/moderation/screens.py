"""Which instructors' screens show a session now: whether a pending suggestion could be seen.

The paper's passive acceptance reads a timeout as "the instructor saw it and let it pass". With
several runners on one tablet that is no longer true: in issue 33, 6 of 9 learner suggestions
for the runner whose tab was not shown timed out and ran. The tablet says which session it
shows, and whether the page is visible at all (`tablet.showing`); a suggestion counts as seen
only on a screen that has shown it for `SEEN_S`. No I/O.

Two clocks: `SEEN_S` is the instructor's time to see, on the session's (injected) clock like
every rule of the moderator; the lease is the tablet's liveness, renewed by its real-time
heartbeat, so it lapses on the monotonic clock (`lease_clock`), as a socket's deadline does. On
a simulated clock running 20 times faster than the tablet beats, a session clock lease would
lapse between any two beats.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

# A screen says so again every 2 s (frontend/teach/screen.js); one that falls silent for this
# long (a closed lid, a dropped socket, a crash) no longer counts: two and a half missed beats.
LEASE_S = 5.0
# Long enough to read the card's first line and reach for a button; shorter than the 6 s
# timeout, so a tab opened while a suggestion waits still lets it pass on purpose.
SEEN_S = 2.0
MAX_SCREENS = 16  # tablets (or tabs) showing one session at once; the oldest is dropped


@dataclass
class Shown:
    since: float  # on screen without a break since (the session's clock)
    until: float  # lease: on screen until then unless renewed (the lease clock)


@dataclass
class Screens:
    lease_clock: Callable[[], float] = time.monotonic
    shown: dict[str, Shown] = field(default_factory=dict)  # by the tablet's viewer id

    def show(self, viewer: str, *, visible: bool, now: float) -> None:
        """A tablet shows this session on a visible page (or stopped showing it)."""
        if not visible:
            self.shown.pop(viewer, None)
            return
        beat = self.lease_clock()
        kept = self.shown.get(viewer)
        if kept is None or kept.until < beat:
            kept = self.shown[viewer] = Shown(since=now, until=beat)
            while len(self.shown) > MAX_SCREENS:
                del self.shown[min(self.shown, key=lambda v: self.shown[v].until)]
        kept.until = beat + LEASE_S

    def seen(self, now: float) -> bool:
        """Whether some screen has shown the session, unbroken, for SEEN_S up to now."""
        beat = self.lease_clock()
        return any(s.until >= beat and now - s.since >= SEEN_S for s in self.shown.values())
