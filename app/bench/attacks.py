"""The attacks of issue 31's table, each a function of the server's address, run by
`insitu bench --abuse` (app/bench/abuse.py) in a process of its own against a live session."""

from __future__ import annotations

import asyncio
import json
import socket
import time
from collections import Counter
from collections.abc import Awaitable, Callable
from dataclasses import dataclass
from typing import Any

import httpx
import websockets


@dataclass(frozen=True)
class Scale:
    """How hard each row hits: the issue's figures (`FULL`), or small enough for `make test`
    and still far past what the old code bore (`TEST`)."""

    body_mib: int  # row 1: each anonymous body
    bodies: int
    wrong_passwords: int  # row 2: at once, for one email
    unknown_emails: int  # row 2: a burst of sign-ins
    participants: int  # row 3: groups (each with a label of its own) in the uploaded file
    slow_readers: int  # row 4: exports that stop reading after the headers
    stall_s: float  # row 4: how long they hold on
    export_events: int  # row 4: the size of the log they export (past the kernel's buffers)
    replays: int  # row 5: sockets replaying a session's log from seq 0
    replay_events: int
    downloads: int  # row 7: full exports at once by one researcher (four links clicked)
    download_events: int  # row 7: the log they download (330,000 states: about 230 MB)


FULL = Scale(16, 5, 100, 300, 6000, 16, 8.0, 30_000, 40, 4064, 4, 330_000)
TEST = Scale(16, 1, 100, 100, 2000, 16, 3.0, 12_000, 20, 4064, 4, 20_000)


Accounts = dict[str, tuple[str, str]]  # "instructor", "researcher": (email, password)


async def token_of(http: httpx.AsyncClient, account: tuple[str, str]) -> str:
    answer = await http.post(
        "/api/auth/login", data={"username": account[0], "password": account[1]}
    )
    answer.raise_for_status()
    return str(answer.json()["access_token"])


Outcome = tuple[Counter[str], float, str, float]  # answers, slowest, detail, probes


async def _attack_1(base: str, scale: Scale, accounts: Accounts, target: int) -> Outcome:
    body = b"[" + b'"",' * (scale.body_mib * 1024 * 1024 // 3 - 1) + b'""]'
    answers: Counter[str] = Counter()
    slowest = 0.0
    async with httpx.AsyncClient(base_url=f"http://{base}", timeout=120) as http:
        for _ in range(scale.bodies):
            began = time.monotonic()
            answer = await http.post(
                "/api/research/distributions",
                content=body,
                headers={"content-type": "application/json"},
            )
            slowest = max(slowest, time.monotonic() - began)
            answers[str(answer.status_code)] += 1
    return answers, slowest, f"{scale.bodies} x {len(body) / 2**20:.0f} MiB", 0.0


async def _attack_2(base: str, scale: Scale, accounts: Accounts, target: int) -> Outcome:
    email = accounts["researcher"][0]
    answers: Counter[str] = Counter()
    slowest = 0.0
    async with httpx.AsyncClient(
        base_url=f"http://{base}",
        timeout=120,
        limits=httpx.Limits(max_connections=None, max_keepalive_connections=None),
    ) as http:

        async def one(username: str, password: str, tag: str) -> None:
            nonlocal slowest
            began = time.monotonic()
            answer = await http.post(
                "/api/auth/login", data={"username": username, "password": password}
            )
            slowest = max(slowest, time.monotonic() - began)
            answers[f"{tag} {answer.status_code}"] += 1

        await asyncio.gather(
            *(one(email, f"wrong-{n}", "known") for n in range(scale.wrong_passwords))
        )
        await asyncio.gather(
            *(one(f"nobody{n}@x.org", "wrong-pass", "unknown") for n in range(scale.unknown_emails))
        )
    detail = f"{scale.wrong_passwords} wrong passwords at once, {scale.unknown_emails} unknown"
    return answers, slowest, detail, 0.0


def events_csv(participants: int) -> bytes:
    """An events export in which each participant has a C25K session and an action of their
    own: every group x every label, the square of the file, in Fig. 5's dense shape."""
    lines = ["session_id,participant_code,seq,type,payload"]
    for n in range(participants):
        started = json.dumps({"scenario": "c25k", "condition": "supervised"})
        action = json.dumps({"action_type": f"kind{n}", "style": "positive"})
        for seq, kind, payload in ((1, "session_started", started), (2, "action_executed", action)):
            quoted = '"' + payload.replace('"', '""') + '"'
            lines.append(f"{n + 1},P{n:05d},{seq},{kind},{quoted}")
    return ("\n".join(lines) + "\n").encode()


async def _attack_3(base: str, scale: Scale, accounts: Accounts, target: int) -> Outcome:
    body = events_csv(scale.participants)
    answers: Counter[str] = Counter()
    async with httpx.AsyncClient(base_url=f"http://{base}", timeout=300) as http:
        token = await token_of(http, accounts["researcher"])
        began = time.monotonic()
        answer = await http.post(
            "/api/research/distributions",
            params={"by": "participant"},
            content=body,
            headers={"content-type": "text/csv", "Authorization": f"Bearer {token}"},
        )
        slowest = time.monotonic() - began
        answers[str(answer.status_code)] += 1
    detail = f"{len(body) / 1024:.0f} KiB, answer {len(answer.content) / 2**20:.1f} MiB"
    return answers, slowest, detail, 0.0


_SOCKETS: list[asyncio.StreamWriter] = []  # row 4's readers, open until the row ends


def _small_window() -> dict[str, Any]:
    sock = socket.socket()
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # before connect: the window
    sock.setblocking(False)
    return {"sock": sock}


async def _attack_4(base: str, scale: Scale, accounts: Accounts, target: int) -> Outcome:
    host, port = base.rsplit(":", 1)
    answers: Counter[str] = Counter()
    probes = slowest = 0.0
    async with httpx.AsyncClient(base_url=f"http://{base}", timeout=60) as http:
        token = await token_of(http, accounts["researcher"])
        for _ in range(scale.slow_readers):
            sock = _small_window()["sock"]
            await asyncio.get_running_loop().sock_connect(sock, (host, int(port)))
            reader, writer = await asyncio.open_connection(sock=sock, limit=2**16)
            writer.write(
                f"GET /api/export/events HTTP/1.1\r\nHost: {host}\r\n"
                f"Authorization: Bearer {token}\r\n\r\n".encode()
            )
            await writer.drain()
            try:
                async with asyncio.timeout(30):
                    head = await reader.readuntil(b"\r\n\r\n")
                answers[head.split(b" ", 2)[1].decode()] += 1
            except TimeoutError:
                answers["no answer"] += 1
            writer.transport.pause_reading()  # type: ignore[attr-defined]  # and read no more
            _SOCKETS.append(writer)
        await asyncio.sleep(1.0)  # their buffers fill and their sends wait
        deadline = time.monotonic() + scale.stall_s
        while time.monotonic() < deadline:
            began = time.monotonic()
            try:
                healthz = await http.get("/healthz", timeout=scale.stall_s)
                signed = await http.post(
                    "/api/auth/login",
                    data={
                        "username": accounts["instructor"][0],
                        "password": accounts["instructor"][1],
                    },
                    timeout=scale.stall_s,
                )
                ok = healthz.status_code == 200 and signed.status_code == 200
                answers[
                    "probe ok" if ok else f"probe {healthz.status_code}/{signed.status_code}"
                ] += 1
            except httpx.TimeoutException:
                answers["probe timed out"] += 1
            probes = max(probes, time.monotonic() - began)
            await asyncio.sleep(0.5)
        # The readers' places come back by the send deadline (app/research/endpoints.py):
        # a researcher who reads gets the whole export.
        began = time.monotonic()
        status = "after: none in 30 s"
        while time.monotonic() < began + 30:
            after = await http.get(
                "/api/export/events", headers={"Authorization": f"Bearer {token}"}, timeout=60
            )
            if after.status_code == 200:
                status = "after 200"
                break
            await asyncio.sleep(0.5)
        answers[status] += 1
        slowest = time.monotonic() - began  # how long the readers' places took to come back
    for writer in _SOCKETS:
        writer.transport.abort()
    _SOCKETS.clear()
    return answers, slowest, f"{scale.slow_readers} readers for {scale.stall_s:g} s", probes


def closed_how(closed: websockets.ConnectionClosed) -> str:
    """Who closed a socket and why, as the row's answers count it: the server's close frame,
    this client's own (its keepalive), or neither (the connection reset under it)."""
    if closed.rcvd is not None:
        return f"closed {closed.rcvd.code}"
    if closed.sent is not None:
        return f"we closed {closed.sent.code} ({closed.sent.reason or 'no reason'})"
    cause = closed.__cause__
    return f"closed without a close frame ({type(cause).__name__ if cause else 'EOF'})"


async def _attack_5(base: str, scale: Scale, accounts: Accounts, target: int) -> Outcome:
    async with httpx.AsyncClient(base_url=f"http://{base}", timeout=60) as http:
        token = await token_of(http, accounts["instructor"])
    answers: Counter[str] = Counter()
    slowest = 0.0

    async def one() -> None:
        try:
            await replayed()
        except websockets.ConnectionClosed as closed:
            # 4029: past the account's sockets (`sockets_per_principal`: 32, and the tablet
            # holds one), refused at auth as it should be; any other close is counted as such
            # (the row's answers say how many replays did not finish), not the bench's end
            answers[closed_how(closed)] += 1

    async def replayed() -> None:
        nonlocal slowest
        async with websockets.connect(f"ws://{base}/ws", max_size=2**22) as ws:
            await ws.send(json.dumps({"id": 1, "type": "auth", "token": token}))
            json.loads(await ws.recv())
            began = time.monotonic()
            await ws.send(
                json.dumps(
                    {"id": 2, "type": "session.subscribe", "session_id": target, "after_seq": 0}
                )
            )
            events = 0
            while True:
                message = json.loads(await ws.recv())
                if message.get("type") == "event":
                    events += 1
                elif message.get("id") == 2:
                    if message["type"] != "result":
                        answers[message["error"]["code"]] += 1
                        return
                    if events >= message["result"]["replayed"]:
                        break
            while events < scale.replay_events:
                if json.loads(await ws.recv()).get("type") == "event":
                    events += 1
            slowest = max(slowest, time.monotonic() - began)
            answers["all events" if events == scale.replay_events else "short"] += 1

    await asyncio.gather(*(one() for _ in range(scale.replays)))
    return answers, slowest, f"{scale.replays} x {scale.replay_events} events", 0.0


async def _attack_7(base: str, scale: Scale, accounts: Accounts, target: int) -> Outcome:
    answers: Counter[str] = Counter()
    slowest = 0.0
    sizes: list[int] = []
    async with httpx.AsyncClient(base_url=f"http://{base}", timeout=120) as http:
        token = await token_of(http, accounts["researcher"])

        async def download() -> None:
            nonlocal slowest
            began = time.monotonic()
            got = 0
            async with http.stream(
                "GET", "/api/export/events", headers={"Authorization": f"Bearer {token}"}
            ) as answer:
                async for chunk in answer.aiter_raw():
                    got += len(chunk)
            answers[str(answer.status_code)] += 1
            if answer.status_code == 200:
                sizes.append(got)
                slowest = max(slowest, time.monotonic() - began)

        await asyncio.gather(*(download() for _ in range(scale.downloads)))
    mib = max(sizes, default=0) / 2**20
    detail = f"{scale.downloads} at once of {scale.download_events} events ({mib:.0f} MiB each)"
    return answers, slowest, detail, 0.0


ATTACKS: dict[int, Callable[[str, Scale, Accounts, int], Awaitable[Outcome]]] = {
    1: _attack_1,
    2: _attack_2,
    3: _attack_3,
    4: _attack_4,
    5: _attack_5,
    7: _attack_7,
}


def attack(number: int, base: str, scale: Scale, accounts: Accounts, target: int) -> Outcome:
    """Row `number`'s attack, run in a process of its own (see `run_row`)."""
    return asyncio.run(ATTACKS[number](base, scale, accounts, target))  # type: ignore[arg-type]


def ready() -> bool:
    return True
