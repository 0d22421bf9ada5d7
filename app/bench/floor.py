"""The transport's floor (issue 35): a bare FastAPI/uvicorn websocket pushing what a session
pushes, so the bench's latencies can be read as multiples of what the machine can do at all.

`insitu bench` runs it before and after the real run, with the same number of sockets, a
message of a state event's size at 2 Hz per socket in no common phase, and the same pinning
(server on a core of its own, client on the others). No database, no domain, no auth: each
message is timestamped, encoded and sent, and the client reads it, as in the real run. The
lower of the two floors' p99 counts: a neighbour's burst in one of them is not the server's.
On a shared machine an absolute latency says little; its multiple of the floor says what the
server adds.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import platform
import random
import sys
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import websockets
from fastapi import FastAPI, WebSocket, WebSocketDisconnect

from app.bench import process
from app.bench.process import percentiles

TICK_S = 0.5  # the state analyser's 2 Hz
# A state event as the tablet receives it (a bench run's median, `state_bytes` in its report,
# was 976-1,000 bytes, issue 35): the floor's message is padded to this length.
STATE_BYTES = 1000
BYTES_VARIABLE = "INSITU_FLOOR_BYTES"


def message(seq: int, size: int) -> str:
    """One pushed event of `size` bytes (as JSON text), carrying the time it was made."""
    at = datetime.now(UTC).isoformat()
    event = {"type": "state", "at": at, "pad": ""}
    head = {"type": "event", "seq": seq, "event": event}
    bare = len(json.dumps(head, separators=(",", ":")))
    event["pad"] = "x" * max(0, size - bare)
    return json.dumps(head, separators=(",", ":"))


def create_app(size: int) -> FastAPI:
    """The bare push: every socket gets `size`-byte events at 2 Hz from when it connects."""
    app = FastAPI()

    @app.get("/healthz")
    async def healthz() -> dict[str, str]:
        return {"status": "ok"}

    @app.websocket("/ws")
    async def push(websocket: WebSocket) -> None:
        await websocket.accept()
        loop = asyncio.get_running_loop()
        # Sessions start within 2 s of each other in the real run: ticks in no common phase.
        due = loop.time() + random.uniform(0, TICK_S)
        seq = 0
        try:
            while True:
                await asyncio.sleep(max(0.0, due - loop.time()))
                seq += 1
                await websocket.send_text(message(seq, size))
                due += TICK_S  # 2 Hz from one push's start to the next, as the tick keeps
        except (WebSocketDisconnect, RuntimeError):
            return

    return app


def serve(argv: list[str]) -> None:
    """`python -m app.bench.floor serve --host H --port P` (as process.serve starts a server)."""
    import uvicorn

    parser = argparse.ArgumentParser()
    parser.add_argument("serve")
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, required=True)
    args = parser.parse_args(argv)
    size = int(os.environ.get(BYTES_VARIABLE, STATE_BYTES))
    # The same transport options as `insitu serve` (app/cli.py): no deflate, uvicorn's ws.
    uvicorn.run(
        create_app(size),
        host=args.host,
        port=args.port,
        log_level="warning",
        ws_per_message_deflate=False,
    )


async def _drive(url: str, *, sockets: int, seconds: float, pid: int) -> dict[str, Any]:
    samples: list[float] = []
    began: list[float] = []  # the wall time the clock started, once every socket is open

    async def tablet(ended: asyncio.Event) -> None:
        async with websockets.connect(url, max_size=2**22) as ws:
            # Read from the first message, as the real tablets do; count those made after
            # the start (the ones before waited for the other sockets to open).
            while not ended.is_set():
                try:
                    raw = await asyncio.wait_for(ws.recv(), timeout=TICK_S * 2)
                except TimeoutError:
                    continue
                arrived = time.time()
                made = datetime.fromisoformat(json.loads(raw)["event"]["at"]).timestamp()
                if began and made >= began[0]:
                    samples.append((arrived - made) * 1e3)

    ended = asyncio.Event()
    tasks = [asyncio.create_task(tablet(ended)) for _ in range(sockets)]
    await asyncio.sleep(1.0)  # every socket open before the clock starts
    cpu_before, wall_before = process.cpu_s(pid), time.monotonic()
    began.append(time.time())
    await asyncio.sleep(seconds)
    ended.set()
    await asyncio.gather(*tasks)
    cpu, wall = process.cpu_s(pid) - cpu_before, time.monotonic() - wall_before
    return {
        "latency_ms": percentiles(samples),
        "cpu_per_session": round(cpu / wall / sockets, 5),
        "server_cpu_s": round(cpu, 2),
    }


def run(
    *, sockets: int, seconds: float, size: int = STATE_BYTES, pin: bool = True
) -> dict[str, Any]:
    """The bare push to `sockets` tablets for `seconds`: its latency and CPU per socket."""
    server, url = process.serve(
        {BYTES_VARIABLE: str(size)}, command=[sys.executable, "-m", "app.bench.floor"], wait_s=180
    )
    cpus = os.sched_getaffinity(0)
    pinned = pin and len(cpus) >= 2
    if pinned:
        process.pin(server.pid, {min(cpus)})
        os.sched_setaffinity(0, cpus - {min(cpus)})
    try:
        report = asyncio.run(
            _drive(
                url.replace("http", "ws") + "/ws", sockets=sockets, seconds=seconds, pid=server.pid
            )
        )
    finally:
        process.stop(server)
        os.sched_setaffinity(0, cpus)
    return {**report, "bytes": size, "seconds": seconds, "pinned": pinned}


def judged(report: dict[str, Any], floors: list[dict[str, Any]]) -> dict[str, Any]:
    """The report with its floors, the lower floor p99, and each p99 as a multiple of it."""
    p99s = [f["latency_ms"]["p99"] for f in floors if f["latency_ms"]["p99"] is not None]
    floor_p99 = min(p99s) if p99s else None
    multiples: dict[str, float | None] = {}
    for key in ("tick_to_tablet_ms", "suggestion_to_tablet_ms"):
        p99 = report.get(key, {}).get("p99")
        ok = p99 is not None and floor_p99 is not None and floor_p99 > 0
        multiples[key] = round(p99 / floor_p99, 1) if ok else None
    return {
        **report,
        "floor": {"runs": floors, "p99_ms": floor_p99},
        "p99_of_floor": multiples,
    }


def machine() -> dict[str, Any]:
    """Which machine gave the figures: cores, CPU model, and how loaded it was (1-min load)."""
    model = None
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.exists():
        for line in cpuinfo.read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    return {
        "cores": os.cpu_count(),
        "usable_cores": len(os.sched_getaffinity(0)),
        "cpu_model": model or platform.processor() or None,
        "load_1min": round(os.getloadavg()[0], 2),
        "python": platform.python_version(),
    }


if __name__ == "__main__":
    serve(sys.argv[1:])
