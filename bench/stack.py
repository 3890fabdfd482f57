"""The whole service on this machine for a benchmark: a private redis-server, RQ worker processes and uvicorn."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import httpx

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from worker.serve import free_port, start_redis, wait_for_port  # noqa: E402


@contextmanager
def service(
    workers: int = 1,
    env: dict[str, str] | None = None,
    log_dir: Path | None = None,
    ready_timeout_s: float = 300,
) -> Iterator[tuple[str, str]]:
    """(API base URL, Redis URL) while the block runs; every process is stopped afterwards.

    `env` is added to the processes' environment; `log_dir` keeps the worker's and uvicorn's output (else the
    workers' is dropped and uvicorn's warnings go to this terminal)."""
    os.environ.setdefault("STS_CACHE_DIR", str(REPO / ".sts-cache"))
    redis_proc, redis_url, tmp = start_redis()
    full_env = dict(os.environ, **(env or {}), STS_REDIS_URL=redis_url)
    port = free_port()
    worker_out = open(log_dir / "worker.log", "w") if log_dir else subprocess.DEVNULL  # noqa: SIM115
    api_out = open(log_dir / "api.log", "w") if log_dir else None  # noqa: SIM115
    procs = [
        subprocess.Popen(
            [sys.executable, "-m", "worker.cli", "worker", "--count", str(workers)],
            cwd=REPO,
            env=full_env,
            stdout=worker_out,
            stderr=subprocess.STDOUT,
        ),
        subprocess.Popen(
            [sys.executable, "-m", "uvicorn", "app.main:app", "--host", "127.0.0.1", "--port", str(port)]
            + ["--no-access-log", "--log-level", "warning"],
            cwd=REPO,
            env=full_env,
            stdout=api_out,
            stderr=subprocess.STDOUT if api_out else None,
        ),
    ]
    base = f"http://127.0.0.1:{port}"
    try:
        assert wait_for_port("127.0.0.1", port, 30, procs[1]), "uvicorn did not start"
        with httpx.Client(base_url=base, timeout=30) as c:
            deadline = time.monotonic() + ready_timeout_s
            while c.get("/api/v1/health").json()["workers"]["live"] < workers:
                assert time.monotonic() < deadline, "the workers did not start"
                time.sleep(0.2)
        time.sleep(1.0)  # let the workers finish their warm-up solve
        yield base, redis_url
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
        redis_proc.terminate()
        redis_proc.wait(timeout=10)
        if tmp:
            shutil.rmtree(tmp, ignore_errors=True)
