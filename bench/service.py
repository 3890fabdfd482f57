"""Service benchmark (bounded, loopback only): cache-hit latency and throughput, and the API's overhead on a cold solve.

    STS_CACHE_DIR=$PWD/.sts-cache python bench/service.py [--requests 1000] [--seconds 5] [--concurrency 16]

Starts its own redis-server (free loopback port), one uvicorn process and one worker process; stops them at the end.
- cache hit: sequential POST /solves and GET /solves/{id} of a finished default-scenario solve (keep-alive client)
  -> p50/p99 ms; then a fixed-duration concurrent run -> requests/s (client and server share the 2 cores, so the
  figure is a lower bound for the server).
- cold solve: the same scenario solved directly (solver.api.solve, prepared) and through the API (POST, then
  polling GET every 10 ms until finished: at 100 ms the poll alone added up to 40 % to a 0.26 s solve); overhead = API time / direct time - 1 (medians of --repeat runs
  each, interleaved; direct includes to_dict(), which the API's result needs too).
Targets (issue #3): cache-hit p99 < 20 ms, >= 500 cache-hit requests/s, cold-solve overhead < 10 %.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import statistics
import sys
import time
from pathlib import Path

import httpx

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from bench.stack import service  # noqa: E402

COLD_SCENARIOS = [
    {"duration_s": 1.8},
    {"duration_s": 1.3},
    {"duration_s": 2.3},
]  # num_nodes 100 (the default)


def pct(values: list[float], q: float) -> float:
    s = sorted(values)
    return s[min(len(s) - 1, int(round(q / 100 * (len(s) - 1))))]


def _forget(redis_url: str, sid: str) -> None:
    """Drop a solve's result, progress and job so that the next POST solves it again."""
    import redis
    from rq.exceptions import NoSuchJobError
    from rq.job import Job
    from rq.serializers import JSONSerializer

    conn = redis.Redis.from_url(redis_url)
    conn.delete(f"sts:result:{sid}", f"sts:progress:{sid}")
    try:
        Job.fetch(sid, connection=conn, serializer=JSONSerializer).delete()
    except NoSuchJobError:
        pass


# The cold solve's poll: short beside a solve of a few tenths of a second, so that the figure is the API's overhead
# and not the poll's (the cache-hit part does not poll).
COLD_POLL_S = 0.01


def wait_finished(c: httpx.Client, sid: str, timeout_s: float = 300, poll_s: float = 0.1) -> dict:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        body = c.get(f"/api/v1/solves/{sid}").json()
        if body["status"] in ("finished", "failed"):
            return body
        time.sleep(poll_s)
    raise TimeoutError(sid)


def latency(c: httpx.Client, method: str, url: str, n: int, body: dict | None = None) -> list[float]:
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        r = c.request(method, url, json=body)
        r.read()
        out.append(1000 * (time.perf_counter() - t0))
        assert r.status_code == 200, r.text[:200]
    return out


async def throughput(
    base: str, method: str, url: str, seconds: float, concurrency: int, body: dict | None = None
) -> tuple[float, int]:
    """Keep-alive connections driven by a lean raw HTTP/1.1 client (httpx's own cost would dominate on 2 cores)."""
    host, port = base.removeprefix("http://").split(":")
    payload = json.dumps(body).encode() if body is not None else b""
    head = f"{method} {url} HTTP/1.1\r\nHost: {host}\r\nContent-Type: application/json\r\n"
    request = (head + f"Content-Length: {len(payload)}\r\n\r\n").encode() + payload
    count = errors = 0
    stop_at = time.perf_counter() + seconds

    async def one() -> None:
        nonlocal count, errors
        reader, writer = await asyncio.open_connection(host, int(port))
        try:
            while time.perf_counter() < stop_at:
                writer.write(request)
                headers = await reader.readuntil(b"\r\n\r\n")
                status = int(headers.split(b" ", 2)[1])
                length = int(headers.lower().split(b"content-length:", 1)[1].split(b"\r\n", 1)[0])
                await reader.readexactly(length)
                if status == 200:
                    count += 1
                else:
                    errors += 1
        finally:
            writer.close()

    t0 = time.perf_counter()
    await asyncio.wait_for(asyncio.gather(*(one() for _ in range(concurrency))), timeout=seconds + 30)
    return count / (time.perf_counter() - t0), errors


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--requests", type=int, default=1000, help="sequential requests per latency figure")
    ap.add_argument("--seconds", type=float, default=5.0, help="duration of each throughput run")
    ap.add_argument("--concurrency", type=int, default=16)
    ap.add_argument(
        "--repeat", type=int, default=2, help="cold solves per scenario, direct and through the API"
    )
    args = ap.parse_args()
    with service(1) as (base, redis_url):
        from solver.api import prepare, solve
        from solver.scenario import Scenario

        prepare(100)
        with httpx.Client(base_url=base, timeout=30) as c:
            # Cold solve: direct (solve + to_dict) vs through the API, same scenarios, interleaved, repeated with
            # fresh ids (a new label does not change the id, so the cache is flushed between the API runs).
            ratios = []
            rows = []
            for fields in COLD_SCENARIOS:
                direct_s, api_s, inner_s = [], [], []
                for _ in range(args.repeat):
                    sc = Scenario(**fields)
                    t0 = time.perf_counter()
                    solve(sc).to_dict()
                    direct_s.append(time.perf_counter() - t0)
                    _forget(redis_url, sc.scenario_id())
                    t0 = time.perf_counter()
                    r = c.post("/api/v1/solves", json=fields)
                    assert r.status_code == 202, r.text
                    body = wait_finished(c, r.json()["id"], poll_s=COLD_POLL_S)
                    api_s.append(time.perf_counter() - t0)
                    assert body["status"] == "finished", body
                    inner_s.append(body["result"]["solver"]["wall_time_s"])
                direct, via_api = statistics.median(direct_s), statistics.median(api_s)
                ratios.append(via_api / direct - 1)
                rows.append((fields, direct, via_api, statistics.median(inner_s)))

            default = {"duration_s": 1.8}
            sid = c.post("/api/v1/solves", json=default).json()["id"]
            size_kb = len(c.get(f"/api/v1/solves/{sid}").content) / 1024
            latency(c, "POST", "/api/v1/solves", 50, default)  # warm-up
            post_ms = latency(c, "POST", "/api/v1/solves", args.requests, default)
            get_ms = latency(c, "GET", f"/api/v1/solves/{sid}", args.requests)
        post_rps, post_err = asyncio.run(
            throughput(base, "POST", "/api/v1/solves", args.seconds, args.concurrency, default)
        )
        get_rps, get_err = asyncio.run(
            throughput(base, "GET", f"/api/v1/solves/{sid}", args.seconds, args.concurrency)
        )

    print(
        f"machine: {os.cpu_count()} cores; one uvicorn process, one worker; result body {size_kb:.0f} KiB "
        f"(num_nodes 100)"
    )
    print(
        f"cache hit POST /solves     p50 {pct(post_ms, 50):6.2f} ms  p99 {pct(post_ms, 99):6.2f} ms  "
        f"({args.requests} sequential)   {post_rps:7.0f} req/s ({args.concurrency} concurrent, {post_err} errors)"
    )
    print(
        f"cache hit GET /solves/{{id}} p50 {pct(get_ms, 50):6.2f} ms  p99 {pct(get_ms, 99):6.2f} ms  "
        f"({args.requests} sequential)   {get_rps:7.0f} req/s ({args.concurrency} concurrent, {get_err} errors)"
    )
    for fields, direct, via_api, inner in rows:
        print(
            f"cold solve {fields}: direct {direct:.2f} s, through the API {via_api:.2f} s "
            f"(+{100 * (via_api / direct - 1):.1f} %; the solver's own wall time in the worker {inner:.2f} s)"
        )
    print(f"cold-solve API overhead: median {100 * statistics.median(ratios):.1f} %")
    ok = (
        pct(post_ms, 99) < 20
        and pct(get_ms, 99) < 20
        and min(post_rps, get_rps) >= 500
        and statistics.median(ratios) < 0.10
    )
    print("targets (p99 < 20 ms, >= 500 req/s, overhead < 10 %):", "met" if ok else "NOT met")
    return 0


if __name__ == "__main__":
    sys.exit(main())
