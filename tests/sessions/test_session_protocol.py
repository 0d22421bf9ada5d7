"""A full week-1 session over the real websocket protocol, on the simulated clock."""

from __future__ import annotations

from datetime import datetime

import httpx
from sqlalchemy import select

from app.auth.models import Role
from app.learning.models import TrainingInstance
from app.participants.icons import ICONS
from app.participants.models import Participant
from app.sessions.models import SessionEvent
from tests.sessions.live import CommandFailed, running_server
from tests.test_participants import participant

WEEK_ONE_S = 30 * 60


async def make_participant(server, token: str, **overrides) -> int:
    """Enrol one; without an icon given, the first picture nobody with the same initial has
    (two tiles alike on the kiosk are refused, issue 33 item 12)."""
    async with httpx.AsyncClient(base_url=server.url) as http:
        if "icon" not in overrides:
            auth = {"Authorization": f"Bearer {token}"}
            taken = (await http.get("/api/participants", headers=auth)).json()
            first = overrides.get("display_name", participant()["display_name"])[:1]
            used = {p["icon"] for p in taken if p["display_name"][:1] == first}
            overrides["icon"] = next(i for i in ICONS if i not in used)
        answer = await http.post(
            "/api/participants",
            json=participant(**overrides),
            headers={"Authorization": f"Bearer {token}"},
        )
    assert answer.status_code == 201, answer.text
    pid = int(answer.json()["id"])
    # Committed before the 201 was sent: another connection sees it at once.
    async with server.app.state.sessionmaker() as db:
        assert await db.get(Participant, pid) is not None
    return pid


async def pending_suggestion(server, tablet, *, task: bool, after: int = 0, limit_s: float = 120):
    """Advance until a new suggestion (task or not) is on the tablet; return it."""
    for _ in range(int(limit_s * 2)):
        found = [s for s in tablet.of("suggestion")[after:] if s["task"] is task]
        if found:
            return found[0]
        await server.advance(0.5)
    raise AssertionError(f"no {'task' if task else 'learner'} suggestion within {limit_s} s")


async def decision(tablet, suggestion_id: str):
    return await tablet.wait(
        lambda: next((d for d in tablet.of("decision") if d["id"] == suggestion_id), None)
    )


async def test_a_week_one_session_end_to_end(database_url: str):
    # The walk-through follows Algorithm 3 (`knn`), which offers back a single exemplar at
    # once; the default `timing` learner waits for evidence of *when* (tests/learning).
    async with running_server(database_url, session={"classifier": "knn"}) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        async with server.client(token=token) as tablet, server.client(kiosk=True) as kiosk:
            people = await kiosk.call("participants.list")
            robin = {"id": pid, "display_name": "Robin", "icon": "fox", "week": 1, "run": 1}
            assert people == [robin | {"busy": False}]
            started = await kiosk.call("session.start", participant_id=pid)
            assert await kiosk.call("participants.list") == [robin | {"busy": True}]
            assert (started["week"], started["run"]) == (1, 1)
            sid = started["session_id"]
            await tablet.call("session.subscribe", session_id=sid)
            await kiosk.call("session.subscribe", session_id=sid)

            # The warm-up walk is a task action: it comes for style validation at once.
            warmup = await pending_suggestion(server, tablet, task=True)
            assert (warmup["action_type"], warmup["style"]) == ("walk", "neutral")
            # its first line names the warm-up (issue 23, item 3): dialogues/warmup.neutral.txt
            assert warmup["utterance"] == "We start with a warm-up walk of 5 minutes."
            assert warmup["expires_in_s"] == 6.0
            await tablet.call(
                "suggestion.answer", session_id=sid, suggestion_id=warmup["id"], answer="accept"
            )
            assert (await decision(tablet, warmup["id"]))["reward"] == 1
            await kiosk.wait(lambda: kiosk.of("subtitle"))
            assert kiosk.of("subtitle")[0]["text"] == warmup["utterance"]

            # An expert exemplar, then the learner offers the same in a similar state.
            await server.advance(20)
            await tablet.call(
                "action.initiate", session_id=sid, action_type="time", style="positive"
            )
            initiated = await tablet.wait(
                lambda: [d for d in tablet.of("decision") if d["outcome"] == "initiated"]
            )
            assert initiated[0]["reward"] == 1

            seen = len(tablet.of("suggestion"))
            refused = await pending_suggestion(server, tablet, task=False, after=seen)
            assert (refused["action_type"], refused["style"]) == ("time", "positive")
            assert "threshold" in refused["why"]
            await tablet.call(
                "suggestion.answer", session_id=sid, suggestion_id=refused["id"], answer="refuse"
            )
            assert (await decision(tablet, refused["id"]))["reward"] == -1

            seen = len(tablet.of("suggestion"))
            later = await pending_suggestion(server, tablet, task=False, after=seen)
            await tablet.call(
                "suggestion.answer", session_id=sid, suggestion_id=later["id"], answer="not_now"
            )
            assert (await decision(tablet, later["id"]))["outcome"] == "not_now"

            # Another exemplar; nobody answers the suggestion it leads to, on the tablet that
            # shows it: after 6 s it is passively accepted, and it runs (not on screen, it
            # would be `unseen`: tests/c25k/test_unseen.py).
            seen = len(tablet.of("suggestion"))
            await tablet.call(
                "action.initiate", session_id=sid, action_type="reward", style="positive"
            )
            ignored = await pending_suggestion(server, tablet, task=False, after=seen)
            await tablet.call("tablet.showing", session_id=sid, viewer="protocol", visible=True)
            subtitles_before = len(kiosk.of("subtitle"))
            await server.advance(7)
            timed_out = await decision(tablet, ignored["id"])
            assert (timed_out["outcome"], timed_out["reward"]) == ("passive_accepted", 0)
            await kiosk.wait(lambda: len(kiosk.of("subtitle")) > subtitles_before)

            # A PRE check reaches the kiosk; the answer reaches the tablet and the state.
            await tablet.call(
                "action.initiate", session_id=sid, action_type="check_user", style="sympathetic"
            )
            prompt = await kiosk.wait(lambda: kiosk.of("pre_prompt"))
            assert prompt[0]["answers"] == ["good", "ok", "not_great"]
            await kiosk.call("pre.answer", session_id=sid, answer="good")
            await tablet.wait(lambda: tablet.of("pre_answered"))
            await server.advance(1)
            last_state = await tablet.wait(
                lambda: tablet.of("state")[-1]["pre"] == "good" and tablet.of("state")[-1]
            )
            assert last_state["features"][9] == 1.0  # motivation: good
            assert last_state["heart_rate_bpm"] > 40
            assert last_state["speed_mph"] == round(last_state["speed_kmh"] / 1.609344, 2)

            # The kiosk sees what the participant may see, nothing of their data.
            assert {e["event"]["type"] for e in kiosk.events} <= {
                "session_started",
                "segment_started",
                "subtitle",
                "pre_prompt",
                "pre_answered",
                "state",
            }
            for seen in kiosk.of("state"):  # where the run is, and nothing of the participant
                assert set(seen) == {"session_id", "type", "at", "segment", "elapsed_s"}

            # Switch to autonomous and let it run to the end of the programme run.
            await tablet.call("session.mode", session_id=sid, mode="autonomous")
            await server.advance(WEEK_ONE_S - server.clock.now() + 2)
            ended = await tablet.wait(lambda: tablet.of("session_ended"))
            assert ended[0]["status"] == "completed"
            record = ended[0]["summary"]["user_record"]
            assert record["runs_completed"] == 1
            assert record["time_on_programme_s"] == WEEK_ONE_S
            assert 7.5 < record["average_speed_kmh"] < 9.5  # simulated running pace 8.5 km/h

            # Every run was announced on schedule, 15 s before it starts (within the 6 s the
            # instructor has to validate its style while supervised).
            t0 = datetime.fromisoformat(tablet.of("session_started")[0]["at"])
            runs = [
                (datetime.fromisoformat(e["at"]) - t0).total_seconds()
                for e in tablet.of("action_executed")
                if e["action"] == "run" and e["origin"] == "programme"
            ]
            starts = [300 + 150 * k for k in range(8)]  # 8 x (run 1 min, walk 1.5 min) from 5:00
            assert len(runs) == 8
            for announced, start in zip(runs, starts, strict=True):
                assert start - 15 <= announced <= start - 15 + 6.5

            seqs = tablet.seqs()
            assert seqs == list(range(1, len(seqs) + 1))  # every event once, in order

        async with server.app.state.sessionmaker() as db:
            instances = (
                await db.scalars(select(TrainingInstance).order_by(TrainingInstance.id))
            ).all()
            logged = (
                await db.scalars(select(SessionEvent).where(SessionEvent.session_id == sid))
            ).all()
        rewards = {(i.learner, i.label, i.reward) for i in instances}
        assert ("style", "neutral", 1) in rewards  # the accepted warm-up walk's style
        assert ("action_type", "time", 1) in rewards  # initiated
        assert ("action_type", "time", -1) in rewards  # refused
        assert ("action_type", "wait", 1) in rewards  # not now
        assert any(i.reward == 0 for i in instances)  # passive acceptance
        assert all(i.event_id is not None and i.session_id == sid for i in instances)
        assert len(logged) == seqs[-1]
        said = [argument for command, argument in server.robot.commands if command == "say"]
        assert kiosk.of("subtitle")[0]["text"] in said


async def test_bad_commands_get_clear_errors_and_the_session_carries_on(database_url: str):
    async with running_server(database_url) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        async with server.client(token=token) as tablet:
            sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
            await tablet.call("session.subscribe", session_id=sid)
            await tablet.send_raw("{not json")
            await tablet.wait(
                lambda: (
                    any(r["type"] == "error" and r["id"] is None for r in tablet.results.values())
                    or tablet.other
                )
            )
            for body, code in [
                (
                    {
                        "type": "action.initiate",
                        "session_id": sid,
                        "action_type": "dance",
                        "style": "positive",
                    },
                    "unknown_action",
                ),
                (
                    {
                        "type": "action.initiate",
                        "session_id": sid,
                        "action_type": "social",
                        "style": "neutral",
                    },
                    "unknown_action",
                ),
                (
                    {
                        "type": "action.initiate",
                        "session_id": sid,
                        "action_type": "run",
                        "style": "positive",
                    },
                    "task_keeps_time",
                ),
                (
                    {
                        "type": "suggestion.answer",
                        "session_id": sid,
                        "suggestion_id": "nope",
                        "answer": "accept",
                    },
                    "unknown_suggestion",
                ),
                (
                    {
                        "type": "suggestion.answer",
                        "session_id": sid,
                        "suggestion_id": "x",
                        "answer": "maybe",
                    },
                    "invalid_format",
                ),
                ({"type": "session.fly"}, "unknown_command"),
                ({"type": "pre.answer", "session_id": 999, "answer": "good"}, "not_found"),
            ]:
                kind = body.pop("type")
                try:
                    await tablet.call(kind, **body)
                except CommandFailed as error:
                    assert error.code == code, (kind, body, error)
                else:
                    raise AssertionError(f"{kind} {body} should have failed with {code}")
            before = len(tablet.of("state"))
            await server.advance(5)
            await tablet.wait(lambda: len(tablet.of("state")) >= before + 10)
        async with server.client(kiosk=True) as kiosk:
            try:
                await kiosk.call(
                    "action.initiate", session_id=sid, action_type="time", style="positive"
                )
            except CommandFailed as error:
                assert error.code == "forbidden"
            else:
                raise AssertionError("a kiosk must not initiate actions")
