"""Issue 33, item 16: `help.call`, the kiosk's "I need to stop" or "I need help", over the real
websocket: its own kiosk only, logged before the tablet hears it, a repeat logged once."""

from __future__ import annotations

import pytest
from sqlalchemy import select

from app.auth.models import Role
from app.sessions.models import SessionEvent
from tests.sessions.live import CommandFailed, running_server
from tests.sessions.test_session_protocol import make_participant


@pytest.mark.parametrize("backend", ["sqlite", "postgres"], indirect=True)
async def test_a_kiosk_calls_for_its_own_session_and_the_tablet_hears_it(database_url: str):
    async with running_server(database_url) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        async with (
            server.client(token=token) as tablet,
            server.client(kiosk=True) as kiosk,
            server.client(kiosk=True) as stranger,
        ):
            sid = (await kiosk.call("session.start", participant_id=pid))["session_id"]
            await tablet.call("session.subscribe", session_id=sid)
            await kiosk.call("session.subscribe", session_id=sid)
            await server.advance(1)
            told = await kiosk.call("help.call", session_id=sid, need="stop")
            assert told["repeated"] is False
            event = (await tablet.wait(lambda: tablet.of("help_called")))[0]
            assert event["need"] == "stop"
            # committed before the tablet was told: the log has it under the seq it came with
            async with server.app.state.sessionmaker() as db:
                logged = (
                    await db.scalars(
                        select(SessionEvent).where(
                            SessionEvent.session_id == sid, SessionEvent.type == "help_called"
                        )
                    )
                ).all()
            assert [(e.seq, e.payload) for e in logged] == [(told["seq"], {"need": "stop"})]
            # The same call again within 10 s is the one made: one event, not two.
            again = await kiosk.call("help.call", session_id=sid, need="stop")
            assert again == {"need": "stop", "seq": told["seq"], "repeated": True}
            await server.advance(11)
            later = await kiosk.call("help.call", session_id=sid, need="stop")
            assert later["repeated"] is False and later["seq"] > told["seq"]
            # Another kiosk may not call for this session; staff do not call at all.
            with pytest.raises(CommandFailed) as refused:
                await stranger.call("help.call", session_id=sid, need="help")
            assert refused.value.code == "forbidden"
            with pytest.raises(CommandFailed) as staff:
                await tablet.call("help.call", session_id=sid, need="help")
            assert staff.value.code == "forbidden"
            # Only the two calls there are; an unknown session is not_found.
            with pytest.raises(CommandFailed) as bad:
                await kiosk.call("help.call", session_id=sid, need="shout")
            assert bad.value.code == "invalid_format"
            with pytest.raises(CommandFailed) as gone:
                await kiosk.call("help.call", session_id=sid + 100, need="help")
            assert gone.value.code == "not_found"
            await tablet.call("session.stop", session_id=sid)
            with pytest.raises(CommandFailed) as ended:
                await kiosk.call("help.call", session_id=sid, need="help")
            assert ended.value.code in ("ended", "not_found")
            await kiosk.wait(lambda: len(kiosk.of("help_called")) == 2)  # it sees its calls too
