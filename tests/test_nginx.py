"""Issue 18: Debian's nginx with deploy/nginx.conf in front of two `insitu serve` processes on
PostgreSQL and Redis. A browser's tablet and kiosk teach a session through it; sign-in limits
count the real client address, whatever X-Forwarded-For a client makes up; and the name the
proxy passes to is resolved through its `resolver`, round-robin over every address (--scale)."""

from __future__ import annotations

import asyncio
import shutil
import socket
import struct
import subprocess
import tempfile
import time
import uuid
from collections.abc import AsyncIterator, Iterator
from contextlib import asynccontextmanager, contextmanager
from pathlib import Path

import httpx
import pytest
from playwright.async_api import async_playwright, expect

from app.auth.models import Role
from app.bench import process
from tests.browser.chromium import ARGS, CHROMIUM
from tests.conftest import STAFF, TEST_SECRET
from tests.test_participants import participant
from tests.test_redis_hub import REDIS, redis_or_skip

NGINX = shutil.which("nginx") or "/usr/sbin/nginx"
CONF = Path(__file__).resolve().parent.parent / "deploy" / "nginx.conf"
# Two replicas of "app" on the same port, as compose's replicas are: 127.0.0.0/8 is all loopback.
REPLICAS = ("127.0.0.2", "127.0.0.3")
pytestmark = pytest.mark.browser


class Names(asyncio.DatagramProtocol):
    """A DNS server that knows one name: every A question is answered with the replicas."""

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        self.transport = transport
        self.asked = 0

    def datagram_received(self, data: bytes, addr: tuple[str, int]) -> None:
        self.asked += 1
        end = data.index(b"\0", 12) + 5  # the question: name, type, class
        qtype = struct.unpack("!H", data[end - 4 : end - 2])[0]
        answers = REPLICAS if qtype == 1 else ()
        header = data[:2] + struct.pack("!HHHHH", 0x8180, 1, len(answers), 0, 0)
        records = b"".join(
            struct.pack("!HHHIH", 0xC00C, 1, 1, 5, 4) + socket.inet_aton(a) for a in answers
        )
        self.transport.sendto(header + data[12:end] + records, addr)  # type: ignore[attr-defined]


def render(*, resolver: str, port: int, upstream: str) -> str:
    """deploy/nginx.conf with the values the nginx image would fill in from its environment."""
    text = CONF.read_text()
    for name, value in (
        ("NGINX_RESOLVER", resolver),
        ("NGINX_PORT", str(port)),
        ("INSITU_UPSTREAM", upstream),
    ):
        assert "${" + name + "}" in text
        text = text.replace("${" + name + "}", value)
    assert "${" not in text
    return text


@contextmanager
def nginx(site: str) -> Iterator[Path]:
    """nginx in the foreground with `site` as its only server, its files in a temporary folder."""
    folder = Path(tempfile.mkdtemp(prefix="insitu-nginx-"))
    folder.chmod(0o777)  # run as root, the workers are `nobody`
    (folder / "site.conf").write_text(site)
    (folder / "nginx.conf").write_text(
        f"daemon off;\npid {folder}/nginx.pid;\nerror_log {folder}/error.log info;\n"
        # Each websocket holds two connections (client, upstream): 512, the default, is 128
        # sessions' tablet and kiosk; `insitu bench --servers` runs 200 through this.
        "worker_processes 1;\nevents { worker_connections 4096; }\nhttp {\n  access_log off;\n"
        + "".join(
            f"  {kind}_temp_path {folder}/{kind};\n"
            for kind in ("client_body", "proxy", "fastcgi", "uwsgi", "scgi")
        )
        + f"  include {folder}/site.conf;\n}}\n"
    )
    started = subprocess.Popen(
        [NGINX, "-p", str(folder), "-c", str(folder / "nginx.conf")],
        stderr=subprocess.DEVNULL,  # it writes to error.log
    )
    try:
        yield folder
    finally:
        started.terminate()
        started.wait(timeout=10)
        shutil.rmtree(folder, ignore_errors=True)


def wait_for(url: str, limit_s: float = 15) -> None:
    deadline = time.monotonic() + limit_s
    while True:
        try:
            if httpx.get(url, timeout=1).status_code == 200:
                return
        except httpx.HTTPError:
            pass
        assert time.monotonic() < deadline, f"{url} did not answer"
        time.sleep(0.1)


@asynccontextmanager
async def stack(database_url: str) -> AsyncIterator[str]:
    """Two app processes, the DNS server naming them "app", and nginx: the proxy's URL."""
    env = {
        "APP_DATABASE_URL": database_url,
        "APP_ENVIRONMENT": "development",
        "APP_AUTH__SECRET_KEY": TEST_SECRET,
        "APP_REDIS_URL": REDIS,
        "APP_REDIS_PREFIX": f"insitu-nginx-{uuid.uuid4().hex[:8]}",
        "APP_FORWARDED_ALLOW_IPS": "127.0.0.1",  # the proxy's address, and only it
    }
    port = process.free_port()
    servers = await asyncio.gather(
        *(asyncio.to_thread(process.serve, env, host=h, port=port) for h in REPLICAS),
        return_exceptions=True,
    )
    up = [s for s in servers if not isinstance(s, BaseException)]
    transport, _ = await asyncio.get_running_loop().create_datagram_endpoint(
        Names, local_addr=("127.0.0.1", 0)
    )
    dns_port = transport.get_extra_info("sockname")[1]
    try:
        assert len(up) == 2, servers
        proxy_port = process.free_port()
        site = render(resolver=f"127.0.0.1:{dns_port}", port=proxy_port, upstream=f"app:{port}")
        with nginx(site):
            url = f"http://localhost:{proxy_port}"
            await asyncio.to_thread(wait_for, f"{url}/healthz")
            yield url
    finally:
        transport.close()
        for server, _ in up:
            process.stop(server)


async def failed_sign_ins_until_refused(url: str, *, source: str, limit: int) -> int | None:
    """Wrong passwords, each for another email and with a made-up X-Forwarded-For, from the
    loopback address `source`: how many went through before the first 429 (None: never)."""
    transport = httpx.AsyncHTTPTransport(local_address=source)
    async with httpx.AsyncClient(base_url=url, transport=transport) as http:
        for n in range(limit):
            answer = await http.post(
                "/api/auth/login",
                data={"username": f"nobody{n}@insitu.local", "password": "wrong"},
                headers={"X-Forwarded-For": f"203.0.113.{n % 250}"},
            )
            if answer.status_code == 429:
                return n
            assert answer.status_code == 401, answer.text
    return None


@pytest.mark.parametrize("backend", ["postgres"], indirect=True)
async def test_a_session_taught_through_nginx_in_front_of_two_processes(database_url: str):
    await redis_or_skip()
    async with stack(database_url) as url:
        email, password = STAFF[Role.INSTRUCTOR]
        async with httpx.AsyncClient(base_url=url) as http:
            token = (
                await http.post("/api/auth/login", data={"username": email, "password": password})
            ).json()["access_token"]
            made = await http.post(
                "/api/participants",
                json=participant(code="NGX1", display_name="Sasha"),
                headers={"Authorization": f"Bearer {token}"},
            )
            assert made.status_code == 201, made.text

        async with async_playwright() as playwright:
            browser = await playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            tablet = await browser.new_page(viewport={"width": 1280, "height": 800})
            kiosk = await browser.new_page(viewport={"width": 1024, "height": 600})
            await tablet.goto(f"{url}/teach")
            await tablet.fill("#email", email)
            await tablet.fill("#password", password)
            await tablet.click("#login button")
            await kiosk.goto(f"{url}/kiosk")
            await kiosk.click("#people button >> text=S.")  # a picture and an initial
            await kiosk.click("#go")
            await expect(kiosk.locator("#subtitle")).to_contain_text("Week 1, run 1")
            # The warm-up walk comes to the tablet for its style; the tablet accepts it and the
            # kiosk, on its own socket through the proxy, shows what the robot says.
            await expect(tablet.locator("#card-what")).to_have_text(
                "walk · neutral", timeout=10_000
            )
            said = (await tablet.locator("#card-say").text_content() or "").strip("“”")
            await tablet.click("#accept")
            await expect(kiosk.locator("#subtitle")).to_have_text(said)
            await expect(tablet.locator("#history div").first).to_have_text(
                "accepted · walk (neutral)"
            )
            await browser.close()

        # Sign-in limits count nginx's $remote_addr, not the client's own X-Forwarded-For, and
        # both processes count together in Redis: the 21st failure from one address is refused
        # (per process it would take up to 2 x 20; believing the made-up addresses, never).
        refused_after = await failed_sign_ins_until_refused(url, source="127.0.0.5", limit=41)
        assert refused_after == 20
        # ... and only that address: another client may still try.
        assert await failed_sign_ins_until_refused(url, source="127.0.0.6", limit=1) is None
