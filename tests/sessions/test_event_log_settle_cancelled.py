"""A write whose settling was cancelled too is still settled (issue 31's bench under load).

The watchdog cancels a stuck loop while its batch waits for a stalled writer; the restarted loop
settles that write first, and if the writer is still stalled it is stuck there and cancelled
again. On 8171963 that second cancel cancelled the write and forgot it: its events landed (the
group writer still had them) but were never published, and their seqs stayed counted, so every
batch after it skipped that many: a gap before each (the two-process bench under load: 21
events lost in 3 sessions, `loop_restarted` after `loop_restarted`)."""

from __future__ import annotations

import asyncio

import pytest

from tests.sessions.test_event_log_cancelled import cancelled_behind_a_stalled_writer, stored_seqs


@pytest.mark.parametrize("backend", ["sqlite", "postgres"], indirect=True)
async def test_a_restarted_loop_cancelled_while_it_settles_leaves_no_gap(database_url: str) -> None:
    stalled = await cancelled_behind_a_stalled_writer(database_url)  # the first restart
    settling = asyncio.create_task(stalled.log.resync())  # the restarted loop waits for 1001-2
    await asyncio.sleep(0.05)
    settling.cancel()  # the second restart, the writer still stalled
    with pytest.raises(asyncio.CancelledError):
        await settling
    await stalled.release()
    await stalled.write_on()  # the third loop
    # 8171963 stored 1001, 1002, 1005, 1006, 1009, 1010 and published only the last four
    assert await stored_seqs(database_url, stalled.sid) == [1001, 1002, 1003, 1004, 1005, 1006]
    assert stalled.tablet.seqs == [1001, 1002, 1003, 1004, 1005, 1006]
    assert stalled.log.seq == 1006
