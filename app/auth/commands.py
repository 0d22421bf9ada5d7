"""The websocket's own commands: `auth` (a staff token, a device token, or an open development
kiosk or robot) and `ping`."""

from __future__ import annotations

from typing import Any

from app.auth import principals, tokens
from app.deps import SESSIONMAKER, SETTINGS
from app.kit.roles import DeviceKind, DeviceRole
from app.realtime.protocol import Command, CommandError, Commands, Context, Registry
from app.sensors import service as sensors

commands = Commands()
# A device's token gives its connection the role the device was registered or paired for.
DEVICE_ROLES: dict[str, DeviceRole] = {
    DeviceKind.SENSOR: DeviceRole.SENSOR,
    DeviceKind.KIOSK: DeviceRole.KIOSK,
    DeviceKind.ROBOT: DeviceRole.ROBOT,
}


def register(registry: Registry) -> None:
    """Add these commands to the app's registry, and recheck a socket's authority before each
    command that needs a role."""
    registry.guard = principals.recheck
    commands.register(registry)


class Auth(Command):
    token: str | None = None
    device_token: str | None = None
    kiosk: bool = False
    robot: bool = False


@commands.command("auth", Auth, roles=None)
async def auth(context: Context, command: Auth) -> dict[str, Any]:
    connection = context.connection
    principals.forget(context.app, connection)  # a second auth starts from nothing
    if command.token is not None:
        claims = tokens.read(command.token, secret=context.state[SETTINGS].auth.secret_key)
        async with context.state[SESSIONMAKER]() as db:
            account = await principals.staff_for(db, claims)
        if account is None or claims is None:
            raise CommandError("unauthorized", "the token is invalid or expired: sign in again")
        principals.bind_staff(context.app, connection, account, claims)
    elif command.device_token is not None:
        async with context.state[SESSIONMAKER]() as db:
            device = await sensors.device_for(db, token=command.device_token)
        if device is None:
            raise CommandError("unauthorized", "unknown device token: pair this device again")
        principals.bind_device(context.app, connection, device, DEVICE_ROLES[device.role])
    elif command.kiosk or command.robot:
        if not context.state[SETTINGS].auth.open_kiosk:
            raise CommandError("unpaired", "pair this screen first: staff give a pairing code")
        connection.role = DeviceRole.KIOSK if command.kiosk else DeviceRole.ROBOT
    else:
        raise CommandError("invalid_format", "auth needs a staff 'token', or kiosk or robot: true")
    return {"role": connection.role}


class Ping(Command):
    pass


@commands.command("ping", Ping, roles=None)
async def ping(context: Context, command: Ping) -> dict[str, Any]:
    return {"pong": True}
