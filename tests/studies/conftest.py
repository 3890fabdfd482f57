"""Real parts for the studies tests: a redis-server, one real RQ worker process, the app over HTTP (uvicorn).

Mirrors tests/service/conftest.py (its helpers are reused); every process started here is stopped here.
"""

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

STUDY_NODES = 50  # node count of the study tests (the worker prepares it at start; 2N = 100 for convergence)


@pytest.fixture(scope="session")
def study_artifacts(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("studies")


@pytest.fixture(scope="session")
def study_redis(study_artifacts: Path) -> Iterator[RedisServer]:
    server = start_redis_server(study_artifacts / "redis")
    yield server
    server.stop()


@pytest.fixture(scope="session")
def study_worker(study_redis: RedisServer, study_artifacts: Path) -> Iterator[subprocess.Popen]:
    proc = start_worker(study_redis.url, study_artifacts / "worker.log", STUDY_NODES)
    yield proc
    stop_worker(proc)


@pytest.fixture(scope="session")
def study_api(
    study_redis: RedisServer, study_worker: subprocess.Popen, study_artifacts: Path
) -> Iterator[ApiServer]:
    server = start_api(study_redis.url, study_artifacts / "api.log")
    yield server
    _stop(server.proc)


@pytest.fixture()
def sclient(study_api: ApiServer) -> Iterator[httpx.Client]:
    with study_api.client(timeout=30.0) as c:
        yield c


def wait_study(client: httpx.Client, study_id: str, timeout_s: float = 150.0) -> dict:
    deadline = time.monotonic() + timeout_s
    while True:
        r = client.get(f"/api/v1/studies/{study_id}")
        assert r.status_code == 200, r.text
        body = r.json()
        if body["status"] in ("finished", "failed"):
            return body
        assert time.monotonic() < deadline, f"study {study_id} still {body['status']}: {body['progress']}"
        time.sleep(0.2)
