"""A session's end that is cut off and tried again leaves no gap before `session_ended`.

The watchdog gives ending a stuck session 5 s and tries again next round; a close whose
transaction was cut off had already counted `session_ended`'s seq, so the second try wrote it
one further on: a gap every tablet reads as a lost event (issue 31's two-process bench under
load: 3 sessions ended so, each missing the seq before its `session_ended`)."""

from __future__ import annotations

from typing import Any

import pytest
from sqlalchemy import select

from app.auth.models import Role
from app.db import create_engine
from app.sessions import close, service
from app.sessions.models import SessionEvent
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant


@pytest.mark.parametrize("backend", ["sqlite", "postgres"], indirect=True)
async def test_an_end_cut_off_and_tried_again_leaves_no_gap(
    database_url: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    async with running_server(database_url) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        async with server.client(token=token) as tablet:
            sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
            await server.advance(2)
            runner = server.app.state.engine.live[sid]
            real, cuts = service.append, [TimeoutError("cut off")]

            async def cut_once(*args: Any, **kwargs: Any) -> Any:
                if cuts:
                    raise cuts.pop()
                return await real(*args, **kwargs)

            monkeypatch.setattr(close.service, "append", cut_once)
            with pytest.raises(TimeoutError):
                await runner.abandon("ended by the watchdog")
            await runner.abandon("ended by the watchdog")
            assert runner.done.is_set()
    database = create_engine(database_url)
    async with database.connect() as connection:
        stored = (
            await connection.execute(
                select(SessionEvent.seq, SessionEvent.type)
                .where(SessionEvent.session_id == sid)
                .order_by(SessionEvent.seq)
            )
        ).all()
    await database.dispose()
    seqs = [seq for seq, _ in stored]
    assert seqs == list(range(1, len(seqs) + 1))  # 8171963: one missing before the end
    assert stored[-1][1] == "session_ended"
