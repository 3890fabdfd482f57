"""No request type starves the others: 40 concurrent compares (seconds of CPU each, in the API process) leave
/health fast, because compare figure builds are bounded in concurrency (app/limits.py). Real uvicorn, worker and
redis-server."""

from __future__ import annotations

import itertools
import multiprocessing
import threading
import time
from typing import Any

import httpx
import pytest

from tests.support.polling import poll_until_done
from tests.support.processes import Procs

pytestmark = pytest.mark.slow
CONCURRENT = 40
HEALTH_MAX_S = 0.5


def _compare_load(base: str, orders: list[str], answers: Any) -> None:
    """Each ordering from its own thread, at once; puts (status codes, Retry-After >= 1 for each 503)."""
    codes: list[int] = []
    retry_after_ok: list[bool] = []

    def compare(order: str) -> None:
        with httpx.Client(base_url=base, timeout=300) as c:
            resp = c.get("/api/v1/compare", params={"ids": order})
            codes.append(resp.status_code)
            if resp.status_code == 503:
                retry_after_ok.append(int(resp.headers["Retry-After"]) >= 1)

    threads = [threading.Thread(target=compare, args=(order,)) for order in orders]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=300)
    answers.put((codes, retry_after_ok))


def test_forty_concurrent_compares_leave_health_under_half_a_second(procs: Procs) -> None:
    r = procs.redis()
    procs.worker(r.url, prepare_nodes=100)
    base = procs.api(r.url, STS_COMPARE_QUEUE_WAIT_S="60")
    with httpx.Client(base_url=base, timeout=30) as client:
        ids = []
        for d in (1.0, 1.3, 1.8, 2.3):  # the paper's presets: atlas starts, so the four solves are quick
            ids.append(client.post("/api/v1/solves", json={"num_nodes": 100, "duration_s": d}).json()["id"])
        for sid in ids:
            assert poll_until_done(client, sid, 180)["status"] == "finished"
        t0 = time.monotonic()
        assert client.get("/api/v1/compare", params={"ids": ",".join(ids)}).status_code == 200
        one = time.monotonic() - t0
    # 40 different orderings: each one a figure build (the answers are cached per ordered set of ids)
    orders = [",".join(p) for n in (4, 3) for p in itertools.permutations(ids, n)][1 : CONCURRENT + 1]

    # The load runs in its own process: 40 client threads in this one (each building an httpx client and reading
    # a figure) would hold this process's GIL and show up as /health latency that the server never had.
    ctx = multiprocessing.get_context("spawn")
    answers: Any = ctx.Queue()
    load = ctx.Process(target=_compare_load, args=(base, orders, answers))
    latencies: list[float] = []
    with httpx.Client(base_url=base, timeout=30) as probe:
        # the probe's connection is open before the load starts
        assert probe.get("/api/v1/health").status_code == 200
        load.start()
        while load.is_alive() or len(latencies) < 5:
            t0 = time.monotonic()
            assert probe.get("/api/v1/health").status_code == 200
            latencies.append(time.monotonic() - t0)
            time.sleep(0.05)
    load.join(timeout=300)
    codes, retry_after_ok = answers.get(timeout=10)
    print(f"one compare {one:.2f} s; /health during {CONCURRENT} compares: max {max(latencies):.3f} s over "
          f"{len(latencies)} probes; answers {sorted(set(codes))}")  # fmt: skip
    assert len(codes) == CONCURRENT and set(codes) <= {200, 503}, codes
    assert all(retry_after_ok)
    assert max(latencies) < HEALTH_MAX_S, (max(latencies), one)
