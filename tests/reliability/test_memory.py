"""Bounded memory: Redis runs with the service's maxmemory and volatile-lru; results (with their TTL) are the cache
that gets evicted, the queue and queued jobs (no TTL) never are. Against a real redis-server with a small limit."""

from __future__ import annotations

import httpx
import pytest
from rq import Queue
from rq.job import Job

from tests.support.polling import poll_until_done
from tests.support.processes import Procs
from worker import store
from worker.settings import WorkerSettings

pytestmark = pytest.mark.slow
LIMIT_MB = 24


def test_memory_stays_under_the_limit_results_are_evicted_and_no_queued_job_is_lost(procs: Procs) -> None:
    r = procs.redis(maxmemory=f"{LIMIT_MB}mb")
    conn = r.client()
    assert conn.config_get("maxmemory-policy")["maxmemory-policy"] == "volatile-lru"
    base = procs.api(r.url, STS_CLIENT_MAX_QUEUED_JOBS="0")
    with httpx.Client(base_url=base, timeout=10) as client:
        queued = [
            client.post("/api/v1/solves", json={"num_nodes": 20, "duration_s": 1.0 + i / 20}).json()["id"]
            for i in range(12)
        ]
        # results as the workers store them (with STS_RESULT_TTL_S), 100 kB each: 3 x the memory limit
        ttl = WorkerSettings().result_ttl_s
        assert ttl > 0
        blob = "x" * 100_000
        peak = 0
        for i in range(3 * LIMIT_MB * 10):
            store.write_result(conn, f"{i:064x}", store.dumps({"pad": blob}), ttl)
            if i % 20 == 0:
                peak = max(peak, int(conn.info("memory")["used_memory"]))
        info = conn.info()
        assert int(info["evicted_keys"]) > 0
        assert max(peak, int(info["used_memory"])) <= LIMIT_MB * 1024 * 1024 * 1.05, peak
        assert sum(1 for _ in conn.scan_iter("sts:result:*")) < 3 * LIMIT_MB * 10
        # not one queued job was evicted: the queue and every job record are intact
        q = Queue("sts-solves", connection=conn)
        assert q.count == len(queued)
        assert all(conn.exists(Job.key_for(sid)) for sid in queued)
        assert client.get("/api/v1/health").json()["queue"]["waiting"] == len(queued)
        # and they all run once a worker comes
        procs.worker(r.url)
        for sid in queued:
            assert poll_until_done(client, sid, 180)["status"] == "finished"
            assert 0 < conn.ttl(store.result_key(sid)) <= ttl  # a real result carries its TTL
