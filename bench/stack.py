"""The whole service on this machine for a benchmark: a private redis-server, RQ worker processes and uvicorn,
started by the test harness (tests/support), so that the benchmarks and the tests run the same processes."""

from __future__ import annotations

import os
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import httpx

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
os.environ.setdefault("STS_CACHE_DIR", str(REPO / ".sts-cache"))

from tests.support.processes import start_api, start_redis_server, start_worker, stop_worker  # noqa: E402


@contextmanager
def service(
    workers: int = 1,
    env: dict[str, str] | None = None,
    log_dir: Path | None = None,
    ready_timeout_s: float = 300,
) -> Iterator[tuple[str, str]]:
    """(API base URL, Redis URL) while the block runs; every process is stopped afterwards.

    `env` is added to the processes' environment; `log_dir` keeps the worker's and uvicorn's output (else the
    output is dropped)."""
    env = env or {}
    with tempfile.TemporaryDirectory(prefix="sts-bench-") as tmp:
        redis = start_redis_server(Path(tmp) / "redis")
        worker = api = None
        try:
            worker = start_worker(
                redis.url, log_dir / "worker.log" if log_dir else None, None, workers, False, **env
            )
            api = start_api(redis.url, log_dir / "api.log" if log_dir else None, **env)
            with httpx.Client(base_url=api.base_url, timeout=30) as c:
                deadline = time.monotonic() + ready_timeout_s
                while c.get("/api/v1/health").json()["workers"]["live"] < workers:
                    assert time.monotonic() < deadline, "the workers did not start"
                    time.sleep(0.2)
            time.sleep(1.0)  # let the workers finish their warm-up solve
            yield api.base_url, redis.url
        finally:
            if api is not None:
                api.stop()
            if worker is not None:
                stop_worker(worker, timeout_s=30)
            redis.stop()


def run_study(c: httpx.Client, body: dict, poll_s: float = 0.05) -> tuple[float, dict]:
    """POST a study and poll it until it is finished or failed: (seconds from the POST, the study's last state)."""
    t0 = time.perf_counter()
    r = c.post("/api/v1/studies", json=body)
    assert r.status_code in (200, 202), r.text
    sid = r.json()["id"]
    while True:
        study = c.get(f"/api/v1/studies/{sid}").json()
        if study["status"] in ("finished", "failed"):
            return time.perf_counter() - t0, study
        time.sleep(poll_s)
