"""Issue 18: /readyz checks the migrations, Redis and the loops; /metrics is Prometheus text,
for the token holder only."""

from __future__ import annotations

import httpx
import pytest
from sqlalchemy import text

from app.auth.models import Role
from tests.sessions.live import running_server
from tests.sessions.test_session_protocol import make_participant


async def test_readyz_says_which_check_fails(database_url: str):
    async with (
        running_server(database_url) as server,
        httpx.AsyncClient(base_url=server.url) as http,
    ):
        ready = await http.get("/readyz")
        assert ready.status_code == 200, ready.text
        assert ready.json()["failed"] == []
        async with server.app.state.sessionmaker() as db, db.begin():
            at = await db.scalar(text("SELECT version_num FROM alembic_version"))
            await db.execute(text("UPDATE alembic_version SET version_num = 'older'"))
        behind = await http.get("/readyz")
        assert behind.status_code == 503
        assert behind.json()["failed"] == ["migrations"]
        async with server.app.state.sessionmaker() as db, db.begin():
            await db.execute(text("UPDATE alembic_version SET version_num = :v"), {"v": at})
        assert (await http.get("/healthz")).status_code == 200  # alive all along


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_metrics_are_served_to_the_token_only(database_url: str):
    async with running_server(database_url, metrics_token="m" * 32, freeze_startup=True) as server:
        token = await server.token(Role.INSTRUCTOR)
        pid = await make_participant(server, token)
        async with server.client(token=token) as tablet:
            sid = (await tablet.call("session.start", participant_id=pid))["session_id"]
            await tablet.call("session.subscribe", session_id=sid)
            await server.advance(2)
            async with httpx.AsyncClient(base_url=server.url) as http:
                assert (await http.get("/metrics")).status_code == 404
                wrong = await http.get("/metrics", headers={"Authorization": "Bearer nope"})
                assert wrong.status_code == 404
                shown = await http.get("/metrics", headers={"Authorization": "Bearer " + "m" * 32})
        assert shown.status_code == 200
        figures = dict(
            line.split(" ") for line in shown.text.splitlines() if not line.startswith("#")
        )
        assert figures["insitu_live_sessions"] == "1"
        assert figures["insitu_websocket_clients"] == "1"
        assert float(figures["insitu_events_written_total"]) > 0
        assert float(figures["insitu_tick_lag_seconds"]) <= 0.5
        # the collector's pauses, by generation, each family under one HELP and one TYPE
        assert float(figures['insitu_gc_collections_total{generation="0"}']) > 0
        assert set(figures) >= {
            f'insitu_gc_{name}{{generation="{g}"}}'
            for name in ("collections_total", "pause_seconds_total", "pause_seconds_max")
            for g in range(3)
        }
        helps = [
            line.split(" ")[2] for line in shown.text.splitlines() if line.startswith("# HELP")
        ]
        assert len(helps) == len(set(helps))
        assert all("{" not in name for name in helps)


@pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
async def test_without_a_token_there_are_no_metrics(database_url: str):
    async with (
        running_server(database_url) as server,
        httpx.AsyncClient(base_url=server.url) as http,
    ):
        assert (
            await http.get("/metrics", headers={"Authorization": "Bearer x"})
        ).status_code == 404
