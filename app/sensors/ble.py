"""Bluetooth GATT parsers: Heart Rate Measurement (0x2A37) and FTMS Treadmill Data (0x2ACD).

Plain functions on the notification's bytes, so they are tested on byte vectors; the bleak
adapters in `app/sensors/devices.py` only move bytes. Malformed data raises ValueError.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field

HEART_RATE_MEASUREMENT = "00002a37-0000-1000-8000-00805f9b34fb"
TREADMILL_DATA = "00002acd-0000-1000-8000-00805f9b34fb"
RR_UNITS_PER_S = 1024  # RR intervals come in 1/1024 s


@dataclass(frozen=True, slots=True)
class HeartRate:
    bpm: int
    rr_intervals: tuple[float, ...]  # seconds
    energy_expended: int | None  # kJ
    sensor_contact: bool | None  # None: the sensor does not report contact


@dataclass(frozen=True, slots=True)
class TreadmillData:
    speed_kmh: float
    fields: dict[str, float | int] = field(default_factory=dict)


def parse_heart_rate(data: bytes) -> HeartRate:
    """Decode a Heart Rate Measurement notification (Bluetooth SIG, GATT 0x2A37)."""
    if len(data) < 2:
        raise ValueError(f"a heart rate measurement has at least 2 bytes, got {len(data)}")
    flags = data[0]
    offset = 1
    if flags & 0x01:  # bit 0: 16-bit heart rate value
        if len(data) < 3:
            raise ValueError("the flags announce a 16-bit heart rate but only 1 byte follows")
        bpm = int.from_bytes(data[1:3], "little")
        offset = 3
    else:
        bpm = data[1]
        offset = 2
    contact = bool(flags & 0x02) if flags & 0x04 else None  # bits 1-2: contact status
    energy = None
    if flags & 0x08:  # bit 3: energy expended present
        if len(data) < offset + 2:
            raise ValueError("the flags announce energy expended but it is missing")
        energy = int.from_bytes(data[offset : offset + 2], "little")
        offset += 2
    rr: list[float] = []
    if flags & 0x10:  # bit 4: RR intervals present
        rest = data[offset:]
        if len(rest) % 2:
            raise ValueError(f"RR intervals come in pairs of bytes; {len(rest)} bytes remain")
        rr = [v / RR_UNITS_PER_S for (v,) in struct.iter_unpack("<H", rest)]
    elif len(data) > offset:
        raise ValueError(f"{len(data) - offset} unexpected bytes after the announced fields")
    return HeartRate(bpm, tuple(rr), energy, contact)


# Treadmill Data (FTMS 1.0, 4.9): after the 16-bit flags, fields in this order; bit 0 is
# "more data" and, when clear, instantaneous speed is present.
_TREADMILL_FIELDS: list[tuple[int, str, str, float]] = [
    (1, "average_speed_kmh", "<H", 0.01),
    (2, "total_distance_m", "<3s", 1),
    (3, "inclination_percent", "<h", 0.1),  # followed by ramp angle, handled below
    (4, "positive_elevation_gain_m", "<H", 0.1),  # followed by negative gain
    (5, "instantaneous_pace_km_min", "<B", 0.1),
    (6, "average_pace_km_min", "<B", 0.1),
    (7, "total_energy_kcal", "<H", 1),  # followed by per hour and per minute
    (8, "heart_rate_bpm", "<B", 1),
    (9, "metabolic_equivalent", "<B", 0.1),
    (10, "elapsed_time_s", "<H", 1),
    (11, "remaining_time_s", "<H", 1),
    (12, "force_on_belt_n", "<h", 1),  # followed by power output
]
_FOLLOWERS = {
    3: ("ramp_angle_degrees", "<h", 0.1),
    4: ("negative_elevation_gain_m", "<H", 0.1),
    12: ("power_output_w", "<h", 1),
}


def _take(data: bytes, offset: int, fmt: str) -> tuple[int, int]:
    size = 3 if fmt == "<3s" else struct.calcsize(fmt)
    if len(data) < offset + size:
        raise ValueError(f"treadmill data ends at byte {len(data)}, a field needs {offset + size}")
    if fmt == "<3s":
        return int.from_bytes(data[offset : offset + 3], "little"), offset + 3
    return struct.unpack_from(fmt, data, offset)[0], offset + size


def parse_treadmill_data(data: bytes) -> TreadmillData:
    """Decode an FTMS Treadmill Data notification (GATT 0x2ACD); speed is in 0.01 km/h."""
    if len(data) < 2:
        raise ValueError(f"treadmill data has at least 2 bytes of flags, got {len(data)}")
    flags = int.from_bytes(data[0:2], "little")
    if flags & 0x01:
        raise ValueError("this notification carries no instantaneous speed (more-data bit set)")
    speed, offset = _take(data, 2, "<H")
    fields: dict[str, float | int] = {}
    for bit, name, fmt, scale in _TREADMILL_FIELDS:
        if not flags & (1 << bit):
            continue
        raw, offset = _take(data, offset, fmt)
        fields[name] = round(raw * scale, 3) if scale != 1 else raw
        if bit == 7:  # energy per hour and per minute follow total energy
            fields["energy_per_hour_kcal"], offset = _take(data, offset, "<H")
            fields["energy_per_minute_kcal"], offset = _take(data, offset, "<B")
        elif bit in _FOLLOWERS:
            follower, ffmt, fscale = _FOLLOWERS[bit]
            value, offset = _take(data, offset, ffmt)
            fields[follower] = round(value * fscale, 3) if fscale != 1 else value
    if len(data) > offset:
        raise ValueError(f"{len(data) - offset} unexpected bytes after the announced fields")
    return TreadmillData(round(speed * 0.01, 2), fields)
