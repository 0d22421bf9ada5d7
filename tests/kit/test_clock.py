"""The simulated clock: time moves only when told, and each sleeper runs before it moves on."""

from __future__ import annotations

import asyncio

import pytest

from app.kit.clock import SIMULATION_EPOCH, SimulatedClock, sleep_unless


class TestSimulatedClock:
    async def test_sleepers_wake_in_order_at_their_times(self):
        clock = SimulatedClock()
        woke: list[tuple[str, float]] = []

        async def sleeper(name: str, seconds: float) -> None:
            await clock.sleep(seconds)
            woke.append((name, clock.now()))

        tasks = [asyncio.create_task(sleeper(n, s)) for n, s in [("b", 2.0), ("a", 1.0)]]
        for task in tasks:
            clock.watch(task)
        await clock.advance(1.5)
        assert woke == [("a", 1.0)]
        await clock.advance(1.0)
        assert woke == [("a", 1.0), ("b", 2.0)]
        assert clock.now() == 2.5
        assert clock.wall() == SIMULATION_EPOCH.replace(second=2, microsecond=500_000)

    async def test_the_time_of_day_follows_every_move_of_the_clock(self):
        clock = SimulatedClock()
        assert clock.wall() == SIMULATION_EPOCH
        await clock.advance(0.5)
        assert clock.wall() == clock.wall() == SIMULATION_EPOCH.replace(microsecond=500_000)

        async def sleeper() -> None:
            await clock.sleep(0.25)
            woke.append(clock.wall())

        woke: list[object] = []
        clock.watch(asyncio.create_task(sleeper()))
        await clock.advance(1.0)
        assert woke == [SIMULATION_EPOCH.replace(microsecond=750_000)]  # read at its own time
        assert clock.wall() == SIMULATION_EPOCH.replace(second=1, microsecond=500_000)

    async def test_a_woken_task_finishes_its_work_before_time_moves(self):
        clock = SimulatedClock()
        ticks: list[float] = []

        async def loop() -> None:
            for _ in range(4):
                await clock.sleep(0.5)
                await asyncio.sleep(0.01)  # real I/O in between, like a database commit
                ticks.append(clock.now())

        task = asyncio.create_task(loop())
        clock.watch(task)
        await clock.advance(2.0)
        assert ticks == [0.5, 1.0, 1.5, 2.0]
        await task

    async def test_thirty_simulated_minutes_take_well_under_a_second(self):
        clock = SimulatedClock()
        count = 0

        async def loop() -> None:
            nonlocal count
            while clock.now() < 1800:
                await clock.sleep(0.5)
                count += 1

        task = asyncio.create_task(loop())
        clock.watch(task)
        await clock.advance(1800)
        await task
        assert count == 3600


class TestSleepUnless:
    """A loop that checks its stop event between rounds ends when it is set, not a sleep later."""

    async def test_the_event_cuts_the_sleep_short_and_the_loop_ends_at_once(self):
        clock, stopping = SimulatedClock(), asyncio.Event()
        rounds: list[float] = []

        async def loop() -> str:
            while not stopping.is_set():
                if await sleep_unless(clock, 1.0, stopping):
                    return "stopped"
                rounds.append(clock.now())
            return "ended"

        task = asyncio.create_task(loop())
        clock.watch(task)
        await clock.advance(2.0)
        assert rounds == [1.0, 2.0]
        stopping.set()  # the clock stands still (a server shutting down): no tick comes
        assert await asyncio.wait_for(task, 1.0) == "stopped"
        assert clock.now() == 2.0

    async def test_the_round_after_the_sleep_is_never_cut(self):
        clock, stopping = SimulatedClock(), asyncio.Event()
        done: list[str] = []

        async def loop() -> None:
            while not stopping.is_set():
                if await sleep_unless(clock, 0.5, stopping):
                    return
                stopping.set()  # set mid-round (the shutdown begins): the round goes on
                await asyncio.sleep(0.01)  # like a commit
                done.append("round")

        task = asyncio.create_task(loop())
        clock.watch(task)
        await clock.advance(0.5)
        await asyncio.wait_for(task, 1.0)
        assert done == ["round"]
        assert await sleep_unless(clock, 5.0, stopping)  # already set: no sleep at all
        assert clock.now() == 0.5

    async def test_a_cancel_from_elsewhere_still_cancels(self):
        clock, stopping = SimulatedClock(), asyncio.Event()
        task = asyncio.create_task(sleep_unless(clock, 1.0, stopping))
        await asyncio.sleep(0)  # asleep on the clock
        task.cancel()
        stopping.set()  # at once after: the outside cancel is not swallowed for a stop
        with pytest.raises(asyncio.CancelledError):
            await task
        assert task.cancelled()
