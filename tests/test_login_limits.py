"""Issue 17, items 4 and 12: sign-in and pairing limits that cannot be side-stepped or turned on
everyone.

One normalised email keys the limiter and the account lookup alike; forwarded headers are
believed only from configured proxies; wrong pairing codes count per address and per code.
"""

from __future__ import annotations

import argparse
import asyncio
import socket
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

import httpx
import pytest
import uvicorn

from app import cli
from app.auth import pairing
from app.auth.models import Role
from app.auth.service import normalise_email
from app.main import create_app
from app.settings import get_settings
from tests.conftest import STAFF, TEST_SECRET, make_settings
from tests.sessions.live import running_server


async def login(url: str, email: str, password: str, **headers: str) -> httpx.Response:
    async with httpx.AsyncClient(base_url=url) as http:
        return await http.post(
            "/api/auth/login", data={"username": email, "password": password}, headers=headers
        )


class TestOneEmailForm:
    def test_case_spaces_and_compatibility_forms_are_one_email(self):
        email = STAFF[Role.INSTRUCTOR][0]
        for variant in (
            email.upper(),
            f"  {email}\t",
            f"{email} ",
            f"{email}\u00a0",  # a no-break space
            "\uff49nstructor@test.lab",  # a full-width i
        ):
            assert normalise_email(variant) == email

    async def test_added_spaces_or_capitals_share_the_emails_failures(self, database_url: str):
        email, password = STAFF[Role.INSTRUCTOR]
        async with running_server(database_url) as server:
            variants = [
                email,
                f"{email} ",
                f"{email}  ",
                email.upper(),
                " \uff49nstructor@test.lab",
            ]
            for variant in variants:
                assert (await login(server.url, variant, "guess")).status_code == 401
            for variant in (f"{email}   ", email.title()):  # a fresh variant is still locked
                assert (await login(server.url, variant, password)).status_code == 429
            assert (await login(server.url, f" {email} ", password)).status_code == 429
            await server.advance(61.0)
            assert (await login(server.url, f" {email.upper()} ", password)).status_code == 200


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@asynccontextmanager
async def serving(database_url: str, **options: Any) -> AsyncIterator[str]:
    """The app under uvicorn with these options (those `insitu serve` would pass)."""
    app = create_app(make_settings(database_url))
    port = _free_port()
    server = uvicorn.Server(
        uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning", **options)
    )
    task = asyncio.create_task(server.serve())
    async with asyncio.timeout(10):
        while not server.started:
            if task.done():
                task.result()  # raises what stopped it
            await asyncio.sleep(0.01)
    try:
        yield f"http://127.0.0.1:{port}"
    finally:
        server.should_exit = True
        await task


async def _rotating_addresses(url: str, attempts: int) -> list[int]:
    """Wrong passwords for as many emails, each claiming another forwarded address."""
    return [
        (
            await login(url, f"nobody{i}@test.lab", "guess", **{"X-Forwarded-For": f"10.9.0.{i}"})
        ).status_code
        for i in range(attempts)
    ]


class TestForwardedAddresses:
    def test_serve_believes_nobodys_forwarded_headers_by_default(
        self, monkeypatch: pytest.MonkeyPatch, tmp_path
    ):
        passed: dict[str, Any] = {}
        monkeypatch.setattr(uvicorn, "run", lambda app, **options: passed.update(options))
        monkeypatch.setenv("APP_DATABASE_URL", f"sqlite+aiosqlite:///{tmp_path / 'serve.db'}")
        monkeypatch.setenv("APP_AUTH__SECRET_KEY", TEST_SECRET)
        get_settings.cache_clear()
        try:
            assert cli.serve(argparse.Namespace(host=None, port=None)) == 0
            assert passed["proxy_headers"] is False
            monkeypatch.setenv("APP_FORWARDED_ALLOW_IPS", "10.0.0.5")
            get_settings.cache_clear()
            cli.serve(argparse.Namespace(host=None, port=None))
            assert passed["proxy_headers"] is True
            assert passed["forwarded_allow_ips"] == "10.0.0.5"
        finally:
            get_settings.cache_clear()

    @pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
    async def test_a_local_client_cannot_rotate_its_address_past_the_per_address_limit(
        self, database_url: str
    ):
        settings = make_settings(database_url)
        assert settings.forwarded_allow_ips == ""
        async with serving(database_url, **cli.proxy(settings)) as url:
            codes = await _rotating_addresses(url, 21)
        # 20 failures per address (4 x the 5 per email) in the window, then 429 for the 21st
        assert codes[:20] == [401] * 20 and codes[20] == 429

    @pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
    async def test_a_configured_proxys_forwarded_address_is_believed(self, database_url: str):
        settings = make_settings(database_url, forwarded_allow_ips="127.0.0.1")
        async with serving(database_url, **cli.proxy(settings)) as url:
            codes = await _rotating_addresses(url, 21)
        assert codes == [401] * 21  # each forwarded address is counted on its own


def _pair(http: httpx.AsyncClient, code: str) -> Any:
    return http.post("/api/devices/pair", json={"code": code})


@asynccontextmanager
async def from_address(server, address: str) -> AsyncIterator[httpx.AsyncClient]:
    """An HTTP client of the running app that appears to come from `address`."""
    transport = httpx.ASGITransport(app=server.app, client=(address, 40000))
    async with httpx.AsyncClient(transport=transport, base_url="http://insitu.test") as http:
        yield http


class TestPairingLimits:
    async def test_wrong_codes_from_one_address_do_not_lock_pairing_for_others(
        self, database_url: str
    ):
        async with running_server(database_url) as server:
            token = await server.token(Role.INSTRUCTOR)
            async with httpx.AsyncClient(base_url=server.url) as http:
                issued = await http.post(
                    "/api/devices/pairing",
                    json={"name": "kiosk 2"},
                    headers={"Authorization": f"Bearer {token}"},
                )
            code = issued.json()["code"]
            wrong = "000000" if code != "000000" else "111111"
            async with from_address(server, "10.0.0.66") as attacker:
                for _ in range(pairing.WRONG_PER_ADDRESS):
                    assert (await _pair(attacker, wrong)).status_code == 404
                assert (await _pair(attacker, code)).status_code == 429  # this address waits
            async with from_address(server, "10.0.0.7") as kiosk:
                paired = await _pair(kiosk, code)  # anyone else pairs on
            assert paired.status_code == 200 and paired.json()["role"] == "kiosk"
            await server.advance(61.0)
            async with from_address(server, "10.0.0.66") as attacker:
                assert (await _pair(attacker, wrong)).status_code == 404  # its minute is over

    async def test_a_code_is_void_after_its_share_of_wrong_guesses_from_many_addresses(
        self, database_url: str
    ):
        async with running_server(database_url) as server:
            token = await server.token(Role.INSTRUCTOR)
            async with httpx.AsyncClient(base_url=server.url) as http:
                issued = await http.post(
                    "/api/devices/pairing",
                    json={"name": "kiosk 3"},
                    headers={"Authorization": f"Bearer {token}"},
                )
            code = issued.json()["code"]
            guesses = [
                f"{n:06d}" for n in range(pairing.GUESSES_PER_CODE + 1) if f"{n:06d}" != code
            ]
            for i, guess in enumerate(guesses[: pairing.GUESSES_PER_CODE]):
                # a spread-out attacker: one wrong code per address, never locked out
                async with from_address(server, f"10.1.{i // 250}.{i % 250}") as http:
                    assert (await _pair(http, guess)).status_code == 404
            async with from_address(server, "10.0.0.7") as kiosk:
                assert (await _pair(kiosk, code)).status_code == 404  # void: ask for a new one
