"""Real parts for the capability tests: a redis-server, one real RQ worker process, the app over HTTP (uvicorn).

Mirrors tests/studies/conftest.py (the service harness's helpers are reused); every process started here is
stopped here."""

from __future__ import annotations

import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from tests.service.conftest import (
    ApiServer,
    RedisServer,
    _stop,
    start_api,
    start_redis_server,
    start_worker,
    stop_worker,
)

CAPABILITY_NODES = 30  # node count of the probes in these tests (the worker prepares it at start)


@pytest.fixture(scope="session")
def cap_artifacts(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("capabilities")


@pytest.fixture(scope="session")
def cap_redis(cap_artifacts: Path) -> Iterator[RedisServer]:
    server = start_redis_server(cap_artifacts / "redis")
    yield server
    server.stop()


@pytest.fixture(scope="session")
def cap_worker(cap_redis: RedisServer, cap_artifacts: Path) -> Iterator[subprocess.Popen]:
    proc = start_worker(
        cap_redis.url, cap_artifacts / "worker.log", CAPABILITY_NODES, STS_WARMUP_SOLVE="false"
    )
    yield proc
    stop_worker(proc)


@pytest.fixture(scope="session")
def cap_api(cap_redis: RedisServer, cap_worker: subprocess.Popen, cap_artifacts: Path) -> Iterator[ApiServer]:
    server = start_api(cap_redis.url, cap_artifacts / "api.log")
    yield server
    _stop(server.proc)


@pytest.fixture()
def cclient(cap_api: ApiServer) -> Iterator[httpx.Client]:
    with cap_api.client(timeout=30.0) as c:
        yield c


def wait_capability(client: httpx.Client, cid: str, timeout_s: float = 120.0) -> list[dict]:
    """Poll GET /capabilities/{id} until finished or failed; returns every body seen (the progress over time)."""
    deadline = time.monotonic() + timeout_s
    seen = []
    while True:
        r = client.get(f"/api/v1/capabilities/{cid}")
        assert r.status_code in (200, 202), r.text
        body = r.json()
        seen.append(body)
        if body["status"] in ("finished", "failed"):
            return seen
        assert time.monotonic() < deadline, f"question {cid} still {body['status']}: {body['progress']}"
        time.sleep(0.2)
