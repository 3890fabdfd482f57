"""Hostile and impossible input: size limit, unknown fields, NaN/Infinity, ids that are not ours, scenarios the
solver cannot satisfy, and a time limit that frees the worker."""

from __future__ import annotations

import json
from collections.abc import Iterator

import httpx
import pytest

from tests.support.polling import poll_until_done
from tests.support.processes import Procs
from worker import store

# At 20 nodes, a 200 kg body with a 20 % knee from the lowest seat in 0.8 s: IPOPT proves it infeasible (~1 s).
INFEASIBLE = {
    "num_nodes": 20,
    "knee_strength_pct": 20,
    "seat_height_pct": 65,
    "duration_s": 0.8,
    "body_mass_kg": 200,
    "knee_effort_weight": 100,
}


@pytest.fixture()
def api_only(procs: Procs) -> Iterator[httpx.Client]:
    r = procs.redis()
    with httpx.Client(base_url=procs.api(r.url), timeout=10) as client:
        yield client


def test_bodies_over_the_limit_get_413(api_only: httpx.Client) -> None:
    big = b'{"label": "' + b"x" * 20000 + b'"}'
    resp = api_only.post("/api/v1/solves", content=big, headers={"content-type": "application/json"})
    assert resp.status_code == 413 and resp.headers["content-type"] == "application/problem+json"

    def chunks():  # no Content-Length: counted as it streams
        for _ in range(40):
            yield b" " * 1024

    resp = api_only.post("/api/v1/solves", content=chunks(), headers={"content-type": "application/json"})
    assert resp.status_code == 413


@pytest.mark.parametrize(
    "body",
    [
        b'{"speed": 2}',
        b'{"duration_s": NaN}',
        b'{"duration_s": Infinity}',
        b'{"seat_height_pct": -Infinity}',
        b'{"duration_s": "NaN"}',
        b'{"duration_s": 1e309}',
        b'{"num_nodes": true}',
        b"[1, 2]",
        b'{"duration_s": 1.8',
        b"\xff\xfe not utf-8",
    ],
)
def test_unknown_fields_non_finite_numbers_and_junk_get_422(api_only: httpx.Client, body: bytes) -> None:
    resp = api_only.post("/api/v1/solves", content=body, headers={"content-type": "application/json"})
    assert resp.status_code == 422, resp.text
    assert resp.headers["content-type"] == "application/problem+json"
    assert resp.json()["errors"], resp.text


@pytest.mark.parametrize(
    "sid",
    [
        "0" * 64,
        "F" * 64,
        "abc",
        "a" * 65,
        "..%2F..%2Fetc%2Fpasswd",
        "%C3%A9%F0%9F%92%A5",
        "rq:job:x",
        "x" * 5000,
    ],
)
def test_ids_that_are_not_ours_get_404(api_only: httpx.Client, sid: str) -> None:
    for suffix in ("", "/result.csv", "/events"):
        resp = api_only.get(f"/api/v1/solves/{sid}{suffix}")
        assert resp.status_code == 404, (sid, suffix, resp.status_code, resp.text[:200])
        assert resp.headers["content-type"] == "application/problem+json"
    resp = api_only.get("/api/v1/compare", params={"ids": f"{sid},{'1' * 64}"})
    assert resp.status_code == 404, resp.text


@pytest.mark.slow
def test_an_impossible_scenario_fails_cleanly_with_its_reason_and_is_not_retried(procs: Procs) -> None:
    r = procs.redis()
    procs.worker(r.url)
    with httpx.Client(base_url=procs.api(r.url), timeout=10) as client:
        sid = client.post("/api/v1/solves", json=INFEASIBLE).json()["id"]
        body = poll_until_done(client, sid, 120)
        assert body["status"] == "failed", body
        assert body["error"]["kind"] == "infeasible"
        assert body["error"]["solver_status"] == "Infeasible_Problem_Detected"
        assert "no start converged" in body["error"]["message"]
        assert store.runs(r.client(), sid) == 1  # a solver failure is final: not retried
        # the worker is free: the next scenario solves
        label = "<img src=x onerror=alert(1)>"
        ok = client.post("/api/v1/solves", json={"num_nodes": 20, "label": label}).json()["id"]
        assert poll_until_done(client, ok, 120)["status"] == "finished"
        # where a label is shown (dashboard legends), it is text: HTML-escaped on the server
        resp = client.get("/api/v1/compare", params={"ids": ok})
        figures = resp.json()
        assert figures["labels"] == ["&lt;img src=x onerror=alert(1)&gt;"]
        assert label not in json.dumps(figures["figures"])  # legends and hover text: escaped
        assert (
            "<img" not in resp.text
        )  # the body's bytes never hold markup (the plain-words summary carries text)


@pytest.mark.slow
def test_a_solve_cannot_hold_a_worker_past_its_time_limit(procs: Procs) -> None:
    r = procs.redis()
    procs.worker(r.url, prepare_nodes=None)
    # The API sends its limit with each job. 0.5 s: a 400-node solve takes at least 1.3 s (model 2.0, idle machine)
    limit = 0.5
    with httpx.Client(base_url=procs.api(r.url, STS_SOLVER_TIME_LIMIT_S=str(limit)), timeout=10) as client:
        # build (compile) the 400-node NLP once first, so that the timing below is the solve's own
        sid = client.post("/api/v1/solves", json={"num_nodes": 400, "duration_s": 2.6}).json()["id"]
        poll_until_done(client, sid, 180)
        sid = client.post("/api/v1/solves", json={"num_nodes": 400, "duration_s": 2.7}).json()["id"]
        body = poll_until_done(client, sid, 60)
        assert body["status"] == "failed", body
        assert body["error"]["kind"] == "timed_out"
        # IPOPT stopped at the deadline mid-stage, or (on a loaded machine) the deadline passed between two stages
        assert body["error"]["solver_status"] in ("User_Requested_Stop", "time limit"), body["error"]
        # (how soon after the limit it stopped is not timed here: the stop's status says the limit stopped it, and
        # the worker taking the next job below says it was let go)
    # the worker is free again: a job from an API with the default limit solves on it
    with httpx.Client(base_url=procs.api(r.url), timeout=10) as client:
        ok = client.post("/api/v1/solves", json={"num_nodes": 20}).json()["id"]
        assert poll_until_done(client, ok, 120)["status"] == "finished"
