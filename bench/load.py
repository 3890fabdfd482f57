"""Load benchmark (bounded, loopback only): a burst of concurrent submissions while cache hits are measured.

    STS_CACHE_DIR=$PWD/.sts-cache python bench/load.py [--submissions 250] [--distinct 5] [--workers 2]

Starts its own redis-server (the service's arguments, free loopback port), N workers and one uvicorn process (rate
limit off: the burst stands for many clients); stops them at the end. Then:
1. solves one scenario so that it is cached (the cache-hit target);
2. starts a prober in its own process: sequential keep-alive cache hits (POST /solves and GET /solves/{id} of the
   cached scenario, alternately), each timed;
3. fires --submissions POST /solves at once (one asyncio client, one connection each) spread over --distinct new
   scenarios, and polls until every distinct solve has finished: the busy window;
4. checks that every submission was answered 200/202 with its scenario's id (nothing dropped), that every distinct
   scenario was solved exactly once (the workers count starts in the Redis hash sts:runs), and reports the
   cache-hit latency measured inside the busy window (target: p99 < 50 ms).
"""

from __future__ import annotations

import argparse
import asyncio
import multiprocessing
import os
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from redis import Redis  # noqa: E402

from app.schemas import ScenarioCreate  # noqa: E402
from bench.stack import service  # noqa: E402
from worker import store  # noqa: E402

HIT_SCENARIO: dict[str, Any] = {"duration_s": 1.8, "label": "cache-hit target"}
P99_TARGET_MS = 50.0


def distinct_scenarios(n: int, num_nodes: int = 100) -> list[dict[str, Any]]:
    """n scenarios that differ (duration 1.0, 1.1, ... s), none equal to the cache-hit target."""
    return [{"duration_s": round(1.0 + 0.1 * i, 2), "num_nodes": num_nodes} for i in range(n)]


def _probe(
    base_url: str, hit: dict[str, Any], hit_id: str, headers: dict[str, str], stop: Any, out: Any
) -> None:
    """Sequential cache hits until `stop` is set; sends [(t_wall, ms, status), ...] back through `out`."""
    samples: list[tuple[float, float, int]] = []
    with httpx.Client(base_url=base_url, timeout=10, headers=headers) as client:
        k = 0
        while not stop.is_set():
            t0 = time.perf_counter()
            if k % 2 == 0:
                status = client.post("/api/v1/solves", json=hit).status_code
            else:
                status = client.get(f"/api/v1/solves/{hit_id}").status_code
            samples.append((time.time(), 1000 * (time.perf_counter() - t0), status))
            k += 1
    out.put(samples)


@dataclass
class LoadReport:
    submissions: int
    distinct: int
    statuses: dict[int, int]
    answered: int
    wrong_ids: int
    burst_s: float
    busy_s: float
    runs: dict[str, int]
    all_finished: bool
    hit_ms: list[float] = field(default_factory=list)
    hit_errors: int = 0

    def pct(self, q: float) -> float:
        xs = sorted(self.hit_ms)
        return xs[min(len(xs) - 1, int(q * len(xs)))] if xs else float("nan")

    @property
    def one_solve_each(self) -> bool:
        return len(self.runs) == self.distinct and all(v == 1 for v in self.runs.values())

    @property
    def nothing_dropped(self) -> bool:
        ok = sum(n for s, n in self.statuses.items() if s in (200, 202))
        return ok == self.submissions == self.answered and self.wrong_ids == 0 and self.all_finished

    def lines(self) -> list[str]:
        return [
            f"burst: {self.submissions} concurrent POST /solves over {self.distinct} distinct scenarios, answered in "
            f"{self.burst_s:.2f} s; statuses {dict(sorted(self.statuses.items()))}; wrong ids {self.wrong_ids}",
            f"solves started per distinct scenario (sts:runs): {sorted(self.runs.values())}; "
            f"all finished {self.all_finished}; workers busy for {self.busy_s:.1f} s",
            f"cache hits while busy: {len(self.hit_ms)} sequential, p50 {self.pct(0.5):.2f} ms, "
            f"p99 {self.pct(0.99):.2f} ms, max {max(self.hit_ms, default=float('nan')):.2f} ms, "
            f"errors {self.hit_errors} (target p99 < {P99_TARGET_MS:.0f} ms)",
        ]


def _wait_finished(client: httpx.Client, ids: list[str], timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    pending = set(ids)
    while pending and time.monotonic() < deadline:
        for sid in list(pending):
            body = client.get(f"/api/v1/solves/{sid}").json()
            if body["status"] == "finished":
                pending.discard(sid)
            elif body["status"] == "failed":
                return False
        time.sleep(0.1)
    return not pending


async def _burst(
    base_url: str, bodies: list[dict[str, Any]], headers: dict[str, str]
) -> list[tuple[int, str | None]]:
    limits = httpx.Limits(max_connections=len(bodies), max_keepalive_connections=len(bodies))
    async with httpx.AsyncClient(base_url=base_url, timeout=60, limits=limits, headers=headers) as client:

        async def one(body: dict[str, Any]) -> tuple[int, str | None]:
            try:
                resp = await client.post("/api/v1/solves", json=body)
            except httpx.HTTPError:
                return -1, None
            return resp.status_code, resp.json().get("id") if resp.status_code in (200, 202) else None

        return await asyncio.gather(*(one(b) for b in bodies))


def run_load(
    base_url: str,
    conn: Redis,
    scenarios: list[dict[str, Any]],
    submissions: int,
    hit: dict[str, Any] | None = None,
    headers: dict[str, str] | None = None,
    timeout_s: float = 180.0,
) -> LoadReport:
    """The measurement (steps 1-4 of the module docstring) against a running service."""
    hit = dict(HIT_SCENARIO if hit is None else hit)
    headers = headers or {}
    with httpx.Client(base_url=base_url, timeout=30, headers=headers) as client:
        hit_id = client.post("/api/v1/solves", json=hit).json()["id"]
        assert _wait_finished(client, [hit_id], timeout_s), "the cache-hit target did not solve"
        ctx = multiprocessing.get_context("spawn")
        stop, out = ctx.Event(), ctx.Queue()
        prober = ctx.Process(target=_probe, args=(base_url, hit, hit_id, headers, stop, out), daemon=True)
        prober.start()
        time.sleep(1.0)  # the prober is up and hitting
        bodies = [scenarios[i % len(scenarios)] for i in range(submissions)]
        t0 = time.time()
        answers = asyncio.run(_burst(base_url, bodies, headers))
        burst_s = time.time() - t0
        expected = [ScenarioCreate.model_validate(b).scenario_id() for b in scenarios]
        finished = _wait_finished(client, expected, timeout_s)
        busy_end = time.time()
        stop.set()
        samples = out.get(timeout=30)
        prober.join(timeout=10)
    statuses: dict[int, int] = {}
    wrong = 0
    for body, (status, sid) in zip(bodies, answers, strict=True):
        statuses[status] = statuses.get(status, 0) + 1
        if status in (200, 202) and sid != ScenarioCreate.model_validate(body).scenario_id():
            wrong += 1
    busy = [(ms, st) for t, ms, st in samples if t0 <= t <= busy_end]
    return LoadReport(
        submissions=submissions,
        distinct=len(scenarios),
        statuses=statuses,
        answered=sum(1 for s, _ in answers if s != -1),
        wrong_ids=wrong,
        burst_s=burst_s,
        busy_s=busy_end - t0,
        runs={sid: store.runs(conn, sid) for sid in expected},
        all_finished=finished,
        hit_ms=[ms for ms, st in busy if st == 200],
        hit_errors=sum(1 for _, st in busy if st != 200),
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--submissions", type=int, default=250)
    ap.add_argument("--distinct", type=int, default=5)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--nodes", type=int, default=100, help="num_nodes of the burst's scenarios")
    args = ap.parse_args()
    env = {"PYTHONUNBUFFERED": "1", "STS_RATE_LIMIT_PER_MIN": "0", "STS_PREPARE_NUM_NODES": str(args.nodes)}
    logdir = Path(tempfile.mkdtemp(prefix="sts-load-"))
    with service(args.workers, env=env, log_dir=logdir) as (base, redis_url):
        conn = Redis.from_url(redis_url)
        report = run_load(base, conn, distinct_scenarios(args.distinct, args.nodes), args.submissions)
    print(
        f"machine: {os.cpu_count()} cores; one uvicorn process, {args.workers} workers; num_nodes {args.nodes}"
    )
    for line in report.lines():
        print(line)
    ok = report.one_solve_each and report.nothing_dropped and report.pct(0.99) < P99_TARGET_MS
    print(
        f"targets (one solve per distinct scenario, nothing dropped, cache-hit p99 < {P99_TARGET_MS:.0f} ms): "
        f"{'met' if ok else 'NOT met'}"
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
