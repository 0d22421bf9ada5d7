"""One live C25K session (paper 000, Section II.D): the 2 Hz loop.

Each tick: the programme manager's position and cues, a sensor reading, the Table III state,
the learner's (or the heuristic's) candidate, the moderator's timeouts and releases. Every
change is an event; a tick's events commit in one transaction, and only then are they
published and the robot told. The instructor's and kiosk's commands are in `commands.py`.
"""

from __future__ import annotations

import asyncio
import random
from typing import Any

from app.kit import logs
from app.learning.quiet import QuietSampler
from app.learning.readiness import Readiness
from app.learning.rewards import TrainingExample, Validation
from app.moderation.moderator import (
    MAX_DOUBLINGS,
    ActionModerator,
    Candidate,
    Origin,
    Pending,
    Resolution,
)
from app.participants.models import Participant
from app.programme.manager import ProgrammeManager
from app.programme.plan import Segment
from app.robot import base as robot
from app.scenarios.c25k import ending, payloads, policy
from app.scenarios.c25k.actions import NEUTRAL
from app.scenarios.c25k.analyser import StateAnalyser
from app.scenarios.c25k.heuristic import HeuristicController
from app.scenarios.c25k.perform import perform
from app.scenarios.c25k.records import Batch, Stats, user_record
from app.scenarios.c25k.state import C25K_SCHEMA
from app.sensors.readings import FaceIn, HeartRateIn, SpeedIn
from app.sensors.simulated import SensorSource, SimulatedSensors
from app.sessions.engine import Engine
from app.sessions.log import EventLog
from app.sessions.models import Condition, Session, Status

PRE_ANSWERS = ("good", "ok", "not_great")
OWN = ("initiated", "accepted", "restyled")  # the instructor's own choices of action


class SessionRunner:
    def __init__(
        self,
        engine: Engine,
        *,
        session: Session,
        participant: Participant,
        week: int,
        run: int,
        segments: list[Segment],
        heard: dict[tuple[str, str], int],
    ) -> None:
        settings = engine.settings
        self.engine = engine
        self.id = session.id
        self.condition = Condition(session.condition)
        self.participant_id = participant.id
        self.name = participant.display_name
        self.week, self.run = week, run
        self.programme_before_s = participant.time_on_programme_s
        self.programme = ProgrammeManager(segments, lead_s=settings.lead_s)
        heuristic = self.condition is Condition.HEURISTIC
        self.moderator = ActionModerator(
            min_interval_s=settings.heuristic_interval_s if heuristic else settings.min_interval_s,
            timeout_s=settings.timeout_s,
            autonomous=self.condition is not Condition.SUPERVISED,
            prefix=f"{session.id}-",
            rest_s={"check_user": settings.check_in_rest_s} if settings.check_in_rest_s else {},
            max_doublings=MAX_DOUBLINGS if settings.timeout_backoff else 0,
        )
        self.heuristic = HeuristicController() if heuristic else None
        seed = settings.seed * 1_000_003 + session.id
        self.rng = random.Random(seed)
        sensors: SensorSource | None = None
        if engine.sensors_for is not None:
            sensors = engine.sensors_for(participant.id)
        elif settings.simulated_sensors:
            sensors = SimulatedSensors(resting_heart_rate=participant.resting_heart_rate, seed=seed)
        self.analyser = StateAnalyser(record=user_record(participant), sensors=sensors)
        self.robot = engine.robot_for(session.id)
        if isinstance(self.robot, robot.Sensing):  # its readings pass the same checks as a device's
            self.robot.sense(self.submit)
        self.robot_online = True
        self.heard = heard
        self.log = EventLog(
            engine.database, engine.hub, session.id, seq=0, flush_every=settings.flush_every
        )
        self.lock = asyncio.Lock()
        self.started_at = engine.clock.now()
        self.last_tick_at = self.started_at  # the watchdog's measure of a loop that stopped
        self._tick_began = self.started_at  # the 2 Hz schedule counts from each tick's start
        self.restarts = 0
        self.segment_index = -1
        self.last_action_at: float | None = None
        self.speaking_until = 0.0
        self.state: tuple[float | None, ...] = ()
        self.stats = Stats()
        # The newest decision that trained the learner, for undo: (outcome, examples, when).
        self.last_trained: tuple[str, list[TrainingExample], float] | None = None
        self.done = asyncio.Event()
        self.final_summary: dict[str, Any] | None = None  # as logged when the session ended
        self.resumed: dict[str, Any] | None = None  # set when this process took it over
        self.task: asyncio.Task[None] | None = None
        self._performing: set[asyncio.Task[None]] = set()
        self.quiet = QuietSampler()  # supervised ticks where the instructor chose nothing
        self.readiness = Readiness(
            min_interval_s=settings.min_interval_s, started_at=self.started_at
        )

    @property
    def elapsed(self) -> float:
        return self.engine.clock.now() - self.started_at

    @property
    def mode(self) -> str:
        if self.condition is Condition.HEURISTIC:
            return "heuristic"
        return "autonomous" if self.moderator.autonomous else "supervised"

    # -- the loop ----------------------------------------------------------------------------

    async def run_loop(self, *, restarted: dict[str, Any] | None = None) -> None:
        """Run the session to its end on the engine's clock (`restarted`: by the watchdog)."""
        logs.session_id.set(self.id)  # this task's log lines name the session
        async with self.lock:
            intro = Batch()
            if restarted is not None:  # this process's loop stalled or crashed
                await self.log.resync()
                intro.add("loop_restarted", restarted)
            elif self.resumed is not None:  # another process ran it until it died
                intro.add("session_resumed", self.resumed)
            else:
                intro.add("session_started", self._intro())
            self._tick_began = self.engine.clock.now()
            await self.commit(intro)
            self.last_tick_at = self.engine.clock.now()
        while not self.done.is_set():
            # 2 Hz from one tick's start to the next: the tick's own time (and any wait for the
            # lock or the writer) comes off the sleep, and a late tick does not make the rest late
            tick_s = self.engine.settings.tick_s
            await self.engine.clock.sleep(tick_s - min(tick_s, self._since_tick()))
            async with self.lock:
                if self.done.is_set():
                    break
                if self.programme.finished(self.elapsed):
                    await self.finish(Status.COMPLETED, "programme run completed")
                    break
                self._tick_began = self.engine.clock.now()
                await self.commit(self._tick())
                self.last_tick_at = self.engine.clock.now()
        if self._performing:
            await asyncio.gather(*self._performing, return_exceptions=True)

    def _since_tick(self) -> float:
        return self.engine.clock.now() - self._tick_began

    def launch(self, *, restarted: dict[str, Any] | None = None) -> None:
        """Start (or, after a stall, start again) the 2 Hz loop as this session's task."""
        self.last_tick_at = self.engine.clock.now()
        self.task = asyncio.create_task(
            self.run_loop(restarted=restarted), name=f"session-{self.id}"
        )
        self.engine.clock.watch(self.task)

    async def abandon(self, reason: str) -> None:
        """End the session for good (its loop could not be kept going)."""
        async with self.lock:
            if not self.done.is_set():
                await self.finish(Status.ABORTED, reason)

    def _intro(self) -> dict[str, Any]:
        return {
            "participant_id": self.participant_id,
            "display_name": self.name,
            "week": self.week,
            "run": self.run,
            "condition": self.condition.value,
            "segments": [{"kind": s.kind, "seconds": s.seconds} for s in self.programme.segments],
            "duration_s": self.programme.duration,
        }

    def _tick(self) -> Batch:
        now = self.engine.clock.now()
        position = self.programme.position(self.elapsed)
        batch = Batch()
        if position.index != self.segment_index:
            self.segment_index = position.index
            s = position.segment
            batch.add(
                "segment_started", {"index": position.index, "kind": s.kind, "seconds": s.seconds}
            )
        a = self.analyser
        a.read(now, wall=self.engine.clock.wall(), position=position)
        since = self.elapsed if self.last_action_at is None else now - self.last_action_at
        self.state = a.state(
            position,
            session_elapsed_s=self.elapsed,
            session_duration_s=self.programme.duration,
            programme_elapsed_s=self.programme_before_s + self.elapsed,
            programme_duration_s=self.engine.programme_duration_s,
            since_last_action_s=since,
        )
        batch.add(
            "state",
            payloads.state(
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
                    "style": self.engine.learner.style.threshold,
                    "action_type": self.engine.learner.action_type.threshold,
                },
                readiness=self.readiness.snapshot(now),
            ),
        )
        for cue in self.programme.due(self.elapsed):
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
        for word in self.programme.counting(self.elapsed):
            batch.add("subtitle", {"text": word.shown, "style": self._task_style()})
            batch.commands.append((robot.SAY, word.said))
            self.speaking_until = max(self.speaking_until, now + 1.0)  # a word a second
        candidate = policy.candidate(self, position)
        if candidate is not None:
            self.moderator.offer(candidate, now)
        expired = self.moderator.expire(now)
        if expired is not None:
            self.resolve(expired, batch)
        for item in self.moderator.release(now, speaking=now < self.speaking_until):
            if isinstance(item, Pending):
                self._suggest(item, batch)
            else:
                self.resolve(item, batch)
        self._sample_quiet(now, batch)
        return batch

    def _sample_quiet(self, now: float, batch: Batch) -> None:
        """Supervised: learn from the instructor's silence, one held idle tick at a time."""
        learner = self.engine.learner
        if self.mode != "supervised" or not learner.samples_quiet:
            return
        idle = self.moderator.pending is None and now >= self.speaking_until
        for state in self.quiet.tick(now, self.state, idle=idle):
            examples = learner.learn_quiet(state)
            self.stats.instances += len(examples)
            batch.add("quiet_tick", {"instances": len(examples)}, examples)

    def submit(self, reading: HeartRateIn | SpeedIn | FaceIn) -> dict[str, float]:
        """A device's reading (validated; raises ReadingRejected); it counts from the next tick."""
        return self.analyser.submit(
            reading, now=self.engine.clock.now(), wall=self.engine.clock.wall()
        )

    @property
    def pre(self) -> str | None:
        return self.analyser.pre

    @pre.setter
    def pre(self, answer: str | None) -> None:
        self.analyser.pre = answer

    def _task_style(self) -> str:
        if self.heuristic is not None:
            return NEUTRAL
        return self.engine.learner.task_style(self.state, default=NEUTRAL)

    # -- suggestions, decisions, execution -----------------------------------------------------

    def _dialogue(self, c: Candidate) -> str:
        """Whose lines the robot says: the first cue names the warm-up and the last the
        cool-down (issue 23, item 3), so they are their own dialogues, remembered as such."""
        segment = None if c.segment is None else self.programme.segments[c.segment]
        return segment.kind if segment and segment.kind in ("warmup", "cooldown") else c.action

    def _plan(self, c: Candidate) -> Any:
        position = self.programme.position(self.elapsed)
        segment = None if c.segment is None else self.programme.segments[c.segment]
        dialogue = self._dialogue(c)
        return self.engine.behaviour.plan(
            action=dialogue,
            style=c.style,
            last_index=self.heard.get((dialogue, c.style)),
            name=self.name,
            duration_s=None if segment is None else segment.seconds,
            remaining_s=position.segment.seconds - position.elapsed_in_segment,
        )

    def _suggest(self, pending: Pending, batch: Batch) -> None:
        if pending.candidate.origin is Origin.LEARNER:
            self.stats.suggestions += 1
        plan = self._plan(pending.candidate)
        text = None if plan.utterance is None else plan.utterance.text
        batch.add(
            "suggestion", payloads.suggestion(pending, utterance=text, started_at=self.started_at)
        )

    def _learning(self) -> bool:
        if self.mode == "supervised":
            return True
        return self.mode == "autonomous" and self.engine.settings.learn_when_autonomous

    def resolve(self, resolution: Resolution, batch: Batch) -> None:
        """Log a decision, train on it (Algorithm 1) and execute it if it runs."""
        c = resolution.candidate
        outcomes = self.stats.outcomes
        outcomes[resolution.outcome] = outcomes.get(resolution.outcome, 0) + 1
        validation = resolution.validation
        if validation is None and self.mode == "autonomous" and resolution.execute:
            # ML-A: the learner's own choice runs; learning from it, if at all, as passive.
            validation = Validation.PASSIVE_ACCEPTED if self._learning() else None
        examples: list[TrainingExample] = []
        if validation is not None and self._learning():
            examples = self.engine.learner.learn(
                action_type=c.action_type, style=c.style, state=c.state, validation=validation
            )
        self.stats.instances += len(examples)
        self._note(resolution)
        if examples:
            self.last_trained = (resolution.outcome, examples, self.engine.clock.now())
        batch.add(
            "decision", payloads.decision(resolution, validation, trained=bool(examples)), examples
        )
        if resolution.execute:
            self._execute(c, validation, batch)

    def _note(self, resolution: Resolution) -> None:
        """Readiness and quiet ticks: what this decision says about the instructor's timing."""
        c = resolution.candidate
        if self.mode != "supervised" or c.origin is Origin.PROGRAMME:
            return
        if resolution.outcome != "not_now":
            self.quiet.acted()  # the ticks just before a choice were not quiet
        if c.origin is Origin.LEARNER and resolution.validation is not None:
            self.readiness.answered(resolution.outcome)
        if resolution.outcome in OWN:
            self.readiness.own(self.engine.clock.now())

    def _execute(self, c: Candidate, validation: Validation | None, batch: Batch) -> None:
        plan = self._plan(c)
        now = self.engine.clock.now()
        respond = getattr(self.analyser.sensors, "respond", None)
        if respond is not None:  # a simulated person reacts to what the robot does
            respond(c.action, c.style, now)
        self.last_action_at = now
        self.speaking_until = now + plan.speaking_s
        self.stats.executed += 1
        text = None if plan.utterance is None else plan.utterance.text
        dialogue = self._dialogue(c)
        if plan.utterance is not None:  # the warm-up's line under the warm-up, not the walk
            self.heard[(dialogue, c.style)] = plan.utterance.index
        eye = self.engine.learner.space.eye_colour(c.style)
        executed = payloads.executed(c, validation, plan, eye_colour=eye, dialogue=dialogue)
        batch.add("action_executed", executed)
        batch.commands += plan.commands
        if text is not None:
            batch.add("subtitle", {"text": text, "style": c.style})
        if c.action == "check_pre":
            batch.add("pre_prompt", {"question": text, "answers": list(PRE_ANSWERS)})

    # -- commit, then tell the robot -----------------------------------------------------------

    async def commit(self, batch: Batch) -> None:
        """Log the batch in one transaction; after it commits, publish it and tell the robot."""
        await self.log.commit(
            batch.events, at=self.engine.clock.wall(), feature_schema_version=C25K_SCHEMA.version
        )
        if batch.commands:
            task = asyncio.create_task(self._perform(list(batch.commands)))
            self.engine.clock.watch(task)
            self._performing.add(task)
            task.add_done_callback(self._performing.discard)

    async def _perform(self, commands: list[tuple[str, str]]) -> None:
        await perform(self, commands)

    # -- the end -------------------------------------------------------------------------------

    async def finish(self, status: Status, reason: str) -> None:
        """Close the session, fold the run into the user record, log its summary."""
        await ending.finish(self, status, reason)
