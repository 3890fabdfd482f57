"""The smaller points of issue 13 against the real server (uvicorn + redis-server): a null byte in a static path,
405 with a real Allow header, HEAD on the API's GET routes (the event stream's included), -0.0 == 0.0,
result.json documented as an object, slow clients closed by the server."""

from __future__ import annotations

import socket

import httpx
import pytest
from rq import Queue

from tests.support.polling import poll_until_done
from tests.support.processes import Procs
from worker import store


def test_null_bytes_methods_head_and_negative_zero(procs: Procs) -> None:
    r = procs.redis()
    conn = r.client()
    with httpx.Client(base_url=procs.api(r.url), timeout=10) as client:
        for method in ("GET", "HEAD"):
            for path in ("/static/app.css%00", "/static/%00", "/static/x%00.js"):
                resp = client.request(method, path)
                assert resp.status_code == 404, (method, path, resp.status_code)
        for method, path, allowed in (
            ("DELETE", "/api/v1/solves", {"POST"}),
            ("PUT", "/api/v1/health", {"GET", "HEAD"}),
            ("POST", "/api/v1/presets", {"GET", "HEAD"}),
            ("DELETE", "/api/v1/solves/" + "0" * 64, {"GET", "HEAD"}),
            ("PUT", "/api/v1/solves/" + "0" * 64 + "/convergence", {"GET", "HEAD", "POST"}),
            ("POST", "/api/v1/solves/" + "0" * 64 + "/events", {"GET", "HEAD"}),
        ):
            resp = client.request(method, path)
            assert resp.status_code == 405, (method, path, resp.status_code)
            assert set(resp.headers["allow"].split(", ")) == allowed, (path, resp.headers["allow"])
        for path in ("/api/v1/health", "/api/v1/presets", "/openapi.json"):
            get, head = client.get(path), client.head(path)
            assert head.status_code == get.status_code == 200, (path, head.status_code)
            assert head.content == b"" and head.headers["content-type"] == get.headers["content-type"]
        head = client.head("/api/v1/solves/" + "0" * 64)
        assert head.status_code == 404 and head.content == b""

        ids = {
            client.post("/api/v1/solves", json={"num_nodes": 20, "trunk_flexion_deg": z}).json()["id"]
            for z in (0, 0.0, -0.0)
        }
        assert len(ids) == 1, ids
        assert Queue("sts-solves", connection=conn).count == 1
        _head_of_the_event_stream(client, ids.pop())
        study = {
            "base": {"num_nodes": 20},
            "sweep": [{"field": "trunk_flexion_deg", "values": [-0.0, 0.0, 5]}],
        }
        body = client.post("/api/v1/studies", json=study).json()
        assert [pt["values"]["trunk_flexion_deg"] for pt in body["points"]] == [0, 5]

        doc = client.get("/openapi.json").json()
        media = doc["paths"]["/api/v1/solves/{solve_id}/result.json"]["get"]["responses"]["200"]["content"]
        assert media["application/json"]["schema"]["type"] == "object"


def _head_of_the_event_stream(client: httpx.Client, sid: str) -> None:
    """HEAD answers as the GET would, without a body and without holding a stream open: the solve stays queued
    (no worker), so a GET's stream would run for STS_SSE_MAX_DURATION_S."""
    events = f"/api/v1/solves/{sid}/events"
    head = client.head(events)
    assert head.status_code == 200 and head.content == b"", (head.status_code, head.text[:200])
    with client.stream("GET", events) as get:
        assert get.status_code == 200
        assert (
            head.headers["content-type"] == get.headers["content-type"] == "text/event-stream; charset=utf-8"
        )
        assert head.headers["cache-control"] == get.headers["cache-control"] == "no-cache"
    # the connection is free at once: the server holds no stream for the HEAD
    assert client.get("/api/v1/health", timeout=5).status_code == 200
    unknown = client.head("/api/v1/solves/" + "0" * 64 + "/events")
    assert unknown.status_code == 404 and unknown.content == b""


def _closed_by_the_server(port: int, payload: bytes, give_up_s: float) -> tuple[bool, bytes]:
    """Send `payload` (an incomplete request) and read until the server closes the connection: (whether it did
    before we gave up after `give_up_s` of silence, what it sent). `give_up_s` is a hang guard, far above the
    server's read timeout: the outcome is who closed the connection, not how soon."""
    with socket.create_connection(("127.0.0.1", port), timeout=give_up_s) as sock:
        if payload:
            sock.sendall(payload)
        got = b""
        try:
            while chunk := sock.recv(4096):
                got += chunk
        except TimeoutError:
            return False, got  # still open when we gave up
        return True, got


def test_slow_clients_are_closed_by_the_server(procs: Procs) -> None:
    r = procs.redis()
    base = procs.api(r.url, STS_REQUEST_READ_TIMEOUT_S="1")
    port = int(base.rsplit(":", 1)[1])
    slow_headers = b"GET /api/v1/health HTTP/1.1\r\nHost: x\r\nX-Slow: "
    slow_body = b"POST /api/v1/solves HTTP/1.1\r\nHost: x\r\nContent-Length: 100\r\n\r\n{"
    for payload, answer in ((slow_headers, b"408"), (slow_body, b""), (b"", b"408")):
        closed, got = _closed_by_the_server(port, payload, 60)
        assert closed, (payload[:20], got[:100])
        assert answer in got.split(b"\r\n", 1)[0], got[:100]
    # a request that arrives in time is served as usual
    with httpx.Client(base_url=base, timeout=10) as client:
        assert client.get("/api/v1/health").status_code == 200


@pytest.mark.slow
def test_a_warm_started_points_sensitivity_is_found_under_its_scenario(procs: Procs) -> None:
    r = procs.redis()
    conn = r.client()
    procs.worker(r.url)
    with httpx.Client(base_url=procs.api(r.url), timeout=10) as client:
        study = {"base": {"num_nodes": 20}, "sweep": [{"field": "duration_s", "values": [1.5, 1.6, 1.7]}]}
        body = client.post("/api/v1/studies", json=study).json()
        seeded = next(pt for pt in body["points"] if pt["seed_id"] is not None)
        assert poll_until_done(client, seeded["solve_id"], 120)["status"] == "finished"
        plain = client.get(f"/api/v1/solves/{seeded['solve_id']}").json()["result"]["scenario_id"]
        assert plain != seeded["solve_id"]
        # the task stores a sensitivity under the plain scenario id (it solves the scenario afresh)
        table = {"scenario_id": plain, "ranking": {}, "parameters": [], "nlp": {}, "differences": {}}
        conn.set(store.sensitivity_key(plain), store.dumps(table))
        got = client.get(f"/api/v1/solves/{seeded['solve_id']}/sensitivity").json()
        assert got["status"] == "finished", got
        assert client.post(f"/api/v1/solves/{seeded['solve_id']}/sensitivity").status_code == 200
