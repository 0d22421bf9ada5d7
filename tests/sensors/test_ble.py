"""0x2A37 and 0x2ACD on byte vectors, worked from the Bluetooth specifications."""

from __future__ import annotations

import pytest

from app.sensors.ble import parse_heart_rate, parse_treadmill_data


class TestHeartRate:
    def test_8_bit_without_rr(self):
        # flags 0x00: 8-bit value, no contact status, no energy, no RR; 72 bpm.
        hr = parse_heart_rate(bytes([0x00, 72]))
        assert (hr.bpm, hr.rr_intervals, hr.energy_expended, hr.sensor_contact) == (
            72,
            (),
            None,
            None,
        )

    def test_16_bit_value(self):
        # flags 0x01: 16-bit value; 0x012C = 300 (the parser decodes; validation rejects later).
        assert parse_heart_rate(bytes([0x01, 0x2C, 0x01])).bpm == 300

    def test_8_bit_with_contact_and_rr_intervals(self):
        # flags 0x16: contact supported (0x04) and detected (0x02), RR present (0x10).
        # RR 0x0400 = 1024/1024 = 1.0 s, 0x0333 = 819/1024 = 0.7998046875 s. 150 bpm.
        hr = parse_heart_rate(bytes([0x16, 150, 0x00, 0x04, 0x33, 0x03]))
        assert hr.bpm == 150
        assert hr.sensor_contact is True
        assert hr.rr_intervals == (1.0, 819 / 1024)

    def test_16_bit_with_energy_and_rr(self):
        # flags 0x19: 16-bit (0x01), energy (0x08), RR (0x10). 0x00A0 = 160 bpm,
        # energy 0x0102 = 258 kJ, RR 0x0200 = 0.5 s.
        hr = parse_heart_rate(bytes([0x19, 0xA0, 0x00, 0x02, 0x01, 0x00, 0x02]))
        assert (hr.bpm, hr.energy_expended, hr.rr_intervals) == (160, 258, (0.5,))

    def test_contact_supported_but_lost(self):
        assert parse_heart_rate(bytes([0x04, 60])).sensor_contact is False

    @pytest.mark.parametrize(
        "data",
        [
            b"",
            bytes([0x00]),
            bytes([0x01, 0x50]),
            bytes([0x08, 70, 0x01]),
            bytes([0x10, 70, 0x00]),
            bytes([0x00, 70, 0x01]),
        ],
    )
    def test_malformed_bytes_raise(self, data):
        with pytest.raises(ValueError):
            parse_heart_rate(data)


class TestTreadmillData:
    def test_speed_only(self):
        # flags 0x0000: instantaneous speed present; 0x0352 = 850 x 0.01 = 8.5 km/h.
        assert parse_treadmill_data(bytes([0x00, 0x00, 0x52, 0x03])).speed_kmh == 8.5

    def test_speed_with_distance_inclination_and_elapsed_time(self):
        # flags: total distance (bit 2), inclination + ramp (bit 3), elapsed time (bit 10)
        # = 0x040C. speed 0x01F4 = 5.00 km/h; distance 0x0003E8 = 1000 m; inclination 0x000A
        # = 1.0 %, ramp 0x0005 = 0.5 degrees; elapsed 0x0258 = 600 s.
        data = bytes([0x0C, 0x04, 0xF4, 0x01, 0xE8, 0x03, 0x00, 0x0A, 0x00, 0x05, 0x00, 0x58, 0x02])
        parsed = parse_treadmill_data(data)
        assert parsed.speed_kmh == 5.0
        assert parsed.fields == {
            "total_distance_m": 1000,
            "inclination_percent": 1.0,
            "ramp_angle_degrees": 0.5,
            "elapsed_time_s": 600,
        }

    def test_heart_rate_and_energy_fields(self):
        # flags: energy (bit 7) + heart rate (bit 8) = 0x0180. speed 0x0384 = 9.0 km/h;
        # energy total 0x0064 = 100 kcal, per hour 0x0258 = 600, per minute 10; HR 140.
        data = bytes([0x80, 0x01, 0x84, 0x03, 0x64, 0x00, 0x58, 0x02, 0x0A, 140])
        parsed = parse_treadmill_data(data)
        assert parsed.speed_kmh == 9.0
        assert parsed.fields == {
            "total_energy_kcal": 100,
            "energy_per_hour_kcal": 600,
            "energy_per_minute_kcal": 10,
            "heart_rate_bpm": 140,
        }

    @pytest.mark.parametrize(
        "data",
        [
            b"",
            bytes([0x00]),
            bytes([0x00, 0x00, 0x52]),
            bytes([0x01, 0x00, 0x52, 0x03]),
            bytes([0x04, 0x00, 0x52, 0x03, 0x01]),
            bytes([0x00, 0x00, 0x52, 0x03, 0xFF]),
        ],
    )
    def test_malformed_bytes_raise(self, data):
        with pytest.raises(ValueError):
            parse_treadmill_data(data)
