"""Access: API keys, the per-client rate limit, the workers' function allowlist, escaping of text."""

from __future__ import annotations

import time
from pathlib import Path

import httpx
from rq import Callback, Queue
from rq.job import Job, JobStatus
from rq.serializers import JSONSerializer

from app.schemas import ScenarioCreate
from tests.support.processes import Procs
from worker import store


def test_api_keys_guard_the_rest_api_but_not_health_or_the_pages(procs: Procs) -> None:
    r = procs.redis()
    base = procs.api(r.url, STS_API_KEYS="key-one, key-two")
    with httpx.Client(base_url=base, timeout=10) as client:
        for headers in ({}, {"X-API-Key": "wrong"}, {"X-API-Key": ""}):
            for method, path in (
                ("POST", "/api/v1/solves"),
                ("GET", "/api/v1/solves/" + "0" * 64),
                ("GET", "/api/v1/presets"),
                ("GET", "/api/v1/compare?ids=x"),
            ):
                resp = client.request(method, path, json={} if method == "POST" else None, headers=headers)
                assert resp.status_code == 401, (method, path, headers, resp.text)
                assert resp.headers["content-type"] == "application/problem+json"
                assert resp.json()["type"].endswith("/unauthorized")
                assert "key-one" not in resp.text
        ok = {"X-API-Key": "key-two"}
        assert client.post("/api/v1/solves", json={"num_nodes": 20}, headers=ok).status_code == 202
        assert client.get("/api/v1/presets", headers=ok).status_code == 200
        assert client.get("/api/v1/solves/" + "0" * 64, headers=ok).status_code == 404
        assert client.get("/api/v1/health").status_code == 200  # open: probes carry no key
        assert client.get("/").status_code == 200  # the pages are static; their API calls carry the key
        doc = client.get("/openapi.json").json()
        assert doc["components"]["securitySchemes"]["ApiKey"] == {
            "type": "apiKey",
            "in": "header",
            "name": "X-API-Key",
            "description": "one of the keys in STS_API_KEYS",
        }
        assert doc["paths"]["/api/v1/solves"]["post"]["security"] == [{"ApiKey": []}]
        assert "security" not in doc["paths"]["/api/v1/health"]["get"]


def test_submissions_are_rate_limited_per_client_with_429_and_retry_after(procs: Procs) -> None:
    r = procs.redis()
    conn = r.client()
    base = procs.api(r.url, STS_RATE_LIMIT_PER_MIN="3", STS_API_KEYS="alice,bob")
    cached = ScenarioCreate.model_validate({"num_nodes": 20, "duration_s": 2.4})
    store.write_result(conn, cached.scenario_id(), store.dumps({"scenario_id": cached.scenario_id()}))
    alice, bob = {"X-API-Key": "alice"}, {"X-API-Key": "bob"}
    with httpx.Client(base_url=base, timeout=10) as client:
        for i in range(3):
            resp = client.post(
                "/api/v1/solves", json={"num_nodes": 20, "duration_s": 1.0 + i / 10}, headers=alice
            )
            assert resp.status_code == 202, resp.text
        over = client.post("/api/v1/solves", json={"num_nodes": 20, "duration_s": 1.9}, headers=alice)
        assert over.status_code == 429, over.text
        assert over.headers["content-type"] == "application/problem+json"
        assert 1 <= int(over.headers["Retry-After"]) <= 60
        assert over.json()["type"].endswith("/rate-limited")
        # cache hits are not limited; another client has its own budget
        assert client.post("/api/v1/solves", json=cached.model_dump(), headers=alice).status_code == 200
        assert (
            client.post("/api/v1/solves", json={"num_nodes": 20, "duration_s": 1.9}, headers=bob).status_code
            == 202
        )
    # the refused submission enqueued nothing
    assert Queue("sts-solves", connection=conn).count == 4


def test_workers_refuse_any_function_but_the_solve_task(procs: Procs, tmp_path: Path) -> None:
    r = procs.redis()
    conn = r.client()
    marker = tmp_path / "pwned"
    queue = Queue("sts-solves", connection=conn, serializer=JSONSerializer)
    # What anyone able to write to Redis could enqueue: JSON naming a function by import path.
    evil = queue.enqueue_call("os.system", args=(f"touch {marker}",), job_id="evil")
    evil_callback = queue.enqueue_call(
        "builtins.print", args=("hello",), job_id="evil-callback", on_failure=Callback("os.abort")
    )
    procs.worker(r.url, prepare_nodes=None)
    deadline = time.monotonic() + 120  # a hang guard
    for job_id in (evil.id, evil_callback.id):
        while Job.fetch(job_id, connection=conn, serializer=JSONSerializer).get_status() != JobStatus.FAILED:
            assert time.monotonic() < deadline, "the job was not refused"
            time.sleep(0.1)
        job = Job.fetch(job_id, connection=conn, serializer=JSONSerializer)
        assert "not on the worker's allowlist" in (job.latest_result().exc_string or "")
    time.sleep(0.5)
    assert not marker.exists()  # never executed
    assert Queue("sts-solves", connection=conn).count == 0  # and not retried


def test_text_is_data_never_markup(procs: Procs) -> None:
    r = procs.redis()
    base = procs.api(r.url)
    label = '<img src=x onerror="alert(1)"></script>'
    with httpx.Client(base_url=base, timeout=10) as client:
        resp = client.post("/api/v1/solves", json={"num_nodes": 20, "label": label})
        assert resp.status_code == 202
        assert resp.headers["content-type"] == "application/json"
        assert resp.headers["x-content-type-options"] == "nosniff"
        bad = client.post("/api/v1/solves", json={"num_nodes": 20, "label": label * 3})  # too long: 422
        assert bad.status_code == 422
        assert bad.headers["content-type"] == "application/problem+json"
        assert bad.headers["x-content-type-options"] == "nosniff"
        page = client.get("/")
        assert page.headers["x-content-type-options"] == "nosniff"
        forged = client.post(
            "/api/v1/solves", json={"num_nodes": 20, "label": "ok\n12:00:00 worker: Job OK (fake)"}
        )
        assert forged.status_code == 422, forged.text  # a control character: it cannot forge log lines
        assert forged.json()["errors"][0]["field"] == "label"
        job = Job.fetch(resp.json()["id"], connection=r.client(), serializer=JSONSerializer)
        assert "onerror" not in (job.description or "")  # the shared job carries no label at all
