"""The action moderator: between the learner, the programme, the instructor and the robot.

Task actions from the programme always go through (with the learner's style) and take
precedence; learner suggestions are relayed by priority of action type, no more often than
`min_interval_s`, one pending at a time, and never while the robot speaks. A pending item is
answered (accept, refuse, not now) or, after `timeout_s`, passively accepted and executed, if
the instructor could see it (else `unseen`). The moderator decides; it does no I/O.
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
# Live sessions (SessionSettings) turn on two rules the paper's moderator lacked; simulations
# that replicate the paper leave them off (EngineSettings' defaults): `rest_s`, no learner
# suggestion of an action type for a while after one ran (a check-in, issue 23, item 2), and
# the doubling below.
# Each learner suggestion in a row that times out doubles the gap before the next, up to 2**3
# (10 s -> 80 s): an instructor who is not answering is not asked ever more (issue 23: 11 of
# six minutes' suggestions ran by timing out). An answer or an exemplar resets it.
MAX_DOUBLINGS = 3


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
    words: str | None = (
        None  # why, in the instructor's words (the scenario's; `why` is the learner's)
    )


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
    rest_s: dict[str, float] = field(default_factory=dict)  # action type -> rest after it ran
    max_doublings: int = 0  # of the gap after suggestions in a row that timed out
    unanswered: int = 0  # learner suggestions in a row that timed out
    _ran_at: dict[str, float] = field(default_factory=dict)  # action type -> when it last ran

    def offer(self, candidate: Candidate, now: float) -> None:
        """Queue a candidate; the newest per action type replaces an older one."""
        self._queue = [q for q in self._queue if q[3].action_type != candidate.action_type]
        heapq.heapify(self._queue)
        item = (PRIORITY.get(candidate.action_type, 9), next(self._order), now, candidate)
        heapq.heappush(self._queue, item)

    def _may_suggest(self, now: float, *, speaking: bool) -> bool:
        if self.pending is not None or speaking:
            return False
        gap = self.min_interval_s * 2 ** min(self.unanswered, self.max_doublings)
        return self.last_suggested_at is None or now - self.last_suggested_at >= gap

    def drop_offers(self) -> None:
        """Drop the queued learner candidates: they describe the moment just turned down (a
        refusal, a "not now"), and the next tick's decision knows the answer (issue 32)."""
        self._queue = [q for q in self._queue if q[3].origin is not Origin.LEARNER]
        heapq.heapify(self._queue)

    def resting(self, action_type: str, now: float) -> bool:
        """Whether an action of this type ran too recently for the learner to suggest it."""
        ran = self._ran_at.get(action_type)
        return ran is not None and now - ran < self.rest_s.get(action_type, 0.0)

    def _ran(self, resolution: Resolution, now: float) -> Resolution:
        if resolution.execute:
            self._ran_at[resolution.candidate.action_type] = now
        return resolution

    def release(self, now: float, *, speaking: bool) -> list[Pending | Resolution]:
        """Move queued candidates on: to the tablet, or (autonomous) straight to execution."""
        out: list[Pending | Resolution] = []
        while self._queue:
            _, _, offered_at, candidate = self._queue[0]
            task = candidate.origin is Origin.PROGRAMME
            learner = candidate.origin is Origin.LEARNER
            stale = not task and now - offered_at > CANDIDATE_TTL_S
            if stale or (learner and self.resting(candidate.action_type, now)):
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
                out.append(self._ran(Resolution(candidate, None, True, None, outcome), now))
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
        if not task:
            self.unanswered = 0
        return self._ran(self._answered(pending_id, candidate, answer, style=style), now)

    def _answered(
        self, pending_id: str, candidate: Candidate, answer: Answer, *, style: str | None
    ) -> Resolution:
        task = candidate.origin is Origin.PROGRAMME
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

    def expire(self, now: float, *, seen: bool = True) -> Resolution | None:
        """Passive acceptance: the pending item timed out and runs. Unless `seen`, nobody could
        have answered it (issue 33): it is `unseen`, teaches nothing, and only a run or walk
        runs (the programme keeps time); nor does it lengthen the gap: nobody was asked."""
        if self.pending is None or now < self.pending.expires_at:
            return None
        pending, self.pending = self.pending, None
        if not seen:
            task = pending.candidate.origin is Origin.PROGRAMME
            self._resolved[pending.id] = "unseen"
            return self._ran(Resolution(pending.candidate, None, task, pending.id, "unseen"), now)
        self._resolved[pending.id] = "passive_accepted"
        if pending.candidate.origin is Origin.LEARNER:
            self.unanswered += 1
        return self._ran(
            Resolution(
                pending.candidate, Validation.PASSIVE_ACCEPTED, True, pending.id, "passive_accepted"
            ),
            now,
        )

    def withdraw(self) -> Resolution | None:
        """End the pending learner suggestion unanswered and untaught (a mode switch, or the
        instructor initiating another action); a run or walk is never withdrawn."""
        pending = self.pending
        if pending is None or pending.candidate.origin is not Origin.LEARNER:
            return None
        self.pending = None
        self._resolved[pending.id] = "withdrawn"
        return Resolution(pending.candidate, None, False, pending.id, "withdrawn")

    def initiate(self, candidate: Candidate, now: float | None = None) -> Resolution:
        """An action the instructor chose: an exemplar, executed at once."""
        resolution = Resolution(candidate, Validation.EXPERT_INITIATED, True, None, "initiated")
        if now is None:
            return resolution
        self.unanswered = 0
        return self._ran(resolution, now)
