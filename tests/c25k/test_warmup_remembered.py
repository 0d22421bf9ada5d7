"""The warm-up's cue is remembered as the warm-up's (issue 23, noticed after item 3).

The first cue of a run says a line of dialogues/warmup.<style>.txt, but it is the programme's walk
action; the line it said was remembered under the walk, so the first walk of the run skipped the
walk's first line, and the next session's warm-up started again from its first. Now each line is
remembered under the dialogue it came from (`dialogue` in `action_executed`), live and in the log.
"""

from __future__ import annotations

from app.auth.models import Role
from app.settings import ROOT
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant

# Week 1 run 1: a 300 s warm-up, then a 60 s run; the walk after it is announced 15 s early.
WALK_CUE_S = 300 + 60 - 15


def lines(name: str) -> list[str]:
    text = (ROOT / "dialogues" / f"{name}.txt").read_text().splitlines()
    return [line for line in text if line.strip() and not line.startswith("#")]


def said(executed: dict) -> tuple[str, str, int]:
    return executed["dialogue"], executed["style"], executed["utterance_index"]


async def test_each_cue_is_remembered_under_its_own_dialogue(database_url: str) -> None:
    async with running_server(database_url) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        async with server.client(token=token) as tablet:
            first = (await tablet.call("session.start", participant_id=pid))["session_id"]
            await tablet.call("session.subscribe", session_id=first)
            await server.advance(WALK_CUE_S + 8)  # nobody answers: each cue runs when it times out
            cues = [e for e in tablet.of("action_executed") if e["origin"] == "programme"]
            assert [(e["action"], e["dialogue"]) for e in cues] == [
                ("walk", "warmup"),
                ("run", "run"),
                ("walk", "walk"),
            ]
            warmup, _, walk = cues
            # Each is the first line of its own dialogue: the warm-up's did not count as a walk's.
            assert said(warmup)[2] == 0 and said(walk)[2] == 0
            assert warmup["utterance"].startswith(lines(f"warmup.{warmup['style']}")[0][:20])
            assert walk["utterance"].startswith(lines(f"walk.{walk['style']}")[0][:12])
            await tablet.call("session.stop", session_id=first)

            # The next session reads the log back: its warm-up says the warm-up's next line.
            second = (await tablet.call("session.start", participant_id=pid))["session_id"]
            await tablet.call("session.subscribe", session_id=second)
            await server.advance(8)
            again = [
                e
                for e in tablet.of("action_executed")
                if e["session_id"] == second and e["origin"] == "programme"
            ]
            assert [said(e) for e in again] == [("warmup", warmup["style"], 1)]
