"""A capability question is admitted and charged by the solves it may make, and keeps to a stated time budget
(issue 25): it counts max_probes + 1 solves (doubled for least_assistance: each assisted probe also solves its
unassisted twin) against the client's rate and cap, and no probe starts after STS_CAPABILITY_TIME_BUDGET_S (the
answer then says so and is uncertain; RQ's timeout follows from the budget). Real redis-server, API and worker."""

from __future__ import annotations

import time

import httpx
import pytest
from rq.job import Job
from rq.serializers import JSONSerializer

from tests.support.polling import poll_until_done, wait_capability
from tests.support.processes import Procs
from worker import store


def _ask(client: httpx.Client, question: str, strength: float, probes: int) -> httpx.Response:
    body = {
        "question": question,
        "base": {"num_nodes": 20, "duration_s": 1.5, "knee_strength_pct": strength},
        "max_probes": probes,
    }
    return client.post("/api/v1/capabilities", json=body)


def test_a_question_is_charged_the_solves_it_may_make(procs: Procs) -> None:
    r = procs.redis()
    with httpx.Client(base_url=procs.api(r.url, STS_RATE_LIMIT_PER_MIN="14"), timeout=10) as client:
        assert _ask(client, "lowest_seat", 41, 3).status_code == 202  # 3 probes + the evidence: 4
        assert _ask(client, "least_assistance", 42, 4).status_code == 202  # (4 + 1) x 2: 10, 14 in all
        refused = _ask(client, "lowest_seat", 43, 3)
        assert refused.status_code == 429, refused.text
        assert (
            refused.headers["content-type"] == "application/problem+json" and refused.headers["Retry-After"]
        )
        assert "this request adds 4" in refused.json()["detail"], refused.json()
        solve = {"num_nodes": 20, "duration_s": 1.5}
        assert client.post("/api/v1/solves", json=solve).status_code == 429  # the minute is spent
    # a question heavier than the whole limit is charged the limit: admitted alone, never refused for ever
    r2 = procs.redis(name="redis-2")
    with httpx.Client(base_url=procs.api(r2.url, STS_RATE_LIMIT_PER_MIN="5"), timeout=10) as client:
        assert _ask(client, "least_assistance", 44, 20).status_code == 202
        assert client.post("/api/v1/solves", json={"num_nodes": 20, "duration_s": 1.5}).status_code == 429


@pytest.mark.slow
def test_a_question_keeps_to_its_time_budget(procs: Procs) -> None:
    r = procs.redis()
    conn = r.client()
    procs.worker(r.url, prepare_nodes=None)
    with httpx.Client(base_url=procs.api(r.url, STS_CAPABILITY_TIME_BUDGET_S="0.5"), timeout=10) as client:
        resp = _ask(client, "lowest_seat", 30, 12)
        assert resp.status_code == 202, resp.text
        cid = resp.json()["id"]
        job = Job.fetch(cid, connection=conn, serializer=JSONSerializer)
        assert (
            job.timeout is not None and job.timeout <= 1 + 2 * 120 + 900
        )  # the budget's, not 12 x 2 x 120 + 900
        body = wait_capability(client, cid, 300)[-1]
        assert body["status"] == "finished", body
        result = body["result"]
        # 0.5 s: less than a probe needs to start (1 s), so no probe that is not cached starts
        assert result["budget"]["time_budget_s"] == 0.5 and result["budget"]["exhausted"] is True, result[
            "budget"
        ]
        assert result["budget"]["probes_not_started"] >= 1 and result["certain"] is False
        assert result["budget"]["spent_s"] < 5
        assert all(p["verdict"] == "not_found_in_budget" for p in result["probes"]), result["probes"]


@pytest.mark.slow
def test_long_jobs_leave_one_worker_to_the_solves(procs: Procs) -> None:
    r = procs.redis()
    conn = r.client()
    procs.worker(r.url, prepare_nodes=None)
    procs.worker(r.url, prepare_nodes=None)
    # two workers: one long-job slot, here held by another question (a lease that does not lapse in this test)
    conn.zadd(store.LONG_RUNNING_KEY, {"f" * 64: time.time() + 3600})
    with httpx.Client(base_url=procs.api(r.url), timeout=10) as client:
        cid = _ask(client, "lowest_seat", 31, 3).json()["id"]
        sid = client.post("/api/v1/solves", json={"num_nodes": 20, "duration_s": 1.55}).json()["id"]
        assert poll_until_done(client, sid, 180)["status"] in (
            "finished",
            "failed",
        )  # a worker took the solve
        assert client.get(f"/api/v1/capabilities/{cid}").json()["status"] == "queued"  # the question waited
        conn.zrem(store.LONG_RUNNING_KEY, "f" * 64)  # the other question ends: this one runs
        assert wait_capability(client, cid, 300)[-1]["status"] == "finished"
        deadline = time.monotonic() + 10  # its slot is given back once the worker has recorded the job's end
        while conn.zcard(store.LONG_RUNNING_KEY):
            assert time.monotonic() < deadline, conn.zrange(store.LONG_RUNNING_KEY, 0, -1)
            time.sleep(0.1)


def test_a_sensitivity_is_charged_its_re_solves(procs: Procs) -> None:
    from app.api.routes.sensitivity import SENSITIVITY_PARAMETERS, SENSITIVITY_SOLVES
    from solver.sensitivity import parameters

    assert SENSITIVITY_PARAMETERS == len(parameters())  # the one count the API may not import (layering)
    r = procs.redis()
    conn = r.client()
    sid = "e" * 64  # a finished solve, as a worker stores it (the route reads its scenario and id)
    scenario = {"num_nodes": 30, "duration_s": 1.5}
    store.write_result(conn, sid, store.dumps({"scenario": scenario, "scenario_id": sid}), 600)
    base = procs.api(r.url, STS_RATE_LIMIT_PER_MIN=str(SENSITIVITY_SOLVES))
    with httpx.Client(base_url=base, timeout=10) as client:
        assert client.post(f"/api/v1/solves/{sid}/sensitivity").status_code == 202
        refused = client.post("/api/v1/solves", json={"num_nodes": 30, "duration_s": 1.5})
        assert refused.status_code == 429, refused.text  # the minute went to the sensitivity's 57 solves


def test_a_client_holds_at_most_its_share_of_the_long_job_slots(procs: Procs) -> None:
    from worker.runner import give_back_long_slot, slots_per_client, take_long_slot

    conn = procs.redis().client()
    assert [slots_per_client(n) for n in (1, 2, 3, 4, 5)] == [1, 1, 2, 2, 3]
    # four workers: three slots, two a client
    assert take_long_slot(conn, "a1", "ip:a", 3) and take_long_slot(conn, "a2", "ip:a", 3)
    assert not take_long_slot(conn, "a3", "ip:a", 3)  # a's share is taken: b's questions are not kept waiting
    assert take_long_slot(conn, "b1", "ip:b", 3)
    assert not take_long_slot(conn, "b2", "ip:b", 3)  # every slot is taken
    assert take_long_slot(conn, "a1", "ip:a", 3)  # a job holding its slot keeps it (a heartbeat's look)
    give_back_long_slot(conn, "a1")
    assert take_long_slot(conn, "a3", "ip:a", 3)
    # a lease that lapsed (its worker was killed) frees its slot and its owner
    conn.zadd(store.LONG_RUNNING_KEY, {"b1": time.time() - 1})
    assert take_long_slot(conn, "b2", "ip:b", 3)
    assert conn.hget(store.LONG_OWNERS_KEY, "b1") is None
