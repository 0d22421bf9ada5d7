"""Who is on a connection: a staff account's role, or a device's. Commands name the roles they
are for with these sets (`app/realtime/protocol.py` checks them before a handler runs)."""

from __future__ import annotations

import enum


class Role(enum.StrEnum):
    """A staff account's role (the `staff_account.role` column)."""

    INSTRUCTOR = "instructor"
    RESEARCHER = "researcher"
    ADMIN = "admin"


class DeviceRole(enum.StrEnum):
    """A device's connection: the participant's screen, a robot adapter, a sensor process."""

    KIOSK = "kiosk"
    ROBOT = "robot"
    SENSOR = "device"


class DeviceKind(enum.StrEnum):
    """What a device was registered or paired as (the `device.role` column); its token gives
    its connection the matching `DeviceRole` (`app/auth/commands.py`)."""

    SENSOR = "sensor"
    KIOSK = "kiosk"
    ROBOT = "robot"


STAFF: frozenset[str] = frozenset(Role)
TEACHERS: frozenset[str] = frozenset({Role.INSTRUCTOR, Role.ADMIN})
KIOSK: frozenset[str] = frozenset({DeviceRole.KIOSK})
ROBOT: frozenset[str] = frozenset({DeviceRole.ROBOT})
SENSOR: frozenset[str] = frozenset({DeviceRole.SENSOR})
