"""Redis under the service's own configuration (worker.serve.redis_server_args): AOF restart, outage, access."""

from __future__ import annotations

import signal
import time

import httpx
import pytest
import redis

from tests.support.polling import poll_until_done
from tests.support.processes import Procs
from worker import store
from worker.serve import redis_server_args


def test_the_service_redis_listens_on_loopback_only_with_volatile_lru_and_aof_when_persistent() -> None:
    args = redis_server_args(6400, "/tmp/x", persistent=True, maxmemory="1gb")
    bind = args[args.index("--bind") + 1 : args.index("--protected-mode")]
    assert bind == ["127.0.0.1", "-::1"]  # loopback only; ::1 where the machine has IPv6
    assert args[args.index("--protected-mode") + 1] == "yes"
    # only keys with a TTL (the results: a cache) are evicted under maxmemory, never the queue or a queued job
    assert args[args.index("--maxmemory-policy") + 1] == "volatile-lru"
    assert args[args.index("--maxmemory") + 1] == "1gb"
    assert args[args.index("--appendonly") + 1] == "yes"
    assert "--requirepass" not in args
    assert redis_server_args(6400, "/tmp/x", persistent=False)[-1] == "no"  # ephemeral: no AOF
    assert redis_server_args(6400, "/tmp/x", False, password="pw")[-2:] == ["--requirepass", "pw"]


def test_redis_takes_a_password_when_configured_and_the_api_uses_it(procs: Procs) -> None:
    r = procs.redis(password="s3cret pw")
    with pytest.raises(redis.exceptions.AuthenticationError):
        redis.Redis(port=r.port).ping()
    assert r.client().ping()
    config = r.client().config_get("bind")["bind"]
    assert config.split() == ["127.0.0.1", "-::1"]
    # The API gets the password apart from the URL (STS_REDIS_PASSWORD), as compose or a secret store would pass it.
    base = procs.api(f"redis://127.0.0.1:{r.port}/0", STS_REDIS_PASSWORD="s3cret pw")
    with httpx.Client(base_url=base, timeout=10) as client:
        assert client.get("/api/v1/health").status_code == 200
    assert store.with_password("redis://127.0.0.1:1/0", "a b") == "redis://:a%20b@127.0.0.1:1/0"
    assert store.redacted("redis://:secret@127.0.0.1:1/0") == "redis://:***@127.0.0.1:1/0"


@pytest.mark.slow
def test_queued_and_finished_work_survives_a_redis_restart_and_the_api_answers_503_meanwhile(
    procs: Procs,
) -> None:
    r = procs.redis(persistent=True)
    w = procs.worker(r.url)
    base = procs.api(r.url, STS_REDIS_TIMEOUT_S="0.5")
    with httpx.Client(base_url=base, timeout=10) as client:
        done = client.post("/api/v1/solves", json={"num_nodes": 20, "label": "before the restart"}).json()[
            "id"
        ]
        assert poll_until_done(client, done, 120)["status"] == "finished"
        w.send_signal(signal.SIGTERM)  # no worker: the next submission stays queued
        assert w.wait(timeout=30) == 0
        queued = client.post("/api/v1/solves", json={"num_nodes": 20, "duration_s": 2.2}).json()["id"]
        assert client.get(f"/api/v1/solves/{queued}").json()["status"] == "queued"
        time.sleep(1.5)  # appendfsync everysec: what was written a second ago is on disk

        r.stop(signal.SIGKILL)  # a crash, not a clean shutdown
        for method, path, body in (
            ("GET", "/api/v1/health", None),
            ("GET", f"/api/v1/solves/{done}", None),
            ("POST", "/api/v1/solves", {"num_nodes": 20}),
        ):
            resp = client.request(method, path, json=body)
            assert resp.status_code == 503, (path, resp.text)
            assert resp.headers["content-type"] == "application/problem+json"
            assert int(resp.headers["Retry-After"]) >= 1
            assert resp.json()["type"].endswith("/redis-unavailable")

        r.start()  # same port, same directory: the AOF is loaded
        deadline = time.monotonic() + 120  # a hang guard, not a recovery-time target
        while client.get("/api/v1/health").status_code != 200:  # the API recovers by itself
            assert time.monotonic() < deadline, "the API did not recover after Redis came back"
            time.sleep(0.2)
        survived = client.get(f"/api/v1/solves/{done}").json()
        assert survived["status"] == "finished" and survived["result"]["scenario_id"] == done
        assert client.get(f"/api/v1/solves/{queued}").json()["status"] == "queued"
        assert client.get("/api/v1/health").json()["queue"]["length"] == 1

        procs.worker(r.url)  # a worker again: the queued job survived and now runs
        assert poll_until_done(client, queued, 120)["status"] == "finished"
    conn = r.client()
    assert store.runs(conn, done) == 1 and store.runs(conn, queued) == 1


@pytest.mark.slow
def test_workers_ride_out_a_redis_crash_and_take_the_next_job(procs: Procs) -> None:
    r = procs.redis(persistent=True)
    w = procs.worker(r.url)
    base = procs.api(r.url, STS_REDIS_TIMEOUT_S="0.5")
    r.stop(signal.SIGKILL)
    time.sleep(3)  # the worker's dequeue fails and it retries with backoff
    r.start()
    with httpx.Client(base_url=base, timeout=10) as client:
        deadline = time.monotonic() + 120  # a hang guard, not a recovery-time target
        while client.get("/api/v1/health").status_code != 200:
            assert time.monotonic() < deadline, "the API did not recover after Redis came back"
            time.sleep(0.2)
        sid = client.post("/api/v1/solves", json={"num_nodes": 20, "duration_s": 2.3}).json()["id"]
        assert poll_until_done(client, sid, 60)["status"] == "finished"
    assert w.poll() is None  # the same worker process, never restarted
