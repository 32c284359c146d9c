"""``GiveWay``: while work runs in a worker thread the event loop it is attached to pauses,
again and again between its iterations, and stops pausing when the work is done."""

from __future__ import annotations

import asyncio
import threading
import time

from api.service.give_way import GiveWay


def test_without_a_loop_work_runs_as_it_would() -> None:
    give_way = GiveWay()
    with give_way.working():
        done = True
    assert done


def test_the_loop_pauses_while_work_runs_and_only_then() -> None:
    give_way = GiveWay(slice_s=0.002)
    pauses: list[float] = []
    pause = give_way._pause

    def counted_pause() -> None:
        assert threading.current_thread() is threading.main_thread()  # on the loop
        pauses.append(time.perf_counter())
        pause()

    give_way._pause = counted_pause  # type: ignore[method-assign]
    ticks = 0

    async def busy_loop(until: asyncio.Future[None]) -> None:
        nonlocal ticks
        while not until.done():
            ticks += 1
            await asyncio.sleep(0)

    def work() -> None:
        with give_way.working():
            time.sleep(0.05)  # the work, without the interpreter lock

    async def main() -> tuple[int, int]:
        give_way.attach(asyncio.get_running_loop())
        worked = asyncio.ensure_future(asyncio.to_thread(work))
        await busy_loop(worked)
        during = len(pauses)
        await asyncio.sleep(0.05)
        return during, len(pauses)

    during, after = asyncio.run(main())
    assert during >= 5  # a 2 ms slice at a time over 50 ms of work
    assert after == during  # none once the work is done
    assert ticks >= 2  # and the loop ran between the pauses
