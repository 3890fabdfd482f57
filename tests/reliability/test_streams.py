"""Event streams are capped (issue 25): each open stream polls Redis, so one client may hold at most
STS_SSE_MAX_PER_CLIENT (429) and the service STS_SSE_MAX_TOTAL (503), both problem+json with Retry-After; a closed
stream gives its place back. And /health's 503 names no Redis host or port. Real redis-server and API, no worker
(the solve stays queued, so its stream stays open)."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager

import httpx

from tests.support.processes import Procs
from worker.serve import free_port

PROBLEM = "application/problem+json"


@contextmanager
def _stream(client: httpx.Client, sid: str, key: str) -> Iterator[httpx.Response]:
    with client.stream("GET", f"/api/v1/solves/{sid}/events", headers={"X-API-Key": key}) as resp:
        lines = resp.iter_lines()  # kept while the stream is held (a dropped iterator closes the response)
        if resp.status_code == 200:
            next(lines)  # the first event: the stream is open and holds its place
        yield resp
        del lines


def test_streams_are_capped_per_client_and_in_all_and_a_closed_one_frees_its_place(procs: Procs) -> None:
    r = procs.redis()
    base = procs.api(r.url, STS_API_KEYS="k1,k2", STS_SSE_MAX_PER_CLIENT="2", STS_SSE_MAX_TOTAL="3")
    with httpx.Client(base_url=base, timeout=10) as client:
        scenario = {"num_nodes": 20, "duration_s": 1.5}
        sid = client.post("/api/v1/solves", json=scenario, headers={"X-API-Key": "k1"}).json()["id"]
        with ExitStack() as open_streams:
            first = open_streams.enter_context(_stream(client, sid, "k1"))
            second = open_streams.enter_context(_stream(client, sid, "k1"))
            assert first.status_code == second.status_code == 200
            with _stream(client, sid, "k1") as third:
                assert third.status_code == 429
                assert third.headers["content-type"] == PROBLEM and int(third.headers["Retry-After"]) >= 1
                third.read()
                assert "STS_SSE_MAX_PER_CLIENT" in third.json()["detail"]
            other = open_streams.enter_context(_stream(client, sid, "k2"))
            assert other.status_code == 200  # another client has its own share, up to the total
            with _stream(client, sid, "k2") as over:
                assert over.status_code == 503
                assert over.headers["content-type"] == PROBLEM and int(over.headers["Retry-After"]) >= 1
                over.read()
                assert over.json()["type"].endswith("/stream-cap-total")
            health = client.get("/api/v1/health").json()
            assert health["limits"]["sse_max_per_client"] == 2 and health["limits"]["sse_max_total"] == 3
        # all closed: their places come back (the server sees the disconnects)
        deadline = time.monotonic() + 15
        while True:
            with _stream(client, sid, "k1") as again, _stream(client, sid, "k1") as again2:
                if again.status_code == again2.status_code == 200:
                    break
            assert time.monotonic() < deadline, "closed streams kept their places"
            time.sleep(0.5)


def test_health_answers_503_without_naming_the_redis_host_or_port(procs: Procs) -> None:
    port = free_port()  # nothing listens there
    base = procs.api(f"redis://127.0.0.1:{port}/0", STS_REDIS_TIMEOUT_S="0.3")
    with httpx.Client(base_url=base, timeout=10) as client:
        for path in ("/api/v1/health", "/api/v1/solves/" + "0" * 64):
            resp = client.get(path)
            assert resp.status_code == 503, resp.text
            assert resp.headers["content-type"] == PROBLEM and resp.headers["Retry-After"]
            assert str(port) not in resp.text and "127.0.0.1" not in resp.text, resp.text
            assert resp.json()["type"].endswith("/redis-unavailable")
