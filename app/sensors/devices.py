"""Device processes (`insitu sensor <kind>`): read a device, post each reading to the server.

Bluetooth goes through `bleak` (optional: `pip install 'insitu[ble]'`, imported only when used).
A device that drops is reconnected with a growing pause; a server that refuses a reading is
told about it on stderr and the device carries on.
"""

from __future__ import annotations

import asyncio
import importlib
import random
import sys
from collections.abc import Awaitable, Callable
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import httpx

from app.client import AsyncClient
from app.sensors import openface
from app.sensors.ble import (
    HEART_RATE_MEASUREMENT,
    TREADMILL_DATA,
    parse_heart_rate,
    parse_treadmill_data,
)
from app.sensors.simulated import SimulatedSensors

RECONNECT_S = (1, 2, 5, 10, 30)  # pauses between attempts, the last one repeating


class Poster:
    """Posts readings for one session with one device token, through the Python client."""

    def __init__(
        self,
        url: str,
        session_id: int,
        token: str,
        client: httpx.AsyncClient | None = None,
        *,
        now: Callable[[], datetime] = lambda: datetime.now(UTC),
    ) -> None:
        self.session_id = session_id
        self.client = AsyncClient(
            url, device_token=token, http=client or httpx.AsyncClient(timeout=5)
        )
        self.now = now  # readings carry the device's time: the server refuses old or future ones
        self.sent = 0
        self.refused = 0

    async def send(self, reading: dict[str, Any]) -> bool:
        body = {"at": self.now().isoformat(), **reading}
        try:
            await self.client.post_reading(self.session_id, body)
        except httpx.TransportError as error:
            print(f"server unreachable: {error}", file=sys.stderr)
            self.refused += 1
            return False
        except httpx.HTTPStatusError as error:
            answer = error.response
            print(f"reading refused ({answer.status_code}): {answer.text}", file=sys.stderr)
            self.refused += 1
            return False
        self.sent += 1
        return True


def heart_rate_reading(data: bytes) -> dict[str, Any]:
    parsed = parse_heart_rate(data)
    return {"kind": "heart_rate", "bpm": parsed.bpm, "rr_intervals": list(parsed.rr_intervals)}


def treadmill_reading(data: bytes) -> dict[str, Any]:
    return {"kind": "speed", "value": parse_treadmill_data(data).speed_kmh, "unit": "kmh"}


async def _connected(
    factory: Callable[..., Any],
    address: str,
    characteristic: str,
    decode: Callable[[bytes], dict[str, Any]],
    send: Callable[[dict[str, Any]], Awaitable[bool]],
) -> None:
    """One connection: send every notification until the device drops."""
    dropped = asyncio.Event()
    queue: asyncio.Queue[bytes] = asyncio.Queue(maxsize=64)

    def notified(_characteristic: Any, data: bytearray) -> None:
        if not queue.full():
            queue.put_nowait(bytes(data))

    client = factory(address, disconnected_callback=lambda _client: dropped.set())
    async with client:
        await client.start_notify(characteristic, notified)
        while True:
            getter = asyncio.ensure_future(queue.get())
            waiter = asyncio.ensure_future(dropped.wait())
            done, _ = await asyncio.wait({getter, waiter}, return_when=asyncio.FIRST_COMPLETED)
            waiter.cancel()
            if getter not in done:
                getter.cancel()
                return
            try:
                await send(decode(getter.result()))
            except ValueError as error:
                print(f"malformed notification from {address}: {error}", file=sys.stderr)


async def bluetooth(
    address: str,
    characteristic: str,
    decode: Callable[[bytes], dict[str, Any]],
    send: Callable[[dict[str, Any]], Awaitable[bool]],
    *,
    client_factory: Callable[..., Any] | None = None,
    attempts: int | None = None,
    sleep: Callable[[float], Awaitable[None]] = asyncio.sleep,
) -> None:
    """Subscribe to a GATT characteristic and send what it notifies; reconnect when it drops."""
    factory = client_factory or importlib.import_module("bleak").BleakClient
    failures = 0
    tried = 0
    while attempts is None or tried < attempts:
        tried += 1
        try:
            await _connected(factory, address, characteristic, decode, send)
            failures = 0  # it was connected: start the pauses again
        except Exception as error:  # bleak raises many kinds; a device process must go on
            failures += 1
            print(f"{address}: {error}", file=sys.stderr)
        if attempts is None or tried < attempts:
            await sleep(RECONNECT_S[min(max(failures, 1), len(RECONNECT_S)) - 1])


async def follow_openface(
    path: Path,
    send: Callable[[dict[str, Any]], Awaitable[bool]],
    *,
    stop: asyncio.Event | None = None,
) -> None:
    """Send each frame OpenFace appends to its CSV."""
    async for frame in openface.follow(path, stop=stop):
        frame.pop("timestamp", None)
        await send(frame)


async def simulated(
    send: Callable[[dict[str, Any]], Awaitable[bool]],
    *,
    segments: list[tuple[str, int]],
    resting_heart_rate: float,
    seed: int = 0,
    every_s: float = 1.0,
    sleep: Callable[[float], Awaitable[None]] = asyncio.sleep,
) -> None:
    """A simulated strap and treadmill that follow a programme run from now."""
    sensors = SimulatedSensors(resting_heart_rate=resting_heart_rate, seed=seed)
    elapsed = 0.0
    rng = random.Random(seed)
    for kind, seconds in segments:
        start = elapsed
        while elapsed < start + seconds:
            reading = sensors.read(elapsed, kind=kind, elapsed_in_segment=elapsed - start)
            await send({"kind": "heart_rate", "bpm": reading.heart_rate_bpm})
            await send({"kind": "speed", "value": reading.speed_kmh, "unit": "kmh"})
            await sleep(every_s * (0.95 + 0.1 * rng.random()))
            elapsed += every_s


CHARACTERISTICS = {
    "heart-rate": (HEART_RATE_MEASUREMENT, heart_rate_reading),
    "treadmill": (TREADMILL_DATA, treadmill_reading),
}
