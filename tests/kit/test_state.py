"""The app's typed state: objects under typed keys, kept in Starlette's `app.state`."""

from __future__ import annotations

import sys

import pytest
from starlette.datastructures import State

from app.auth.endpoints import HASHING, LOGIN_LIMITER
from app.auth.pairing import PAIRING_CODES
from app.auth.principals import PRINCIPALS
from app.kit.state import AppState, Key
from app.research.gates import ANALYSES, EXPORTERS, EXPORTS
from app.research.offloop import EXPORT_LOOP
from app.robot.seats import SEATS as ROBOT_SEATS
from app.sensors.binding import BINDINGS
from app.sessions.commands import REPLAY_TURNS, REPLAYS
from app.sessions.help import CALLS
from app.sessions.kiosks import SEATS
from tests.sessions.live import running_server

# Made on first use by the part that keeps them (state.setdefault), not at start.
MADE_ON_USE = {LOGIN_LIMITER, PAIRING_CODES, PRINCIPALS, BINDINGS, SEATS, ANALYSES}
MADE_ON_USE |= {HASHING, EXPORTS, EXPORTERS, EXPORT_LOOP, REPLAYS, REPLAY_TURNS}  # issue 31
MADE_ON_USE |= {ROBOT_SEATS, CALLS}  # a robot's seat, a kiosk's call for help


class Holder:
    def __init__(self) -> None:
        self.state = State()


COUNT: Key[int] = Key("count")


class TestAppState:
    def test_a_value_is_read_back_under_its_key_and_kept_under_its_name(self):
        holder = Holder()
        AppState(holder)[COUNT] = 3
        assert AppState(holder)[COUNT] == 3
        assert holder.state.count == 3  # one store: what a test reads as app.state.count

    def test_a_missing_value_is_a_lookup_error_that_names_the_key(self):
        with pytest.raises(LookupError, match="'count'"):
            AppState(Holder())[COUNT]

    def test_get_is_none_until_the_value_is_set(self):
        state = AppState(Holder())
        assert state.get(COUNT) is None
        assert COUNT not in state
        state[COUNT] = 0
        assert state.get(COUNT) == 0
        assert COUNT in state

    def test_setdefault_makes_the_value_once(self):
        state = AppState(Holder())
        made: list[int] = []

        def make() -> int:
            made.append(1)
            return 7

        assert state.setdefault(COUNT, make) == 7
        assert state.setdefault(COUNT, make) == 7
        assert made == [1]


def declared_keys() -> dict[int, tuple[str, Key[object]]]:
    """Every key a module of the app holds at its top level (the app imports them all), with
    a place it is found."""
    found: dict[int, tuple[str, Key[object]]] = {}
    for name, module in list(sys.modules.items()):
        if name != "app" and not name.startswith("app."):
            continue
        for attribute, value in vars(module).items():
            if isinstance(value, Key):
                found.setdefault(id(value), (f"{name}.{attribute}", value))
    return found


class TestTheAppsState:
    async def test_every_key_is_set_once_the_app_has_started(self, database_url):
        async with running_server(database_url) as server:
            state = AppState(server.app)
            keys = declared_keys().values()
            assert len(keys) >= 20  # 14 set at start, 6 made on use
            missing = [where for where, key in keys if key not in MADE_ON_USE and key not in state]
            assert missing == []

    def test_no_two_keys_share_a_name(self):
        names = [key.name for _, key in declared_keys().values()]
        assert len(names) == len(set(names))
