"""Fair shares and bounded work (real uvicorn and redis-server; a real worker where a solve must run):

- the rate limit is keyed on the address unless the key is a configured one: rotating X-API-Key values buys nothing;
- every route that creates work is limited (solves, studies by their new points, sensitivity, convergence), and a
  study is admitted whole or refused whole, before anything is queued;
- a per-client cap on queued work (429) and a global cap on the backlog (503), both with Retry-After;
- /health reports every queue state, deferred included.
"""

from __future__ import annotations

import httpx
import pytest
from rq import Queue

from app.schemas import ScenarioCreate
from tests.support.polling import poll_until_done
from tests.support.processes import Procs
from worker import store


def _fake_finished(conn, body: dict) -> str:
    """A finished result as the worker stores it, enough for the routes that start from a finished solve."""
    sc = ScenarioCreate.model_validate(body)
    sid = sc.scenario_id()
    store.write_result(conn, sid, store.dumps({"scenario": sc.canonical(), "scenario_id": sid}))
    return sid


def test_rotating_unconfigured_keys_hits_the_limit_on_every_route_that_creates_work(procs: Procs) -> None:
    r = procs.redis()
    conn = r.client()
    base = procs.api(r.url, STS_RATE_LIMIT_PER_MIN="5", STS_CLIENT_MAX_QUEUED_JOBS="0")
    done = _fake_finished(conn, {"num_nodes": 20, "duration_s": 2.33})
    with httpx.Client(base_url=base, timeout=10) as client:
        codes = [
            client.post(
                "/api/v1/solves",
                json={"num_nodes": 20, "duration_s": 1.0 + i / 100},
                headers={"X-API-Key": f"rot-{i}"},
            ).status_code
            for i in range(12)
        ]
        assert codes == [202] * 5 + [429] * 7, codes
        queued = Queue("sts-solves", connection=conn).count
        assert queued == 5
        # a study is charged its new points at once: refused whole, nothing stored or queued, a clear answer
        study = client.post(
            "/api/v1/studies",
            json={
                "base": {"num_nodes": 20},
                "sweep": [{"field": "duration_s", "start": 1, "stop": 2, "num": 10}],
            },
            headers={"X-API-Key": "rot-study"},
        )
        assert study.status_code == 429, study.text
        assert study.headers["content-type"] == "application/problem+json" and study.headers["Retry-After"]
        assert "adds 10" in study.json()["detail"]
        assert not list(conn.scan_iter("sts:study:*"))
        assert Queue("sts-solves", connection=conn).count == queued
        # sensitivity and convergence create work too
        for path in (f"/api/v1/solves/{done}/sensitivity", f"/api/v1/solves/{done}/convergence"):
            resp = client.post(path, headers={"X-API-Key": "rot-x"})
            assert resp.status_code == 429, (path, resp.status_code, resp.text)
        assert Queue("sts-solves", connection=conn).count == queued
        # GETs and cache hits are never limited
        assert client.post("/api/v1/solves", json={"num_nodes": 20, "duration_s": 2.33}).status_code == 200


def test_the_global_backlog_cap_answers_503_and_health_reports_every_queue_state(procs: Procs) -> None:
    r = procs.redis()
    conn = r.client()
    base = procs.api(r.url, STS_API_KEYS="alice,bob", STS_CLIENT_MAX_QUEUED_JOBS="4", STS_MAX_QUEUED_JOBS="6")
    alice, bob = {"X-API-Key": "alice"}, {"X-API-Key": "bob"}
    with httpx.Client(base_url=base, timeout=10) as client:

        def post(i: int, who: dict) -> httpx.Response:
            return client.post(
                "/api/v1/solves", json={"num_nodes": 20, "duration_s": 1 + i / 100}, headers=who
            )

        assert [post(i, alice).status_code for i in range(6)] == [202] * 4 + [429] * 2
        over = post(5, alice)
        assert over.json()["type"].endswith("/queue-cap") and int(over.headers["Retry-After"]) >= 1
        # the same scenario again joins its queued job: not charged, not refused
        assert post(0, alice).status_code == 202
        assert [post(10 + i, bob).status_code for i in range(3)] == [202, 202, 503]
        busy = post(20, bob)
        assert busy.json()["type"].endswith("/busy") and int(busy.headers["Retry-After"]) >= 1
        # /health names every queue state (deferred: warm-started study points waiting for their seed)
        health = client.get("/api/v1/health").json()
        assert health["queue"]["queued"] == 6 and health["queue"]["length"] == 6
        for state in ("started", "deferred", "scheduled", "failed", "finished", "waiting"):
            assert state in health["queue"], health
        assert health["queue"]["waiting"] == 6
        assert health["limits"]["max_queued_jobs"] == 6
    assert Queue("sts-solves", connection=conn).count == 6


@pytest.mark.slow
def test_a_flood_from_one_client_stops_at_its_cap_while_another_clients_solve_runs(procs: Procs) -> None:
    r = procs.redis()
    procs.worker(r.url)
    base = procs.api(r.url, STS_API_KEYS="flood,other", STS_CLIENT_MAX_QUEUED_JOBS="5")
    with httpx.Client(base_url=base, timeout=10) as client:
        codes = [
            client.post(
                "/api/v1/solves",
                json={"num_nodes": 20, "duration_s": 1.0 + i / 50, "seat_height_pct": 110},
                headers={"X-API-Key": "flood"},
            ).status_code
            for i in range(40)
        ]
        assert codes.count(202) <= 6 and codes.count(429) >= 34, codes
        mine = client.post("/api/v1/solves", json={"num_nodes": 20, "trunk_flexion_deg": 12},
                           headers={"X-API-Key": "other"})  # fmt: skip
        assert mine.status_code == 202, mine.text
        body = poll_until_done(
            httpx.Client(base_url=base, timeout=10, headers={"X-API-Key": "other"}), mine.json()["id"], 120
        )
        assert body["status"] == "finished"
        # once the flood's jobs have ended, its cap frees up again
        again = client.post(
            "/api/v1/solves", json={"num_nodes": 20, "duration_s": 2.35}, headers={"X-API-Key": "flood"}
        )
        assert again.status_code == 202, again.text
