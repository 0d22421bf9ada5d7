"""Sensor readings: heart rate, treadmill speed, facial action units."""
