"""Bounds on CPU-heavy request work, so that no request type can starve the others.

Building comparison figures cost seconds of CPU; run in the server's thread pool without a bound, 40 concurrent
compares took every thread and /health waited 39 s for one. `cpu_slot` is a dependency that holds one of
STS_COMPARE_MAX_CONCURRENT slots while the route runs: a request waits for a slot in the event loop (not in a
thread) for at most STS_COMPARE_QUEUE_WAIT_S, and at most WAITERS_PER_SLOT wait per slot; beyond
that it is answered 503 with Retry-After at once. Every other route keeps the rest of the thread pool.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from app.config import get_settings
from app.errors import Problem

# The GIL switch interval of the API process (Python's default is 5 ms): a figure build holds the GIL in
# 5 ms slices, and a short request such as /health needs it a few dozen times; at 1 ms it waits far less.
GIL_SWITCH_INTERVAL_S = 0.001
WAITERS_PER_SLOT = 40  # more waiting than this many per slot: 503 at once (a wait would only time out)


class CpuBound:
    """An asyncio semaphore with a bounded, timed wait; one per API process (per event loop)."""

    def __init__(self, name: str) -> None:
        self.name = name
        self._sem: asyncio.Semaphore | None = None
        self._waiting = 0

    def _semaphore(self, slots: int) -> asyncio.Semaphore:
        if self._sem is None:
            self._sem = asyncio.Semaphore(slots)
        return self._sem

    def _busy(self, retry_after: int, detail: str) -> Problem:
        return Problem(
            503,
            "Service busy",
            f"{detail}; retry in {retry_after} s",
            slug="busy",
            headers={"Retry-After": str(retry_after)},
        )

    @asynccontextmanager
    async def hold(self) -> AsyncIterator[None]:
        s = get_settings()
        slots = s.compare_max_concurrent
        sem = self._semaphore(slots)
        if self._waiting >= WAITERS_PER_SLOT * slots:
            raise self._busy(s.unavailable_retry_after_s, f"{self._waiting} {self.name} requests are waiting")
        self._waiting += 1
        try:
            await asyncio.wait_for(sem.acquire(), timeout=s.compare_queue_wait_s)
        except TimeoutError:
            raise self._busy(
                s.unavailable_retry_after_s,
                f"all {slots} {self.name} slots stayed busy for {s.compare_queue_wait_s:g} s",
            ) from None
        finally:
            self._waiting -= 1
        try:
            yield
        finally:
            sem.release()


COMPARE = CpuBound("compare")
# The other routes that build Plotly figures per request (a finished study's curves, actuator torque-velocity
# figures: 0.1-0.2 s of CPU each): a pool of their own, of the same size.
FIGURES = CpuBound("figure")


async def compare_slot() -> AsyncIterator[None]:
    """Dependency: hold a compare slot while the route runs (503 with Retry-After when none frees in time)."""
    async with COMPARE.hold():
        yield


async def figure_slot() -> AsyncIterator[None]:
    """Dependency: hold a figure slot while the route runs (503 with Retry-After when none frees in time)."""
    async with FIGURES.hold():
        yield
