"""Comparison benchmark: server time of GET /api/v1/compare for 1, 4 and 12 solves, and the /compare page in Chromium.

    STS_CACHE_DIR=$PWD/.sts-cache python bench/compare.py [--repeats 5] [--no-browser]

Solves 12 scenarios in this process once (100 nodes; the results are kept in STS_CACHE_DIR/bench-compare-*.json
for the next run), starts a private redis-server holding them and one uvicorn process (no worker: every solve is
finished), then
- build: the figures built in this process (`app.figures.compare_figures`), median of --repeats, no cache;
- first GET: the first request for a set of ids (nothing cached), as the client sees it on loopback;
- again GET: the same set asked again (the figure cache, when the app has one);
- page: /compare for the paper's duration experiment (4 solves) in headless Chromium (a fresh browser context each
  time: no HTTP or code cache), from navigation until the first figure is drawn (`body[data-first-figure]`) and
  until all are (`body[data-ready=compare]`), median of --repeats loads; the server's figure cache is cold for
  the first load only.
Target (issue 12): 12 solves under 0.3 s of server time; the duration page's figures within 1.5 s.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import httpx

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
os.environ.setdefault("STS_CACHE_DIR", str(REPO / ".sts-cache"))

SCENARIOS = [
    {"duration_s": 1.0, "label": "duration 1 s"},
    {"duration_s": 1.3, "label": "duration 1.3 s"},
    {"duration_s": 1.8, "label": "duration 1.8 s"},
    {"duration_s": 2.3, "label": "duration 2.3 s"},
    {"knee_effort_weight": 5, "label": "knee effort weight 5"},
    {"knee_effort_weight": 20, "label": "knee effort weight 20"},
    {"seat_height_pct": 80, "label": "seat height 80 %"},
    {"seat_height_pct": 120, "label": "seat height 120 %"},
    {"trunk_flexion_deg": 30, "label": "initial trunk flexion 30 deg"},
    {"duration_s": 1.3, "seat_height_pct": 80, "knee_effort_weight": 5, "label": "low seat, weak knee"},
    {"knee_strength_pct": 50, "label": "knee strength 50 %"},
    {"assist_knee_pct": 30, "label": "knee assisted 30 %"},
]


CHROMIUM = os.environ.get("STS_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--no-first-run"]


def results() -> list[dict]:
    from solver.api import solve
    from solver.scenario import Scenario
    from solver.version import MODEL_VERSION

    path = Path(os.environ["STS_CACHE_DIR"]) / f"bench-compare-{MODEL_VERSION}.json"
    if path.exists():
        return json.loads(path.read_text())
    out = [solve(Scenario(**s)).to_dict() for s in SCENARIOS]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, allow_nan=False))
    return out


def build_times(res: list[dict], repeats: int) -> dict[int, float]:
    from app.figures import compare_figures

    out = {}
    for n in (1, 4, 12):
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            json.dumps(compare_figures(res[:n]))
            times.append(time.perf_counter() - t0)
        out[n] = statistics.median(times)
    return out


def page_times(base: str, ids: list[str], repeats: int) -> list[tuple[float, float]]:
    from playwright.sync_api import sync_playwright

    times = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        for _ in range(repeats):
            ctx = browser.new_context(base_url=base, viewport={"width": 1366, "height": 900})
            page = ctx.new_page()
            t0 = time.perf_counter()
            page.goto("/compare?ids=" + ",".join(ids))
            page.wait_for_selector("body[data-first-figure='drawn']", state="attached", timeout=60_000)
            first = time.perf_counter() - t0
            page.wait_for_selector("body[data-ready='compare']", state="attached", timeout=60_000)
            times.append((first, time.perf_counter() - t0))
            ctx.close()
        browser.close()
    return times


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-browser", action="store_true")
    ap.add_argument("--no-build", action="store_true", help="skip the in-process build timing")
    args = ap.parse_args()
    import redis

    from worker.serve import free_port, start_redis, wait_for_port
    from worker.store import write_result

    res = results()
    ids = [r["scenario_id"] for r in res]
    if not args.no_build:
        print("build (in process, no cache):")
        for n, t in build_times(res, args.repeats).items():
            print(f"  {n:>2} solves  {t:.3f} s")
    redis_proc, redis_url, *_ = start_redis()
    time.sleep(0.3)
    conn = redis.Redis.from_url(redis_url)
    for r in res:
        write_result(conn, r["scenario_id"], json.dumps(r, allow_nan=False))
    port = free_port()
    env = dict(os.environ, STS_REDIS_URL=redis_url)
    api = subprocess.Popen(
        [sys.executable, "-m", "uvicorn", "app.main:app", "--host", "127.0.0.1", "--port", str(port)]
        + ["--no-access-log", "--log-level", "warning"],
        cwd=REPO,
        env=env,
    )
    base = f"http://127.0.0.1:{port}"
    try:
        assert wait_for_port("127.0.0.1", port, 30, api), "uvicorn did not start"
        with httpx.Client(base_url=base, timeout=120) as c:
            c.get("/api/v1/health")
            print("GET /api/v1/compare (loopback, one uvicorn process):")
            for n in (1, 4, 12):
                q = {"ids": ",".join(ids[:n])}
                t0 = time.perf_counter()
                first = c.get("/api/v1/compare", params=q)
                t_first = time.perf_counter() - t0
                first.raise_for_status()
                again = []
                for _ in range(args.repeats):
                    t0 = time.perf_counter()
                    c.get("/api/v1/compare", params=q).raise_for_status()
                    again.append(time.perf_counter() - t0)
                print(
                    f"  {n:>2} solves  first {t_first:.3f} s  again median {statistics.median(again):.3f} s  "
                    f"({len(first.content) / 1e6:.2f} MB)"
                )
            conn.flushall()
            for r in res:
                write_result(conn, r["scenario_id"], json.dumps(r, allow_nan=False))
        if not args.no_browser:
            api.terminate()
            api.wait(timeout=30)
            api = subprocess.Popen(api.args, cwd=REPO, env=env)
            assert wait_for_port("127.0.0.1", port, 30, api), "uvicorn did not restart"
            times = page_times(base, ids[:4], args.repeats)
            firsts, alls = [t[0] for t in times], [t[1] for t in times]
            print(
                f"/compare page, duration experiment (4 solves), from navigation: first figure drawn median "
                f"{statistics.median(firsts):.2f} s (cold server {firsts[0]:.2f} s), all figures drawn median "
                f"{statistics.median(alls):.2f} s (cold server {alls[0]:.2f} s)"
            )
    finally:
        api.terminate()
        api.wait(timeout=30)
        redis_proc.terminate()
        redis_proc.wait(timeout=10)


if __name__ == "__main__":
    main()
