"""The global cap on queued work (STS_MAX_QUEUED_JOBS) is atomic: real redis-server, two API processes (uvicorn as
`sts serve` runs it) sharing it, a real worker where the backlog must drain.

Many concurrent submissions of distinct scenarios never take the backlog past the cap (the check and the count
are one Redis script, `app.security.admit`), every refused one gets 503 with Retry-After, and once the backlog
drains new work is admitted again. A reservation left by a request that died between admission and enqueue
lapses, and one whose enqueue fails is released.
"""

from __future__ import annotations

import threading
import time
from concurrent.futures import ThreadPoolExecutor

import httpx
import pytest
import redis
from rq import Queue

from app.config import Settings
from app.security import ADMISSION_HOLD_S, admit
from tests.support.processes import Procs
from worker import store

CAP = 5
BURST = 40
# No per-client cap and no rate limit: the global cap is the only thing that can refuse
LIMITS = {"STS_MAX_QUEUED_JOBS": str(CAP), "STS_CLIENT_MAX_QUEUED_JOBS": "0", "STS_RATE_LIMIT_PER_MIN": "0"}


def _backlog(conn: redis.Redis) -> int:
    """What the cap bounds: jobs queued, deferred or scheduled (RQ's own keys)."""
    q = Queue("sts-solves", connection=conn)
    pipe = conn.pipeline(transaction=False)
    pipe.llen(q.key)
    pipe.zcard(q.deferred_job_registry.key)
    pipe.zcard(q.scheduled_job_registry.key)
    return sum(int(x) for x in pipe.execute())


class Sampler:
    """Reads the backlog over and over in a thread while a burst runs; `peak` is the most it saw."""

    def __init__(self, conn: redis.Redis) -> None:
        self.conn, self.peak, self.reads = conn, 0, 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        while not self._stop.is_set():
            self.peak = max(self.peak, _backlog(self.conn))
            self.reads += 1
            time.sleep(0.002)  # a few hundred reads a second, leaving the 2 cores to the burst

    def __enter__(self) -> Sampler:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=10)
        self.peak = max(self.peak, _backlog(self.conn))


def _burst(bases: list[str], first: int, count: int = BURST) -> list[httpx.Response]:
    """`count` POSTs of distinct scenarios at once (a barrier releases them together), spread over the APIs; a
    study of two new points every fifth request, so that admissions of several jobs race too."""
    gate = threading.Barrier(count)

    def post(i: int) -> httpx.Response:
        with httpx.Client(base_url=bases[i % len(bases)], timeout=30) as client:
            client.get("/api/v1/health")  # connect before the barrier: the requests race, not the handshakes
            gate.wait(timeout=30)
            d = 1 + (first + i) / 1000
            if i % 5 == 4:
                sweep = [{"field": "duration_s", "values": [d, d + 0.5]}]
                return client.post("/api/v1/studies", json={"base": {"num_nodes": 20}, "sweep": sweep})
            return client.post("/api/v1/solves", json={"num_nodes": 20, "duration_s": d})

    with ThreadPoolExecutor(count) as pool:
        return list(pool.map(post, range(count)))


def _jobs_asked(resp: httpx.Response) -> int:
    return len(resp.json()["points"]) if "/studies" in str(resp.request.url) else 1


def _check_refusals(responses: list[httpx.Response]) -> list[httpx.Response]:
    """Every answer is an admission (202/201) or a 503 with Retry-After naming the busy service; the admitted."""
    admitted = []
    for resp in responses:
        if resp.status_code == 503:
            assert resp.json()["type"].endswith("/busy"), resp.text
            assert int(resp.headers["Retry-After"]) >= 1
        else:
            assert resp.status_code in (201, 202), (resp.status_code, resp.text[:300])
            admitted.append(resp)
    return admitted


def test_concurrent_submissions_never_pass_the_global_cap(procs: Procs) -> None:
    r = procs.redis()
    conn = r.client()
    bases = [procs.api(r.url, **LIMITS), procs.api(r.url, **LIMITS)]
    # a request that died between admission and enqueue left a reservation; it has lapsed and must not count
    conn.zadd(store.ADMITTING_KEY, {"f" * 64: time.time() - 1})
    with Sampler(conn) as sampler:
        responses = _burst(bases, 0)
    admitted = _check_refusals(responses)
    assert sampler.peak <= CAP and sampler.reads > 10, (sampler.peak, sampler.reads)
    # admitted whole or refused whole: what was admitted is exactly what is queued, and no more than the cap
    queued = sum(_jobs_asked(resp) for resp in admitted)
    assert queued == _backlog(conn) <= CAP, (queued, _backlog(conn))
    assert queued >= CAP - 1, queued  # only a two-point study that did not fit may leave one place empty
    assert conn.zcard(store.ADMITTING_KEY) == 0  # every reservation released (the lapsed one dropped)
    with httpx.Client(base_url=bases[0], timeout=10) as client:
        more = client.post("/api/v1/solves", json={"num_nodes": 20, "duration_s": 2.395})
        assert more.status_code == (503 if queued == CAP else 202), more.text


def test_a_reservation_is_released_when_the_enqueue_fails(procs: Procs) -> None:
    r = procs.redis()
    conn = r.client()
    settings = Settings(redis_url=r.url, max_queued_jobs=2, client_max_queued_jobs=0, rate_limit_per_min=0)
    with (
        pytest.raises(redis.exceptions.ResponseError),
        admit(conn, "ip:test", settings, ["a" * 64, "b" * 64]),
    ):
        assert conn.zcard(store.ADMITTING_KEY) == 2  # held while the jobs are being queued
        conn.execute_command("LPUSH", Queue("sts-solves", connection=conn).key)  # an enqueue Redis refuses
    assert conn.zcard(store.ADMITTING_KEY) == 0
    # the places are free again: the whole cap can be admitted
    with admit(conn, "ip:test", settings, ["c" * 64, "d" * 64]):
        score = conn.zscore(store.ADMITTING_KEY, "c" * 64)
        assert score is not None and 0 < score - time.time() <= ADMISSION_HOLD_S + 1


@pytest.mark.slow
def test_the_cap_holds_under_a_burst_and_admits_again_once_the_backlog_drains(procs: Procs) -> None:
    r = procs.redis()
    conn = r.client()
    bases = [procs.api(r.url, **LIMITS), procs.api(r.url, **LIMITS)]
    with Sampler(conn) as sampler:
        first = _check_refusals(_burst(bases, 0))
    assert sampler.peak <= CAP and sum(_jobs_asked(resp) for resp in first) >= CAP - 1
    with httpx.Client(base_url=bases[1], timeout=10) as client:
        refused = client.post("/api/v1/solves", json={"num_nodes": 20, "duration_s": 2.39})
        if _backlog(conn) == CAP:
            assert refused.status_code == 503 and int(refused.headers["Retry-After"]) >= 1
        procs.worker(r.url)
        deadline = time.monotonic() + 240
        while _backlog(conn) > 0 or Queue("sts-solves", connection=conn).started_job_registry.count > 0:
            assert time.monotonic() < deadline, f"the backlog did not drain: {_backlog(conn)} waiting"
            time.sleep(0.2)
        # drained: new work is admitted again, and a second burst (the worker taking jobs meanwhile) keeps the cap
        again = client.post("/api/v1/solves", json={"num_nodes": 20, "duration_s": 2.38})
        assert again.status_code == 202, again.text
    with Sampler(conn) as sampler:
        second = _check_refusals(_burst(bases, 100))
    assert sampler.peak <= CAP, sampler.peak
    assert sum(_jobs_asked(resp) for resp in second) >= CAP - 2  # one place taken by the solve admitted above
    assert conn.zcard(store.ADMITTING_KEY) == 0
