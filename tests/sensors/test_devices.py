"""Device processes without hardware: OpenFace CSV files, a fake Bluetooth client, the poster."""

from __future__ import annotations

import asyncio
from pathlib import Path
from typing import ClassVar

import pytest

from app.sensors import devices, openface

# As OpenFace's FeatureExtraction writes it: spaces after the commas, more columns than needed.
CSV = """frame, face_id, timestamp, confidence, success, AU12_r, AU25_r, AU26_r, AU12_c
1, 0, 0.000, 0.98, 1, 1.20, 0.35, 0.10, 1
2, 0, 0.033, 0.40, 0, 0.00, 0.00, 0.00, 0
"""


class TestOpenFace:
    def test_a_file_with_stray_spaces_in_its_header(self):
        first, second = openface.frames(CSV.splitlines())
        assert first == {
            "kind": "face",
            "au12": 1.2,
            "au25": 0.35,
            "au26": 0.1,
            "confidence": 0.98,
            "success": True,
            "timestamp": 0.0,
        }
        assert (second["success"], second["confidence"]) == (False, 0.4)

    def test_a_file_that_is_not_openface_is_refused(self):
        with pytest.raises(ValueError, match="no column AU12_r"):
            openface.frames(
                ["frame, timestamp, confidence, success, AU25_r, AU26_r", "1,0,1,1,0,0"]
            )

    def test_a_row_of_the_wrong_width_is_refused(self):
        names = openface.header(CSV.splitlines()[0])
        with pytest.raises(ValueError, match="a row has 3 cells"):
            openface.frame(names, "1, 0, 0.1")

    async def test_following_a_growing_file(self, tmp_path: Path):
        path = tmp_path / "au.csv"
        lines = CSV.splitlines(keepends=True)
        path.write_text(lines[0] + lines[1][:12])  # the second row is half written
        stop = asyncio.Event()
        got: list[dict] = []

        async def collect() -> None:
            async for frame in openface.follow(path, poll_s=0.01, stop=stop):
                got.append(frame)
                if len(got) == 2:
                    stop.set()

        task = asyncio.create_task(collect())
        await asyncio.sleep(0.05)
        assert got == []  # nothing until the row's newline arrives
        with path.open("a") as handle:
            handle.write(lines[1][12:] + lines[2])
        await asyncio.wait_for(task, 2)
        assert [f["timestamp"] for f in got] == [0.0, 0.033]


class FakeClient:
    """Stands in for bleak.BleakClient: notifies a script of packets, then drops."""

    runs: ClassVar[list[list[bytes]]] = []
    connects = 0

    def __init__(self, address: str, disconnected_callback) -> None:
        self.address = address
        self.dropped = disconnected_callback
        FakeClient.connects += 1
        self.packets = FakeClient.runs.pop(0) if FakeClient.runs else None

    async def __aenter__(self):
        if self.packets is None:
            raise OSError("device not found")
        return self

    async def __aexit__(self, *exc) -> None:
        return None

    async def start_notify(self, characteristic: str, callback) -> None:
        async def play() -> None:
            for packet in self.packets:
                callback(characteristic, bytearray(packet))
                await asyncio.sleep(0)
            await asyncio.sleep(0.01)
            self.dropped(self)

        self.task = asyncio.create_task(play())


class TestBluetooth:
    async def test_notifications_are_decoded_and_sent_and_a_drop_reconnects(self):
        FakeClient.connects = 0
        FakeClient.runs = [
            [bytes([0x00, 72]), bytes([0x10, 80, 0x00, 0x04])],
            [bytes([0x00])],  # malformed: reported, not sent
            [bytes([0x00, 90])],
        ]
        sent: list[dict] = []
        pauses: list[float] = []

        async def send(reading: dict) -> bool:
            sent.append(reading)
            return True

        async def pause(seconds: float) -> None:
            pauses.append(seconds)

        await devices.bluetooth(
            "AA:BB",
            "2a37",
            devices.heart_rate_reading,
            send,
            client_factory=FakeClient,
            attempts=4,
            sleep=pause,
        )
        assert [r["bpm"] for r in sent] == [72, 80, 90]
        assert sent[1]["rr_intervals"] == [1.0]
        assert FakeClient.connects == 4  # three runs, then "device not found"
        assert pauses == [1, 1, 1]  # after each clean drop the pause starts again at 1 s

    async def test_treadmill_notifications_become_speed_readings(self):
        assert devices.treadmill_reading(bytes([0x00, 0x00, 0x52, 0x03])) == {
            "kind": "speed",
            "value": 8.5,
            "unit": "kmh",
        }


class TestSimulatedDevice:
    async def test_it_follows_the_segments_it_is_given(self):
        sent: list[dict] = []

        async def send(reading: dict) -> bool:
            sent.append(reading)
            return True

        async def no_wait(_seconds: float) -> None:
            return None

        await devices.simulated(
            send, segments=[("warmup", 3), ("run", 2)], resting_heart_rate=60, sleep=no_wait
        )
        speeds = [r["value"] for r in sent if r["kind"] == "speed"]
        assert len(speeds) == 5
        assert max(speeds[:3]) < 6 < min(speeds[3:])  # walking pace, then running pace
