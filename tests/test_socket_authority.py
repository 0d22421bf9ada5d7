"""Issue 17, items 3, 7 and 9: an open socket keeps only the authority its principal still has.

Tokens end with their account (a reused id on SQLite cannot inherit one), with a new role, and
at their expiry; sockets re-check on each command and are swept when idle; a revoked device's
sockets close. Before `auth`, a socket has a deadline, bounded ids and a bounded log.
"""

from __future__ import annotations

import asyncio
import json
import logging
import time
from typing import Any

import httpx
import pytest
import websockets
from sqlalchemy import select

from app.auth import principals, tokens
from app.auth import service as staff
from app.auth.models import Role, StaffAccount
from app.realtime import connection as connection_module
from app.realtime.endpoints import registry as commands
from app.realtime.protocol import MAX_ID
from app.sensors import service as sensors
from tests.conftest import STAFF, TEST_SECRET
from tests.sessions.live import CommandFailed, running_server


async def _account(server, role: Role) -> StaffAccount:
    async with server.app.state.sessionmaker() as db:
        found = await db.scalar(select(StaffAccount).where(StaffAccount.email == STAFF[role][0]))
    assert found is not None
    return found


async def _raw(server):
    return await websockets.connect(server.url.replace("http", "ws") + "/ws")


async def _ask(ws, message_id: int, type_: str, **body) -> dict:
    await ws.send(json.dumps({"id": message_id, "type": type_, **body}))
    return json.loads(await asyncio.wait_for(ws.recv(), 5))


async def _closed(ws) -> tuple[int | None, str | None]:
    """Wait (real time) until the server closes the socket; its close code and reason."""
    with pytest.raises(websockets.ConnectionClosed):
        async with asyncio.timeout(5):
            while True:
                await ws.recv()
    return ws.close_code, ws.close_reason


class TestTokensEndWithTheirAccount:
    async def test_a_deleted_accounts_token_does_not_become_the_next_account_with_its_id(
        self, database_url: str
    ):
        async with running_server(database_url) as server:
            # The newest account goes, so that SQLite gives its id to the next one.
            token = await server.token(Role.ADMIN)
            old = await _account(server, Role.ADMIN)
            async with server.app.state.sessionmaker() as db, db.begin():
                await staff.remove_staff(db, email=old.email)
            async with server.app.state.sessionmaker() as db, db.begin():
                admin = await staff.create_staff(
                    db, email="new-admin@test.lab", password="admin-pass-456", role=Role.ADMIN
                )
            if database_url.startswith("sqlite"):
                assert admin.id == old.id  # SQLite hands out the highest id + 1 again
            async with httpx.AsyncClient(base_url=server.url) as http:
                me = await http.get("/api/auth/me", headers={"Authorization": f"Bearer {token}"})
            assert me.status_code == 401
            ws = await _raw(server)
            answer = await _ask(ws, 1, "auth", token=token)
            assert answer["error"]["code"] == "unauthorized"
            await ws.close()

    async def test_a_new_role_ends_the_accounts_tokens(self, database_url: str):
        async with running_server(database_url) as server:
            token = await server.token(Role.RESEARCHER)
            async with server.app.state.sessionmaker() as db, db.begin():
                await staff.set_role(db, email=STAFF[Role.RESEARCHER][0], role=Role.ADMIN)
            async with httpx.AsyncClient(base_url=server.url) as http:
                me = await http.get("/api/auth/me", headers={"Authorization": f"Bearer {token}"})
                assert me.status_code == 401
            fresh = await server.token(Role.RESEARCHER)  # signing in again gives the new role
            async with httpx.AsyncClient(base_url=server.url) as http:
                me = await http.get("/api/auth/me", headers={"Authorization": f"Bearer {fresh}"})
            assert me.json()["role"] == "admin"


class TestOpenSocketsLoseTheirAuthority:
    async def test_the_next_command_after_expiry_is_refused_and_the_socket_closes_4001(
        self, database_url: str, monkeypatch: pytest.MonkeyPatch
    ):
        monkeypatch.setattr(principals, "SWEEP_S", 60.0)  # the command finds it, not the sweep
        async with running_server(database_url) as server:
            account = await _account(server, Role.INSTRUCTOR)
            # A few seconds of validity, then the test waits for it to lapse. (1.2 s was too
            # short for a loaded CI machine: the token lapsed before `auth`, once.)
            issued, valid_s = time.time(), 4.0
            short = tokens.issue(
                staff_id=account.id,
                role=account.role,
                key=account.token_key,
                secret=TEST_SECRET,
                minutes=valid_s / 60,  # type: ignore[arg-type]
            )
            ws = await _raw(server)
            assert (await _ask(ws, 1, "auth", token=short)).get("success") is True
            assert (await _ask(ws, 2, "sessions.list")).get("success") is True
            # `exp` is whole seconds: it may fall up to 1 s before issued + valid_s.
            await asyncio.sleep(max(0.0, issued + valid_s + 0.5 - time.time()))
            await ws.send(json.dumps({"id": 3, "type": "sessions.list"}))
            code, reason = await _closed(ws)
            assert code == 4001 and reason == principals.EXPIRED

    @pytest.mark.parametrize("change", ["role", "remove"])
    async def test_a_changed_or_removed_account_closes_its_sockets_4003(
        self, database_url: str, change: str, monkeypatch: pytest.MonkeyPatch
    ):
        monkeypatch.setattr(principals, "CHECK_S", 0.0)
        monkeypatch.setattr(principals, "SWEEP_S", 60.0)  # the command finds it, not the sweep
        async with running_server(database_url) as server:
            token = await server.token(Role.INSTRUCTOR)
            other = await server.token(Role.ADMIN)
            async with server.client(token=token) as tablet, server.client(token=other) as admin:
                await tablet.call("sessions.list")
                async with server.app.state.sessionmaker() as db, db.begin():
                    email = STAFF[Role.INSTRUCTOR][0]
                    if change == "role":
                        await staff.set_role(db, email=email, role=Role.RESEARCHER)
                    else:
                        await staff.remove_staff(db, email=email)
                with pytest.raises((CommandFailed, TimeoutError)):
                    await tablet.call("session.start", participant_id=1)
                await asyncio.wait_for(tablet._reader, 5)  # type: ignore[arg-type]
                assert tablet.socket.close_code == 4003
                assert tablet.socket.close_reason == principals.WITHDRAWN
                assert await admin.call("sessions.list") == []  # nobody else is touched

    async def test_idle_sockets_are_swept_within_the_sweep_interval(
        self, database_url: str, monkeypatch: pytest.MonkeyPatch
    ):
        monkeypatch.setattr(principals, "SWEEP_S", 0.2)
        async with running_server(database_url) as server:
            token = await server.token(Role.INSTRUCTOR)
            ws = await _raw(server)
            assert (await _ask(ws, 1, "auth", token=token))["success"] is True
            async with server.app.state.sessionmaker() as db, db.begin():
                await staff.remove_staff(db, email=STAFF[Role.INSTRUCTOR][0])
            code, reason = await _closed(ws)  # without sending anything
            assert code == 4003 and reason == principals.WITHDRAWN

    async def test_a_revoked_devices_sockets_close(
        self, database_url: str, monkeypatch: pytest.MonkeyPatch
    ):
        monkeypatch.setattr(principals, "SWEEP_S", 0.2)
        async with running_server(database_url) as server:
            async with server.app.state.sessionmaker() as db, db.begin():
                _, token = await sensors.add_device(db, name="kiosk 1", role="kiosk")
            ws = await _raw(server)
            assert (await _ask(ws, 1, "auth", device_token=token))["result"] == {"role": "kiosk"}
            async with server.app.state.sessionmaker() as db, db.begin():
                assert await sensors.revoke_device(db, name="kiosk 1") is not None
            code, reason = await _closed(ws)
            assert code == 4003 and reason == principals.REVOKED
            again = await _raw(server)
            assert (await _ask(again, 1, "auth", device_token=token))["type"] == "error"
            await again.close()


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
class TestBeforeAuth:
    async def test_a_socket_that_sends_no_auth_is_closed_after_the_deadline(
        self, database_url: str, monkeypatch: pytest.MonkeyPatch
    ):
        monkeypatch.setattr(connection_module, "AUTH_DEADLINE_S", 0.5)
        async with running_server(database_url) as server:
            idle = await _raw(server)
            pinging = await _raw(server)  # anonymous commands do not extend the deadline
            assert (await _ask(pinging, 1, "ping"))["result"] == {"pong": True}
            signed_in = await _raw(server)
            assert (await _ask(signed_in, 1, "auth", kiosk=True))["success"] is True
            for ws in (idle, pinging):
                code, reason = await _closed(ws)
                assert code == 4001 and reason == "no auth within 0.5 s"
            await asyncio.sleep(0.5)
            assert (await _ask(signed_in, 2, "ping"))["result"] == {"pong": True}
            await signed_in.close()

    @pytest.mark.parametrize("raw_id", ["4" * 4400, "-1", str(MAX_ID), "1.5", "true", '"7"', "1e3"])
    async def test_ids_outside_0_to_2_53_are_refused_with_a_clear_error(
        self, database_url: str, raw_id: str, caplog: pytest.LogCaptureFixture
    ):
        async with running_server(database_url) as server:
            ws = await _raw(server)
            with caplog.at_level(logging.ERROR):
                await ws.send('{"id": ' + raw_id + ', "type": "ping"}')
                answer = json.loads(await asyncio.wait_for(ws.recv(), 5))
            assert answer["id"] is None and answer["type"] == "error"
            assert answer["error"]["code"] in ("invalid_format", "invalid_json")
            assert len(answer["error"]["message"]) <= 300
            assert not [r for r in caplog.records if r.exc_info]  # no traceback logged
            assert (await _ask(ws, MAX_ID - 1, "ping"))["id"] == MAX_ID - 1  # the largest
            await ws.close()

    async def test_tracebacks_are_limited_per_connection(
        self, database_url: str, caplog: pytest.LogCaptureFixture
    ):
        async with running_server(database_url) as server:

            async def broken(context, command):  # a bug in a handler, reached 50 times
                raise RuntimeError("a bug")

            ping = commands._commands["ping"]
            commands._commands["ping"] = type(ping)(broken, ping.schema, ping.roles)
            try:
                ws = await _raw(server)
                with caplog.at_level(logging.ERROR, logger="insitu.realtime"):
                    for i in range(50):
                        answer = await _ask(ws, i, "ping")
                        assert answer["error"]["code"] == "internal_error"
                await ws.close()
            finally:
                commands._commands["ping"] = ping
            logged = [r for r in caplog.records if r.name == "insitu.realtime"]
            assert len(logged) == connection_module.LogBudget.burst


@pytest.mark.parametrize("backend", ["sqlite", "postgres"], indirect=True)
async def test_due_rechecks_share_one_round_of_reads(database_url: str) -> None:
    """Issue 24: every socket due a re-check in one turn of the loop is answered by the same
    two reads (staff accounts, devices), each socket by its own principal."""
    from sqlalchemy import event as sql_event
    from sqlalchemy import select

    from app.auth.models import StaffAccount
    from app.auth.principals import REVOKED, WITHDRAWN, Rounds
    from app.db import create_engine, create_sessionmaker, transaction
    from app.realtime.connection import REVOKED_CLOSE, Close, Connection
    from app.sensors import service as sensors

    database = create_engine(database_url)
    sessionmaker = create_sessionmaker(database)
    async with transaction(sessionmaker) as db:
        accounts = list((await db.scalars(select(StaffAccount))).all())
        made = [await sensors.add_device(db, name=f"round-{n}") for n in range(3)]

    def socket(**principal: object) -> Connection:
        connection = Connection(None)  # type: ignore[arg-type]
        for name, value in principal.items():
            setattr(connection, name, value)
        return connection

    holding = [socket(staff_id=a.id, role=a.role, token_key=a.token_key) for a in accounts]
    holding += [socket(device_id=d.id, role="sensor", token_key=d.token_hash) for d, _ in made]
    first = accounts[0]
    stale = socket(staff_id=first.id, role=first.role, token_key="an older key")
    revoked = socket(device_id=made[0][0].id, role="sensor", token_key="another token")
    reads: list[str] = []

    def seen(conn, cursor, statement, parameters, context, executemany) -> None:  # type: ignore[no-untyped-def]
        if statement.lstrip().upper().startswith("SELECT"):
            reads.append(statement)

    sql_event.listen(database.sync_engine, "before_cursor_execute", seen)
    rounds = Rounds()
    asked = time.monotonic()
    answered = await asyncio.gather(
        *(rounds.verdict(sessionmaker, c) for c in [*holding, stale, revoked])
    )
    answers = [ended for ended, _ in answered]
    assert len(holding) >= 5 and answers[: len(holding)] == [None] * len(holding)
    assert answers[-2:] == [Close(REVOKED_CLOSE, WITHDRAWN), Close(REVOKED_CLOSE, REVOKED)]
    assert len(reads) == 2
    # each answer read after it was asked, all by the same round
    assert len({read_at for _, read_at in answered}) == 1 and answered[0][1] >= asked

    # Issue 35: within CHECK_S of that round, a socket it read is answered from it, with no
    # read; one it did not read (a device signed in since) starts a round of its own.
    again = await rounds.verdict(sessionmaker, holding[0])
    assert again == (None, answered[0][1]) and len(reads) == 2
    newer = await sensors_added(sessionmaker)
    fresh = socket(device_id=newer.id, role="sensor", token_key=newer.token_hash)
    before = len(reads)
    ended, read_at = await rounds.verdict(sessionmaker, fresh, among=holding)
    assert ended is None and read_at > answered[0][1] and len(reads) == before + 2
    # that round read the others too: the first socket is answered from it now
    assert await rounds.verdict(sessionmaker, holding[0]) == (None, read_at)
    assert len(reads) == before + 2
    sql_event.remove(database.sync_engine, "before_cursor_execute", seen)
    await database.dispose()


async def sensors_added(sessionmaker: Any) -> Any:
    from app.db import transaction

    async with transaction(sessionmaker) as db:
        device, _ = await sensors.add_device(db, name="round-late")
    return device


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_a_round_older_than_check_s_is_read_again(
    database_url: str,
) -> None:
    """Issue 35: a round answers for at most CHECK_S; the next ask after that reads again and
    sees what changed (a revoked device), so a change holds within CHECK_S as before."""
    from app.auth import principals
    from app.db import create_engine, create_sessionmaker, transaction
    from app.realtime.connection import REVOKED_CLOSE, Close, Connection
    from app.sensors import service as sensors

    database = create_engine(database_url)
    sessionmaker = create_sessionmaker(database)
    async with transaction(sessionmaker) as db:
        device, _ = await sensors.add_device(db, name="round-old")
    connection = Connection(None)  # type: ignore[arg-type]
    connection.device_id, connection.role, connection.token_key = (
        device.id,
        "sensor",
        device.token_hash,
    )
    clock = [1000.0]
    rounds = principals.Rounds(clock=lambda: clock[0])
    assert await rounds.verdict(sessionmaker, connection) == (None, 1000.0)
    async with transaction(sessionmaker) as db:
        await sensors.revoke_device(db, name="round-old")
    clock[0] = 1000.0 + principals.CHECK_S  # exactly CHECK_S: still answered from the round
    assert await rounds.verdict(sessionmaker, connection) == (None, 1000.0)
    clock[0] += 0.01
    assert await rounds.verdict(sessionmaker, connection) == (
        Close(REVOKED_CLOSE, principals.REVOKED),
        clock[0],
    )
    await database.dispose()
