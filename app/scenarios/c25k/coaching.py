"""One participant's coached run (paper 000, Section II.D), as a pure state machine.

Each 2 Hz tick: the programme manager's position and cues, a sensor reading, the Table III
state, the learner's (or the heuristic's) candidate, the moderator's timeouts and releases. The
instructor's answers, their own actions, the participant's PRE answer and a mode switch change
it the same way. Every method takes the time and returns a `Batch`, the events to log with the
training instances each one taught and the robot commands to send; the runner (runner.py)
commits the batch, and only then is it published and the robot told. Nothing here waits, reads
the database or talks to a robot.
"""

from __future__ import annotations

import random
from datetime import datetime
from typing import TYPE_CHECKING, Any, Protocol

from app.behaviour.manager import BehaviourManager
from app.learning.actions import UnknownAction
from app.learning.answers import RecentAnswers
from app.learning.dual import DualLearner
from app.learning.quiet import QuietSampler
from app.learning.rewards import TrainingExample
from app.moderation.moderator import (
    MAX_DOUBLINGS,
    ActionModerator,
    Answer,
    Candidate,
    ModerationError,
    Origin,
    Pending,
)
from app.moderation.screens import Screens
from app.programme.manager import Position, ProgrammeManager
from app.programme.plan import Segment
from app.robot.vocabulary import SAY
from app.scenarios.c25k import asking, decisions, payloads, policy
from app.scenarios.c25k.actions import NEUTRAL
from app.scenarios.c25k.analyser import StateAnalyser
from app.scenarios.c25k.decisions import PRE_ANSWERS
from app.scenarios.c25k.heuristic import HeuristicController
from app.scenarios.c25k.records import Batch, Stats
from app.scenarios.c25k.state import UserRecord
from app.sensors.readings import FaceIn, HeartRateIn, SpeedIn
from app.sensors.simulated import SensorSource
from app.sessions.kinds import Condition

if TYPE_CHECKING:
    from app.sessions.engine import EngineSettings

UNDO_WINDOW_S = 15.0  # long enough to notice a mis-tap, short enough to mean "that one"


class Shared(Protocol):
    """What a coached run reads of what every session shares (the engine). Read at each use:
    a rebuild (an undo, another process's instances) replaces the learner."""

    @property
    def learner(self) -> DualLearner: ...

    @property
    def behaviour(self) -> BehaviourManager: ...

    @property
    def settings(self) -> EngineSettings: ...

    @property
    def programme_duration_s(self) -> float: ...

    def taught(self) -> None:
        """Say the learner was taught or made to forget (`needs_examples` may change)."""

    def needs_examples(self) -> bool:
        """The learner's `needs_examples` (the engine keeps it until the learner changes)."""


class Coaching:
    def __init__(
        self,
        shared: Shared,
        *,
        session_id: int,
        condition: Condition,
        participant_id: int,
        name: str,
        record: UserRecord,
        programme_before_s: float,
        week: int,
        run: int,
        segments: list[Segment],
        heard: dict[tuple[str, str], int],
        sensors: SensorSource | None,
        seed: int,
        started_at: float,
    ) -> None:
        settings = shared.settings
        self.shared = shared
        self.id = session_id
        self.condition = condition
        self.participant_id = participant_id
        self.name = name
        self.week, self.run = week, run
        self.programme_before_s = programme_before_s
        self.programme = ProgrammeManager(segments, lead_s=settings.lead_s)
        heuristic = condition is Condition.HEURISTIC
        self.moderator = ActionModerator(
            min_interval_s=settings.heuristic_interval_s if heuristic else settings.min_interval_s,
            timeout_s=settings.timeout_s,
            autonomous=condition is not Condition.SUPERVISED,
            prefix=f"{session_id}-",
            rest_s={"check_user": settings.check_in_rest_s} if settings.check_in_rest_s else {},
            max_doublings=MAX_DOUBLINGS if settings.timeout_backoff else 0,
        )
        self.heuristic = HeuristicController() if heuristic else None
        self.screens = Screens()  # the tablets showing this run (live: unseen never runs)
        self.rng = random.Random(seed)
        self.coin = asking.Coin(seed)  # Algorithm 2's, each tick's own (asking.py)
        self.ticks = 0
        self.analyser = StateAnalyser(record=record, sensors=sensors)
        self.heard = heard  # the last line said of each dialogue, across this person's runs
        self.last_line: str | None = None  # the last line this person was told or offered
        self.started_at = started_at
        self.robot_online = True
        self.segment_index = -1
        self.last_action_at: float | None = None
        # The robot's action before the last, and who made the last (the simulation's metrics
        # read the expert's moments as if a learner action just made had not happened yet).
        self.action_before_at: float | None = None
        self.last_origin: Origin | None = None
        self.speaking_until = 0.0
        self.state: tuple[float | None, ...] = ()
        self.stats = Stats()
        # The newest decision that trained the learner, for undo: (outcome, examples, when).
        self.last_trained: tuple[str, list[TrainingExample], float] | None = None
        self.quiet = QuietSampler()  # supervised ticks where the instructor chose nothing
        self.answers = RecentAnswers()  # what the instructor just turned down for this person
        self.readiness = asking.Projection(
            min_interval_s=settings.min_interval_s, started_at=started_at
        )

    # -- where the run is -----------------------------------------------------------------

    def elapsed(self, now: float) -> float:
        return now - self.started_at

    @property
    def mode(self) -> str:
        if self.condition is Condition.HEURISTIC:
            return "heuristic"
        return "autonomous" if self.moderator.autonomous else "supervised"

    def finished(self, now: float) -> bool:
        return self.programme.finished(self.elapsed(now))

    @property
    def pre(self) -> str | None:
        return self.analyser.pre

    @pre.setter
    def pre(self, answer: str | None) -> None:
        self.analyser.pre = answer

    def intro(self) -> dict[str, Any]:
        """`session_started`'s payload."""
        return {
            "participant_id": self.participant_id,
            "display_name": self.name,
            "week": self.week,
            "run": self.run,
            "condition": self.condition.value,
            "segments": [{"kind": s.kind, "seconds": s.seconds} for s in self.programme.segments],
            "duration_s": self.programme.duration,
        }

    def resume_at(self, now: float, *, elapsed_s: float, cues_from_s: float) -> None:
        """Carry on a run another process started `elapsed_s` ago: the cues and countdowns due
        before `cues_from_s` stay past, and the segment is the one `elapsed_s` falls in."""
        self.started_at = now - elapsed_s
        self.programme.due(cues_from_s)
        self.programme.counting(cues_from_s)
        self.segment_index = self.programme.position(elapsed_s).index

    def summary(self, now: float) -> dict[str, Any]:
        """What the run did: the session's summary, stored with its end."""
        learner = self.shared.learner
        return {
            "elapsed_s": round(self.elapsed(now), 1),
            "suggestions": self.stats.suggestions,
            "outcomes": dict(sorted(self.stats.outcomes.items())),
            "executed": self.stats.executed,
            "robot_errors": self.stats.robot_errors,
            "instances_added": self.stats.instances,
            "threshold": {
                "style": learner.style.threshold,
                "action_type": learner.action_type.threshold,
            },
        }

    # -- the 2 Hz tick --------------------------------------------------------------------

    def tick(self, now: float, wall: datetime) -> Batch:
        """One 2 Hz step: the segment, the state, the programme's cues and countdown, this
        tick's candidate, and whatever the moderator lets go."""
        elapsed = self.elapsed(now)
        position = self.programme.position(elapsed)
        batch = Batch()
        if position.index != self.segment_index:
            self.segment_index = position.index
            s = position.segment
            batch.add(
                "segment_started", {"index": position.index, "kind": s.kind, "seconds": s.seconds}
            )
        self._sense(now, wall, position)
        batch.add("state", self._shown(now, position))
        self._follow_programme(now, elapsed, batch)
        self.ticks += 1
        self.coin.at(self.ticks)
        # Only a tick whose decision the moderator or readiness can take asks the learner.
        candidate = policy.candidate(self, position, now) if asking.asks(self, now) else None
        if candidate is not None:
            self.moderator.offer(candidate, now)
        self._moderate(now, batch)
        self._sample_quiet(now, batch)
        return batch

    def _sense(self, now: float, wall: datetime, position: Position) -> None:
        """This tick's readings into Table III's state."""
        elapsed = position.session_elapsed
        self.analyser.read(now, wall=wall, position=position)
        since = elapsed if self.last_action_at is None else now - self.last_action_at
        self.state = self.analyser.state(
            position,
            session_elapsed_s=elapsed,
            session_duration_s=self.programme.duration,
            programme_elapsed_s=self.programme_before_s + elapsed,
            programme_duration_s=self.shared.programme_duration_s,
            since_last_action_s=since,
        )

    def _shown(self, now: float, position: Position) -> dict[str, Any]:
        """The `state` event: the features and what the tablet shows beside them."""
        a, learner = self.analyser, self.shared.learner
        return payloads.state(
            features=self.state,
            position=position,
            heart_rate=a.heart_rate,
            speed_kmh=a.speed_kmh,
            pre=a.pre,
            mode=self.mode,
            pending=self.moderator.pending,
            robot_online=self.robot_online,
            speaking=now < self.speaking_until,
            sensors=a.hub.status(now),
            thresholds={
                "style": learner.style.threshold,
                "action_type": learner.action_type.threshold,
            },
            readiness=self.readiness.snapshot(now) | {"needs_examples": self._needs_examples()},
        )

    def _needs_examples(self) -> bool:
        """Supervised, and the learner would suggest nothing anywhere yet: the tablet asks the
        instructor to show it (issue 32's cold start)."""
        return self.mode == "supervised" and self.shared.needs_examples()

    def _follow_programme(self, now: float, elapsed: float, batch: Batch) -> None:
        """The runs and walks due (to the moderator, first in line) and the countdown's words."""
        for cue in self.programme.due(elapsed):
            task = Candidate(
                cue.action_type,
                self._task_style(),
                cue.action_type,
                Origin.PROGRAMME,
                self.state,
                "programme schedule",
                cue.index,
            )
            self.moderator.offer(task, now)
        for word in self.programme.counting(elapsed):
            batch.add("subtitle", {"text": word.shown, "style": self._task_style()})
            batch.commands.append((SAY, word.said))
            self.speaking_until = max(self.speaking_until, now + 1.0)  # a word a second

    def _moderate(self, now: float, batch: Batch) -> None:
        """A suggestion timed out (passive acceptance, or unseen), then what the moderator
        releases. Simulations have no screens: every timeout there is the paper's passive one."""
        seen = not self.shared.settings.unseen_never_runs or self.screens.seen(now)
        expired = self.moderator.expire(now, seen=seen)
        if expired is not None:
            decisions.resolve(self, expired, batch, now)
        for item in self.moderator.release(now, speaking=now < self.speaking_until):
            if isinstance(item, Pending):
                decisions.suggest(self, item, batch, now)
            else:
                decisions.resolve(self, item, batch, now)

    def _sample_quiet(self, now: float, batch: Batch) -> None:
        """Supervised: learn from the instructor's silence, one held idle tick at a time."""
        learner = self.shared.learner
        if self.mode != "supervised" or not learner.samples_quiet:
            return
        idle = self.moderator.pending is None and now >= self.speaking_until
        for state in self.quiet.tick(now, self.state, idle=idle):
            examples = learner.learn_quiet(state)
            self.shared.taught()
            self.stats.instances += len(examples)
            batch.add("quiet_tick", {"instances": len(examples)}, examples)

    def submit(
        self, reading: HeartRateIn | SpeedIn | FaceIn, *, now: float, wall: datetime
    ) -> dict[str, float]:
        """A device's reading (validated; raises ReadingRejected); it counts from the next tick."""
        return self.analyser.submit(reading, now=now, wall=wall)

    def _task_style(self) -> str:
        if self.heuristic is not None:
            return NEUTRAL
        return self.shared.learner.task_style(self.state, default=NEUTRAL)

    # -- what the instructor and the kiosk do ---------------------------------------------

    def _supervised(self) -> None:
        if self.mode != "supervised":
            raise ModerationError(
                "not_supervised", f"session {self.id} runs {self.mode}: there is nothing to answer"
            )

    def answer(
        self, now: float, pending_id: str, reply: Answer, *, style: str | None = None
    ) -> Batch:
        """Accept (optionally in another style), refuse or say "not now" to the pending item."""
        self._supervised()
        if style is not None:
            self.shared.learner.space.check_style(style)
        batch = Batch()
        decisions.resolve(
            self, self.moderator.answer(pending_id, reply, now, style=style), batch, now
        )
        return batch

    def initiate(self, now: float, action_type: str, style: str) -> Batch:
        """An expert exemplar: the instructor's own choice of social-support action, run at once."""
        self._supervised()
        space = self.shared.learner.space
        if space.is_task(action_type):
            raise ModerationError("task_keeps_time", "runs and walks come from the programme")
        action = space.resolve(action_type, style, self.rng)
        if action is None:
            raise UnknownAction(f"there is no {{{action_type}, {style}}} pairing")
        if not self.state:
            # Found by the role tests: nothing to learn from before the first 2 Hz tick.
            raise ModerationError("starting", "the session is starting: try again in a moment")
        # Initiating what is suggested answers it; anything else ends it (issue 33, item 4: the
        # check-in tapped on the grid was asked again when its suggestion timed out).
        pending = self.moderator.pending
        if (
            pending is not None
            and pending.candidate.origin is Origin.LEARNER
            and (pending.candidate.action_type, pending.candidate.style) == (action_type, style)
        ):
            return self.answer(now, pending.id, Answer.ACCEPT)
        candidate = Candidate(
            action_type, style, action.name, Origin.INSTRUCTOR, self.state, "instructor"
        )
        batch = Batch()
        self._withdraw(batch, now)
        decisions.resolve(self, self.moderator.initiate(candidate, now), batch, now)
        return batch

    def _withdraw(self, batch: Batch, now: float) -> None:
        withdrawn = self.moderator.withdraw()
        if withdrawn is not None:
            decisions.resolve(self, withdrawn, batch, now)

    def answer_pre(self, reply: str) -> Batch:
        """The participant's PRE answer, from the kiosk: it reaches the state at the next tick."""
        if reply not in PRE_ANSWERS:
            raise ModerationError("bad_answer", f"a PRE answer is one of {', '.join(PRE_ANSWERS)}")
        self.pre = reply
        batch = Batch()
        batch.add("pre_answered", {"answer": reply})
        return batch

    def switch_mode(self, now: float, mode: str) -> Batch:
        """Supervised to autonomous (ML-A) and back; a pending suggestion is withdrawn."""
        if self.mode == "heuristic":
            raise ModerationError("heuristic", "a heuristic session has no learner to switch")
        if mode not in ("supervised", "autonomous"):
            raise ModerationError("bad_mode", "mode is supervised or autonomous")
        batch = Batch()
        if mode == "autonomous":
            self._withdraw(batch, now)
        self.moderator.autonomous = mode == "autonomous"
        batch.add("mode_changed", {"mode": mode})
        return batch

    def take_back(self, now: float) -> tuple[str, list[TrainingExample]]:
        """The newest decision that trained the learner, taken back within UNDO_WINDOW_S: its
        outcome and examples, for the caller to revoke and forget (then `undone`)."""
        self._supervised()
        if self.last_trained is None:
            raise ModerationError("nothing_to_undo", "there is no decision to undo")
        outcome, examples, at = self.last_trained
        if now - at > UNDO_WINDOW_S:
            raise ModerationError(
                "too_late", f"a decision can be undone for {UNDO_WINDOW_S:g} s after it"
            )
        self.last_trained = None
        return outcome, examples

    def undone(self, outcome: str, *, instances: int, rebuilt: bool) -> Batch:
        batch = Batch()
        batch.add(
            "decision_undone", {"outcome": outcome, "instances": instances, "rebuilt": rebuilt}
        )
        return batch

    # -- what the robot did ---------------------------------------------------------------

    def robot_failed(self, message: str, command: str) -> Batch:
        self.robot_online = False
        self.stats.robot_errors += 1
        batch = Batch()
        batch.add("robot_error", {"message": message, "command": command})
        return batch

    def robot_back(self, robot: str) -> Batch:
        """The robot carried out an action after failing one; nothing if it never failed."""
        batch = Batch()
        if not self.robot_online:
            self.robot_online = True
            batch.add("robot_online", {"robot": robot})
        return batch
