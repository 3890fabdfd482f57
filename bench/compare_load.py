"""Compare-load benchmark (bounded, loopback only): /health while 40 concurrent compares run in the API process.

    STS_CACHE_DIR=$PWD/.sts-cache python bench/compare_load.py [--concurrent 40]

Starts its own redis-server, one worker and one uvicorn process (STS_COMPARE_QUEUE_WAIT_S=60); stops them at the
end. Solves the paper's four duration presets (100 nodes; atlas starts, so quick), times one compare of the four,
then fires --concurrent compares of different orderings at once (each a figure build: seconds of CPU, bounded in
concurrency by app/limits.py) from a process of their own, while this one probes /health sequentially on a kept-
alive connection. Reports the compares' statuses, how many probes were answered in between the compares' answers,
and the probes' latency (target, issue 13: slowest /health < 0.5 s).

tests/reliability/test_compare_load.py runs the same measurement (`run_compare_load`) and asserts its outcomes
only (every compare answered 200, or 503 with Retry-After; every probe 200; probes answered while the compares were
being answered); the latency is this benchmark's figure, not a test's.
"""

from __future__ import annotations

import argparse
import itertools
import multiprocessing
import os
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from bench.stack import service  # noqa: E402
from tests.support.polling import poll_until_done  # noqa: E402

HEALTH_MAX_S = 0.5
PRESET_DURATIONS_S = (1.0, 1.3, 1.8, 2.3)  # the paper's presets: atlas starts, so the four solves are quick


def _compare_load(base: str, orders: list[str], started: Any, answered: Any, answers: Any) -> None:
    """Each ordering from its own thread, at once; counts answers in `answered` as they come; puts (status codes,
    Retry-After >= 1 for each 503)."""
    codes: list[int] = []
    retry_after_ok: list[bool] = []

    def compare(order: str) -> None:
        with httpx.Client(base_url=base, timeout=300) as c:
            resp = c.get("/api/v1/compare", params={"ids": order})
        codes.append(resp.status_code)
        if resp.status_code == 503:
            retry_after_ok.append(int(resp.headers["Retry-After"]) >= 1)
        with answered.get_lock():
            answered.value += 1

    threads = [threading.Thread(target=compare, args=(order,)) for order in orders]
    for t in threads:
        t.start()
    started.set()
    for t in threads:
        t.join(timeout=300)
    answers.put((codes, retry_after_ok))


@dataclass
class CompareLoadReport:
    concurrent: int
    one_compare_s: float
    codes: list[int] = field(default_factory=list)
    retry_after_ok: list[bool] = field(default_factory=list)
    # each /health probe: (seconds, status, how many compares had been answered when it was)
    probes: list[tuple[float, int, int]] = field(default_factory=list)

    @property
    def health_statuses(self) -> set[int]:
        return {status for _, status, _ in self.probes}

    @property
    def probes_in_between(self) -> int:
        """Probes answered after the first compare's answer and before the last one's: /health is not queued
        behind the compares."""
        return sum(1 for _, _, done in self.probes if 0 < done < self.concurrent)

    @property
    def slowest_s(self) -> float:
        return max((s for s, _, _ in self.probes), default=float("nan"))

    def lines(self) -> list[str]:
        counts = {c: self.codes.count(c) for c in sorted(set(self.codes))}
        return [
            f"one compare of the four: {self.one_compare_s:.2f} s",
            f"{self.concurrent} concurrent compares answered: {counts}; every 503 with Retry-After >= 1: "
            f"{all(self.retry_after_ok)}",
            f"/health during them: {len(self.probes)} probes, {self.probes_in_between} answered in between the "
            f"compares' answers, statuses {sorted(self.health_statuses)}, slowest {self.slowest_s:.3f} s "
            f"(target < {HEALTH_MAX_S} s)",
        ]


def run_compare_load(base: str, concurrent: int = 40) -> CompareLoadReport:
    """The measurement of the module docstring against a running service with at least one worker."""
    with httpx.Client(base_url=base, timeout=30) as client:
        ids = [
            client.post("/api/v1/solves", json={"num_nodes": 100, "duration_s": d}).json()["id"]
            for d in PRESET_DURATIONS_S
        ]
        for sid in ids:
            assert poll_until_done(client, sid, 180)["status"] == "finished"
        t0 = time.monotonic()
        assert client.get("/api/v1/compare", params={"ids": ",".join(ids)}).status_code == 200
        one = time.monotonic() - t0
    # different orderings: each one a figure build (the answers are cached per ordered set of ids); the first, the
    # four in order, was just built
    orders = [",".join(p) for n in (4, 3) for p in itertools.permutations(ids, n)][1 : concurrent + 1]
    assert len(orders) == concurrent, f"at most {len(orders)} orderings of four solves"
    report = CompareLoadReport(concurrent=concurrent, one_compare_s=one)

    # The load runs in its own process: 40 client threads in this one (each building an httpx client and reading
    # a figure) would hold this process's GIL and show up as /health latency that the server never had.
    ctx = multiprocessing.get_context("spawn")
    started, answered, answers = ctx.Event(), ctx.Value("i", 0), ctx.Queue()
    load = ctx.Process(target=_compare_load, args=(base, orders, started, answered, answers))
    with httpx.Client(base_url=base, timeout=30) as probe:
        # the probe's connection is open before the load starts
        assert probe.get("/api/v1/health").status_code == 200
        load.start()
        assert started.wait(timeout=120), "the compare load did not start"
        while load.is_alive() or len(report.probes) < 5:
            t0 = time.monotonic()
            status = probe.get("/api/v1/health").status_code
            report.probes.append((time.monotonic() - t0, status, answered.value))
            time.sleep(0.05)
    load.join(timeout=300)
    report.codes, report.retry_after_ok = answers.get(timeout=10)
    return report


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--concurrent", type=int, default=40, help="concurrent compares (at most 48)")
    args = ap.parse_args()
    env = {"PYTHONUNBUFFERED": "1", "STS_COMPARE_QUEUE_WAIT_S": "60", "STS_PREPARE_NUM_NODES": "100"}
    with service(1, env=env, log_dir=Path(tempfile.mkdtemp(prefix="sts-compare-load-"))) as (base, _):
        report = run_compare_load(base, args.concurrent)
    print(f"machine: {os.cpu_count()} cores; one uvicorn process, one worker")
    for line in report.lines():
        print(line)
    ok = (
        set(report.codes) <= {200, 503}
        and report.health_statuses == {200}
        and report.slowest_s < HEALTH_MAX_S
    )
    print(f"target (every probe 200, slowest /health < {HEALTH_MAX_S} s): {'met' if ok else 'NOT met'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
