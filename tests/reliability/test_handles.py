"""Client handles under memory pressure (issue 25): a study's record and a capability question's definition are
held (no TTL: volatile-lru never evicts them) while their work is queued or running, and get their TTL when it
ends; Redis full of evictable results evicts those, never a handle in use. Real redis-server with a small
maxmemory, the API, and a real worker for the part that ends a study."""

from __future__ import annotations

import time

import httpx
import pytest
from rq.job import Job
from rq.serializers import JSONSerializer

from app.study_store import study_key
from tests.support.polling import wait_study
from tests.support.processes import Procs
from worker import store
from worker.settings import WorkerSettings

pytestmark = pytest.mark.slow
LIMIT_MB = 24
STUDY = {
    "base": {"num_nodes": 20, "duration_s": 1.5},
    "sweep": [{"field": "duration_s", "values": [1.4, 1.6]}],
    "warm_start": False,
}
QUESTION = {
    "question": "lowest_seat",
    "base": {"num_nodes": 20, "duration_s": 1.5, "knee_strength_pct": 33},
    "max_probes": 3,
}


def test_handles_in_use_are_never_evicted_and_get_their_ttl_when_their_work_ends(procs: Procs) -> None:
    r = procs.redis(maxmemory=f"{LIMIT_MB}mb")
    conn = r.client()
    with httpx.Client(base_url=procs.api(r.url, STS_CLIENT_MAX_QUEUED_JOBS="0"), timeout=10) as client:
        study = client.post("/api/v1/studies", json=STUDY)
        question = client.post("/api/v1/capabilities", json=QUESTION)
        assert study.status_code == 202, study.text[:1500]
        assert question.status_code == 202, question.text[:1500]
        study_id, cid = study.json()["id"], question.json()["id"]
        assert conn.ttl(study_key(study_id)) == -1 and conn.ttl(store.capability_key(cid)) == -1  # held
        # results as the workers store them (with their TTL), 100 kB each: 3 x the memory limit
        blob, ttl = "x" * 100_000, WorkerSettings().result_ttl_s
        for i in range(3 * LIMIT_MB * 10):
            store.write_result(conn, f"{i:064x}", store.dumps({"pad": blob}), ttl)
        assert int(conn.info()["evicted_keys"]) > 0
        assert client.get(f"/api/v1/studies/{study_id}").status_code == 200
        assert client.get(f"/api/v1/capabilities/{cid}").json()["status"] == "queued"
        # the question's search ends (here: canceled, as an operator would): read, its definition is released
        Job.fetch(cid, connection=conn, serializer=JSONSerializer).cancel()
        assert client.get(f"/api/v1/capabilities/{cid}").json()["status"] == "failed"
        assert 0 < conn.ttl(store.capability_key(cid)) <= ttl
        assert conn.zscore(store.HANDLES_KEY, store.capability_key(cid)) is None
        # the study's points end on a worker: read when done, its record is released too
        procs.worker(r.url, prepare_nodes=None)
        assert wait_study(client, study_id, 240)["status"] in ("finished", "failed")
        assert 0 < conn.ttl(study_key(study_id)) <= ttl
        assert conn.zscore(store.HANDLES_KEY, study_key(study_id)) is None


def test_a_handle_nobody_reads_again_is_released_after_its_backstop(procs: Procs) -> None:
    r = procs.redis()
    conn = r.client()
    conn.set("sts:study:" + "a" * 64, "{}")
    store.hold_handle(conn, "sts:study:" + "a" * 64, time.time() - 1)
    conn.set("sts:study:" + "b" * 64, "{}")
    store.hold_handle(conn, "sts:study:" + "b" * 64, time.time() + 3600)
    assert store.release_overdue_handles(conn, 600, time.time()) == 1
    assert 0 < conn.ttl("sts:study:" + "a" * 64) <= 600
    assert conn.ttl("sts:study:" + "b" * 64) == -1
