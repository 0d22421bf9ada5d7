"""A process that dies with many sessions is taken over in a few rounds, not one a round.

Two server processes' apps on one database and one Redis, each on its own simulated clock. A
starts `SESSIONS` sessions and then stops (its clock, and so its keeper, never moves again). B's
clock runs past the leases: before, B's keeper took one lapsed lease a round and resumed it with
a rebuild of the shared learner of its own, so the last of 100 sessions waited 100 rounds and
100 rebuilds; now a round takes up to `TAKES_PER_ROUND`, resumed after one rebuild for them all.
"""

from __future__ import annotations

import pytest

from app.auth.models import Role
from app.scenarios.c25k import keeper
from app.sessions import leases
from tests.sessions.test_session_protocol import make_participant
from tests.test_participants import participant
from tests.test_redis_hub import two_servers

SESSIONS = 6


@pytest.mark.parametrize("backend", ["sqlite", "postgres"], indirect=True)
async def test_the_sessions_of_a_dead_process_are_taken_in_one_round_and_one_rebuild(
    database_url: str,
) -> None:
    assert SESSIONS <= keeper.TAKES_PER_ROUND
    async with two_servers(database_url) as (a, b):
        token = await a.token(Role.INSTRUCTOR)
        async with a.client(token=token) as tablet:
            started = []
            for n in range(SESSIONS):
                code = f"D{n:02d}"
                pid = await make_participant(
                    a, token, code=code, display_name=participant(code=code)["display_name"]
                )
                started.append(
                    (await tablet.call("session.start", participant_id=pid))["session_id"]
                )
        await a.advance(1)  # A renews once, then dies: its leases end at its 1 s + LEASE_S
        engine = b.app.state.engine
        rebuilds = engine.rebuilds_asked
        # B's clock: past the leases (LEASE_S + 1 s), then its next round takes them all
        await b.advance(leases.LEASE_S + 2)
        await b.advance(2)  # their resumes, one rebuild and a few reads each
        assert sorted(sid for sid in started if sid in engine.live) == sorted(started)
        assert engine.takeovers == SESSIONS
        # one rebuild for the round's takes (one a session before: SESSIONS rebuilds)
        assert engine.rebuilds_asked - rebuilds == 1
