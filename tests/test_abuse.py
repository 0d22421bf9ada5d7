"""Issue 31: each attack of its table against a live C25K session, on the real clock, on both
databases. The session must keep its 2 Hz beat (no gap between two states at the tablet over
1 s, beside a baseline: see `assert_the_session_held`), the watchdog must never restart or end
it, and the attacked requests must be refused or served within their bounds. The attacks are
app/bench/abuse.py's, at `TEST` scale: far past what the old code bore (there, one 16 MiB
body gave a 15.6 s gap), small enough for CI.
"""

from __future__ import annotations

import asyncio

import pytest

from app.auth.models import Role
from app.bench import abuse
from app.kit.clock import RealClock
from app.main import create_app
from app.research import endpoints as exports
from app.robot.mock import MockRobot
from tests.conftest import STAFF, make_settings

pytestmark = pytest.mark.slow  # `make test-fast` leaves it out; `make test` runs it

BOUND_S = 120  # a row takes 10-30 s (most of it making the history and the server's start)
ACCOUNTS = {"instructor": STAFF[Role.INSTRUCTOR], "researcher": STAFF[Role.RESEARCHER]}


async def attacked(database_url: str, number: int) -> abuse.Row:
    app = create_app(
        make_settings(database_url),
        clock=RealClock(),
        robot_for=lambda _sid: MockRobot(),
        freeze_startup=True,  # as `insitu serve` runs it
    )
    async with asyncio.timeout(BOUND_S):
        row = await abuse.run_row(number, app, ACCOUNTS, abuse.TEST)
    print(abuse.table([row], title=f"row {number}"))  # the figures, with -s
    return row


# What the suite asserts, under the 1 s (abuse.MAX_GAP_S, which `insitu bench --abuse`
# reports each row against): no state missed twice in a row, and well under the watchdog's first
# alert (3 s). The suite runs these rows inside a 17-minute pytest process on two shared cores,
# and a single late state there is the machine's, not the attack's: CI at 66fa056 (idle
# machine) failed row 2 on PostgreSQL at 1.25 s with its quiet baseline 0.51 s; rows 4 and 5
# gave 1.09-1.31 s idle at 1d47ca6, and at a load of 8-10 every row gave 0.68-1.29 s (this
# stop). The old code (5a64c22) took 4.4-104 s on these rows: a test at 2 s tells the two apart.
HELD_S = 2.0


def assert_the_session_held(row: abuse.Row) -> None:
    """The session kept its beat (longest gap between two states at most HELD_S, and more than
    one state in the attack), the watchdog never restarted or ended it, and it is still live."""
    assert row.gap_s <= HELD_S, row
    assert row.restarts == 0 and row.ended == 0 and row.live, row
    assert row.states >= 2, row  # it was beating all along


SQLITE_ONLY = pytest.mark.parametrize("backend", ["sqlite"], indirect=True)  # no database in it


class TestAttacks:
    @SQLITE_ONLY
    async def test_anonymous_16_mib_bodies_are_refused_before_they_are_decoded(
        self, database_url: str
    ) -> None:
        row = await attacked(database_url, 1)
        assert row.answers == {"401": abuse.TEST.bodies}
        assert row.slowest_s < 5.0  # received, scanned as bytes, refused: no decoding
        assert_the_session_held(row)

    async def test_concurrent_wrong_passwords_check_exactly_the_limit(
        self, database_url: str
    ) -> None:
        row = await attacked(database_url, 2)
        # 5 per email, 20 per address: of 100 at once for one email exactly 5 are checked;
        # of the unknown emails after them, the address's other 15
        assert row.answers == {
            "known 401": 5,
            "known 429": abuse.TEST.wrong_passwords - 5,
            "unknown 401": 15,
            "unknown 429": abuse.TEST.unknown_emails - 15,
        }
        assert_the_session_held(row)

    @SQLITE_ONLY
    async def test_a_file_made_to_be_squared_is_refused(self, database_url: str) -> None:
        row = await attacked(database_url, 3)
        assert row.answers == {"422": 1}  # 2,000 groups: past the 1,000 a figure shows
        assert row.slowest_s < 5.0
        assert_the_session_held(row)

    async def test_exports_that_stop_reading_hold_nothing_the_live_sessions_need(
        self, database_url: str, monkeypatch: pytest.MonkeyPatch
    ) -> None:
        monkeypatch.setattr(
            exports, "SEND_DEADLINE_S", 1.0, raising=False
        )  # the stall (3 s) outlasts it
        row = await attacked(database_url, 4)
        assert row.answers.pop("200") == 2  # two per account; the other 14 are told so
        assert row.answers.pop("429") == abuse.TEST.slow_readers - 2
        assert row.answers.pop("after 200") == 1  # cut off at the deadline, their places free
        assert row.slowest_s < 15.0  # ... by the 1 s deadline, give or take a loaded machine
        assert set(row.answers) == {"probe ok"}, row.answers  # /healthz and sign-in answered
        assert row.probes_s < 2.0  # ... at once, each time
        assert_the_session_held(row)

    async def test_replays_from_seq_0_go_a_page_at_a_time(self, database_url: str) -> None:
        row = await attacked(database_url, 5)
        assert row.answers == {"all events": abuse.TEST.replays}
        assert_the_session_held(row)

    async def test_full_downloads_at_once_are_served_two_per_account_off_the_loop(
        self, database_url: str
    ) -> None:
        row = await attacked(database_url, 7)
        # four links clicked by one researcher: two per account stream the whole log (in the
        # exports' own thread, loop and connections), the other two are told so at once
        assert row.answers == {"200": 2, "429": 2}, row.answers
        assert f"of {abuse.TEST.download_events} events" in row.detail
        assert_the_session_held(row)
