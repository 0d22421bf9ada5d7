"""The simulated clock: time moves only when told, and each sleeper runs before it moves on."""

from __future__ import annotations

import asyncio

from app.kit.clock import SIMULATION_EPOCH, SimulatedClock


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
