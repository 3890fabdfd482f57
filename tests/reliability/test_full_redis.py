"""A full Redis (issue 25): at maxmemory with nothing left to evict, Redis refuses every write, the workers' own
too. The workers wait it out (no exit, no restart loop; one started meanwhile waits to register), /health says
"degraded" and why, the API refuses new work with 503 before Redis is full, and when memory frees the workers
register again and solve. Real redis-server with a small maxmemory, real worker processes and API."""

from __future__ import annotations

import signal
import time

import httpx
import pytest
import redis

from tests.support.polling import poll_until_done
from tests.support.processes import Procs
from worker import store

pytestmark = pytest.mark.slow
LIMIT = "12mb"


def _fill(conn: redis.Redis) -> int:
    """Keys without a TTL (what waiting jobs are: never evicted) until Redis refuses a write."""
    n = 0
    for size in (50_000, 5_000, 500, 10):  # smaller and smaller, until even a small write is refused
        while True:
            try:
                conn.set(f"filler:{n}", "x" * size)
            except redis.exceptions.OutOfMemoryError:
                break
            n += 1
    return n


def _health(client: httpx.Client) -> dict:
    resp = client.get("/api/v1/health")
    assert resp.status_code == 200, resp.text
    return resp.json()


def _wait(check, what: str, timeout_s: float = 30.0):  # noqa: ANN001, ANN202
    deadline = time.monotonic() + timeout_s
    while True:
        out = check()
        if out:
            return out
        assert time.monotonic() < deadline, what
        time.sleep(0.2)


def test_workers_outlive_a_full_redis_and_health_says_degraded(procs: Procs) -> None:
    r = procs.redis(maxmemory=LIMIT)
    conn = r.client()
    w = procs.worker(r.url, prepare_nodes=None)
    base = procs.api(r.url, STS_CLIENT_MAX_QUEUED_JOBS="0")
    with httpx.Client(base_url=base, timeout=10) as client:
        assert _health(client)["status"] == "ok"
        # 1. within the reserve: new work is refused (503, nothing queued) while Redis still takes writes
        i = 0
        while int(conn.info("memory")["used_memory"]) < 10.5 * 2**20:  # past 12 MiB - the 2 MiB reserve
            conn.set(f"filler:reserve:{i}", "x" * 100_000)
            i += 1
        resp = client.post("/api/v1/solves", json={"num_nodes": 20, "duration_s": 1.35})
        assert resp.status_code == 503, resp.text
        assert resp.headers["content-type"] == "application/problem+json" and resp.headers["Retry-After"]
        assert resp.json()["type"].endswith("/redis-full") and "MiB" in resp.json()["detail"]
        assert conn.llen("rq:queue:sts-solves") == 0
        health = _health(client)
        assert health["status"] == "degraded" and health["redis"]["admits_new_work"] is False, health
        # 2. full: Redis refuses every write (below what it holds: evicting every key with a TTL cannot help)
        _fill(conn)
        conn.config_set("maxmemory", int(conn.info("memory")["used_memory"]) - 2**20)
        health = _health(client)
        assert health["status"] == "degraded" and health["redis"]["writable"] is False, health
        assert any("refuses writes" in p for p in health["problems"]), health
        late = procs.worker(r.url, prepare_nodes=None, wait=False)  # a replacement started while full
        time.sleep(
            12
        )  # a few heartbeats and maintenance passes of the first, registration tries of the second
        assert w.poll() is None, (procs.tmp / "worker-0.log").read_text()[-3000:]
        assert late.poll() is None, (procs.tmp / "worker-1.log").read_text()[-3000:]
        assert "Redis is full" in (procs.tmp / "worker-1.log").read_text()
        # 3. memory frees: both work on, listed and heart-beating, and solve
        conn.delete(*conn.keys("filler:*"))
        conn.config_set("maxmemory", LIMIT)
        health = _wait(
            lambda: (h := _health(client))["workers"]["live"] == 2 and h, "workers did not rejoin", 40
        )
        assert health["status"] == "ok", health
        sid = client.post("/api/v1/solves", json={"num_nodes": 20, "duration_s": 1.45}).json()["id"]
        # taken and run to its end by a worker (what the solver answers is not this test's matter)
        assert poll_until_done(client, sid, 120)["status"] in ("finished", "failed")
        assert store.runs(conn, sid) == 1 and 0 < conn.ttl(store.runs_key(sid))
    for proc in (w, late):  # and they still stop when asked (SIGINT: RQ's warm shutdown)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 0


def test_the_api_warns_at_start_about_a_redis_too_small_for_the_backlog_cap(procs: Procs) -> None:
    r = procs.redis(maxmemory="8mb")
    procs.api(r.url)
    deadline = time.monotonic() + 10
    while "is below" not in (log := (procs.tmp / "api-0.log").read_text()):
        assert time.monotonic() < deadline, log
        time.sleep(0.1)
    assert "STS_MAX_QUEUED_JOBS = 2000" in log and "503 redis-full" in log
