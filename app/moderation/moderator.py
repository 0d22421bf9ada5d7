"""The action moderator: between the learner, the programme, the instructor and the robot.

Task actions from the programme always go through (with the learner's style) and take
precedence; learner suggestions are relayed by priority of action type, no more often than
`min_interval_s`, one pending at a time, and never while the robot speaks. A pending item is
answered (accept, refuse, not now) or, after `timeout_s`, passively accepted and executed.
The moderator decides; it does no I/O.
"""

from __future__ import annotations

import enum
import heapq
import itertools
from dataclasses import dataclass, field

from app.kit.errors import DomainError
from app.learning.rewards import Validation

# Lower runs first: programme instructions, then what concerns the participant's wellbeing.
PRIORITY = {
    "run": 0,
    "walk": 0,
    "check_user": 1,
    "performance": 2,
    "time": 3,
    "reward": 4,
    "social": 5,
    "animation": 6,
    "get_closer": 7,
    "back_off": 7,
}
# A learner suggestion describes the state it came from; after this it is stale.
CANDIDATE_TTL_S = 2.0


class Origin(enum.StrEnum):
    LEARNER = "learner"
    PROGRAMME = "programme"
    INSTRUCTOR = "instructor"
    HEURISTIC = "heuristic"


class Answer(enum.StrEnum):
    ACCEPT = "accept"
    REFUSE = "refuse"
    NOT_NOW = "not_now"


class ModerationError(DomainError):
    """A command the moderator cannot apply; the message says why."""


@dataclass(frozen=True, slots=True)
class Candidate:
    action_type: str
    style: str
    action: str  # the concrete action, e.g. "speed_up"
    origin: Origin
    state: tuple[float | None, ...]
    why: str = ""
    segment: int | None = None  # for task actions: the segment they introduce
    words: str = ""  # the why in the instructor's words, for the tablet's card


@dataclass(frozen=True, slots=True)
class Pending:
    id: str
    candidate: Candidate
    created_at: float
    expires_at: float


@dataclass(frozen=True, slots=True)
class Resolution:
    """What became of a candidate: trained on (validation) and executed or not."""

    candidate: Candidate
    validation: Validation | None  # None: nothing to learn (autonomous, withdrawn, heuristic)
    execute: bool
    pending_id: str | None = None
    outcome: str = ""  # accepted | refused | not_now | passive_accepted | initiated | ...


@dataclass
class ActionModerator:
    min_interval_s: float = 10.0
    timeout_s: float = 6.0
    autonomous: bool = False
    prefix: str = "s"
    pending: Pending | None = None
    last_suggested_at: float | None = None
    _queue: list[tuple[int, int, float, Candidate]] = field(default_factory=list)
    _order: itertools.count[int] = field(default_factory=itertools.count)
    _ids: itertools.count[int] = field(default_factory=lambda: itertools.count(1))
    _resolved: dict[str, str] = field(default_factory=dict)

    def offer(self, candidate: Candidate, now: float) -> None:
        """Queue a candidate; the newest per action type replaces an older one."""
        self._queue = [q for q in self._queue if q[3].action_type != candidate.action_type]
        heapq.heapify(self._queue)
        item = (PRIORITY.get(candidate.action_type, 9), next(self._order), now, candidate)
        heapq.heappush(self._queue, item)

    def _may_suggest(self, now: float, *, speaking: bool) -> bool:
        if self.pending is not None or speaking:
            return False
        return self.last_suggested_at is None or now - self.last_suggested_at >= self.min_interval_s

    def release(self, now: float, *, speaking: bool) -> list[Pending | Resolution]:
        """Move queued candidates on: to the tablet, or (autonomous) straight to execution."""
        out: list[Pending | Resolution] = []
        while self._queue:
            _, _, offered_at, candidate = self._queue[0]
            task = candidate.origin is Origin.PROGRAMME
            if not task and now - offered_at > CANDIDATE_TTL_S:
                heapq.heappop(self._queue)
                continue
            if (
                task
                and self.pending is not None
                and self.pending.candidate.origin is not Origin.PROGRAMME
            ):
                # The programme keeps time: a pending suggestion gives way to it.
                withdrawn = self.pending
                self.pending = None
                self._resolved[withdrawn.id] = "withdrawn"
                out.append(Resolution(withdrawn.candidate, None, False, withdrawn.id, "withdrawn"))
            if not task and not self._may_suggest(now, speaking=speaking):
                break
            if task and self.pending is not None:
                break  # one task at a time; the next waits for this one's answer or timeout
            heapq.heappop(self._queue)
            if not task:
                self.last_suggested_at = now
            if self.autonomous:
                outcome = {Origin.HEURISTIC: "heuristic", Origin.PROGRAMME: "scheduled"}.get(
                    candidate.origin, "autonomous"
                )
                out.append(Resolution(candidate, None, True, None, outcome))
                continue
            self.pending = Pending(
                f"{self.prefix}{next(self._ids)}", candidate, now, now + self.timeout_s
            )
            out.append(self.pending)
        return out

    def answer(
        self, pending_id: str, answer: Answer, now: float, *, style: str | None = None
    ) -> Resolution:
        """The instructor's answer to the pending suggestion."""
        if pending_id in self._resolved:
            raise ModerationError(
                "already_resolved",
                f"suggestion {pending_id} was already {self._resolved[pending_id]}",
            )
        if self.pending is None or self.pending.id != pending_id:
            raise ModerationError("unknown_suggestion", f"no pending suggestion {pending_id}")
        pending, self.pending = self.pending, None
        candidate = pending.candidate
        task = candidate.origin is Origin.PROGRAMME
        if answer is Answer.NOT_NOW and task:
            self.pending = pending
            raise ModerationError(
                "task_keeps_time", "a run or walk keeps its time; accept it or change its style"
            )
        if answer is Answer.ACCEPT:
            if style is not None and style != candidate.style:
                chosen = Candidate(
                    candidate.action_type,
                    style,
                    candidate.action,
                    candidate.origin,
                    candidate.state,
                    candidate.why,
                    candidate.segment,
                )
                self._resolved[pending_id] = "restyled"
                return Resolution(chosen, Validation.EXPERT_INITIATED, True, pending_id, "restyled")
            self._resolved[pending_id] = "accepted"
            return Resolution(candidate, Validation.ACCEPTED, True, pending_id, "accepted")
        if answer is Answer.REFUSE:
            self._resolved[pending_id] = "refused"
            # A refused run or walk still happens on time: only its style was wrong.
            return Resolution(candidate, Validation.REFUSED, task, pending_id, "refused")
        self._resolved[pending_id] = "not_now"
        return Resolution(candidate, Validation.NOT_NOW, False, pending_id, "not_now")

    def expire(self, now: float) -> Resolution | None:
        """Passive acceptance: the pending item timed out and runs."""
        if self.pending is None or now < self.pending.expires_at:
            return None
        pending, self.pending = self.pending, None
        self._resolved[pending.id] = "passive_accepted"
        return Resolution(
            pending.candidate, Validation.PASSIVE_ACCEPTED, True, pending.id, "passive_accepted"
        )

    def initiate(self, candidate: Candidate) -> Resolution:
        """An action the instructor chose: an exemplar, executed at once."""
        return Resolution(candidate, Validation.EXPERT_INITIATED, True, None, "initiated")
