"""Allowed hosts and the websocket's Origin check: DNS rebinding refused (issue 17, item 11).

A page on rebind.evil whose name re-resolves to 127.0.0.1 reaches the server with
`Host: rebind.evil` and `Origin: http://rebind.evil`; the old check compared the two, which the
attacker sets alike, and got 101. Now the Host must be one the server answers to, and the
Origin must be one of those hosts (or listed), at the port the socket was asked at.
"""

from __future__ import annotations

import asyncio
import json

import httpx
import pytest
import websockets
from websockets.sync.client import connect

from app.settings import AuthSettings, Settings, WebSettings
from app.web.security import bound_names, host_allowed, origin_allowed
from tests.conftest import TEST_SECRET
from tests.sessions.live import running_server
from tests.test_cli import serving

DEFAULTS = WebSettings().allowed_hosts


def settings(*, hosts: list[str] = DEFAULTS, origins: list[str] | None = None) -> Settings:
    return Settings.model_validate(
        {
            "environment": "test",
            "auth": AuthSettings(secret_key=TEST_SECRET, allowed_origins=origins or []),
            "web": WebSettings(allowed_hosts=hosts),
        }
    )


class TestOriginAllowed:
    @pytest.mark.parametrize(
        ("origin", "host", "allowed"),
        [
            ("http://127.0.0.1:8000", "127.0.0.1:8000", True),  # the server's own page
            ("http://localhost:8000", "localhost:8000", True),
            ("http://[::1]:8000", "[::1]:8000", True),
            ("http://LOCALHOST:8000", "localhost:8000", True),  # names are case-blind
            ("http://localhost", "localhost:80", True),  # the default port, said or not
            ("https://localhost", "localhost:443", True),
            ("http://localhost:8080", "localhost", True),  # nginx's `Host $host`: no port
            ("http://rebind.evil", "rebind.evil", False),  # the rebinding attack
            ("http://rebind.evil:8000", "127.0.0.1:8000", False),
            ("http://localhost:3000", "localhost:8000", False),  # another program on localhost
            ("http://127.0.0.1:8000", "localhost:8000", False),  # another origin
            ("http://localhost:8000", None, False),
            ("null", "localhost:8000", False),  # a sandboxed frame or a file
            ("file://", "localhost:8000", False),
            ("http://localhost:99999", "localhost:8000", False),
            ("ws://localhost:8000", "localhost:8000", False),  # pages are http(s)
        ],
    )
    def test_only_the_server_s_own_hosts_at_the_asked_port(
        self, origin: str, host: str | None, allowed: bool
    ) -> None:
        assert origin_allowed(origin, host=host, settings=settings()) is allowed

    def test_a_listed_origin_may_open_it_from_elsewhere(self) -> None:
        listed = settings(origins=["https://tablet.gym.example"])
        assert origin_allowed("https://tablet.gym.example", host="localhost:8000", settings=listed)
        assert not origin_allowed("https://other.gym.example", host="x", settings=listed)

    def test_an_added_host_and_wildcards(self) -> None:
        gym = settings(hosts=[*DEFAULTS, "gym.example", "*.lan.example"])
        assert origin_allowed("https://gym.example", host="gym.example", settings=gym)
        assert origin_allowed(
            "http://t2.lan.example:8000", host="t2.lan.example:8000", settings=gym
        )
        assert not origin_allowed("http://lan.example.evil", host="lan.example.evil", settings=gym)
        assert host_allowed("anything", ["*"])


class TestBoundNames:
    def test_the_address_insitu_serve_binds_is_allowed(self) -> None:
        assert bound_names("192.168.1.20", DEFAULTS) == ["192.168.1.20"]
        assert bound_names("127.0.0.1", DEFAULTS) == []  # already there
        assert bound_names("::1", DEFAULTS) == []  # as "[::1]", the way Host writes it
        assert bound_names("fd00::7", DEFAULTS) == ["[fd00::7]"]

    def test_every_interface_adds_this_machine_s_name(self) -> None:
        import socket

        assert socket.gethostname() in bound_names("0.0.0.0", DEFAULTS)


async def upgrade(port: int, *, host: str, origin: str | None) -> int:
    """The status of a websocket handshake sent with exactly this Host and Origin (a client
    library would set Host from the URL: a rebinding browser does not)."""
    reader, writer = await asyncio.open_connection("127.0.0.1", port)
    lines = [
        "GET /ws HTTP/1.1",
        f"Host: {host}",
        "Upgrade: websocket",
        "Connection: Upgrade",
        "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==",
        "Sec-WebSocket-Version: 13",
        *([f"Origin: {origin}"] if origin else []),
    ]
    writer.write(("\r\n".join(lines) + "\r\n\r\n").encode())
    await writer.drain()
    status = await asyncio.wait_for(reader.readline(), 5)
    writer.close()
    return int(status.split()[1])


class TestAllowedHosts:
    @pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
    async def test_a_foreign_host_gets_400_on_http(self, client: httpx.AsyncClient) -> None:
        refused = await client.get("/healthz", headers={"Host": "rebind.evil"})
        assert refused.status_code == 400
        assert refused.headers["x-frame-options"] == "DENY"  # refusals carry the headers too
        assert (await client.get("/healthz", headers={"Host": "localhost:8000"})).status_code == 200

    @pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
    async def test_rebinding_is_refused_on_the_websocket(self, database_url: str) -> None:
        async with running_server(database_url) as server:
            port = int(server.url.rsplit(":", 1)[1])
            # the attack: the browser's Host and Origin both name the attacker's domain
            assert await upgrade(port, host="rebind.evil", origin="http://rebind.evil") == 400
            assert await upgrade(port, host=f"127.0.0.1:{port}", origin="http://rebind.evil") == 403
            own = f"127.0.0.1:{port}"
            assert await upgrade(port, host=own, origin=f"http://{own}") == 101  # its own page
            assert await upgrade(port, host=own, origin=None) == 101  # a device: no Origin
            # through nginx (`Host $host`, no port) from a page on the proxy's port
            assert await upgrade(port, host="localhost", origin="http://localhost:8080") == 101
            assert await upgrade(port, host="localhost:9", origin="http://localhost:8080") == 403

    @pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
    async def test_an_allowed_extra_origin_opens_the_websocket(self, database_url: str) -> None:
        auth = AuthSettings(secret_key=TEST_SECRET, allowed_origins=["https://tablet.gym.example"])
        async with running_server(database_url, auth=auth) as server:
            ws_url = server.url.replace("http", "ws") + "/ws"
            async with websockets.connect(ws_url, origin="https://tablet.gym.example") as ws:
                await ws.send('{"id": 1, "type": "ping"}')
                assert "pong" in await ws.recv()
            with pytest.raises(websockets.InvalidStatus):
                async with websockets.connect(ws_url, origin="https://other.gym.example"):
                    pass


class TestServe:
    @pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
    def test_insitu_serve_refuses_foreign_hosts_and_oversize_frames(
        self, empty_database_url: str
    ) -> None:
        with serving(empty_database_url) as (base, output):
            assert httpx.get(f"{base}/healthz", headers={"Host": "rebind.evil"}).status_code == 400
            ws_url = base.replace("http", "ws") + "/ws"
            with connect(ws_url, max_size=2**22) as ws:
                ws.send(json.dumps({"id": 1, "type": "ping", "pad": "x" * 60_000}))
                answer = json.loads(ws.recv(timeout=5))  # under 64 KiB: the protocol answers
                assert answer["id"] == 1 and answer.get("error", {}).get("code") != "too_large"
                ws.send(json.dumps({"id": 2, "type": "ping", "pad": "x" * 70_000}))
                with pytest.raises(websockets.ConnectionClosedError) as closed:
                    ws.recv(timeout=5)
            assert closed.value.rcvd is not None and closed.value.rcvd.code == 1009  # too big
        assert any("answers to localhost, 127.0.0.1, [::1]" in line for line in output)
