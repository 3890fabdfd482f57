"""Real parts for the capability tests: a redis-server, one real RQ worker process, the app over HTTP (the harness
in tests/support starts and stops them)."""

from __future__ import annotations

import subprocess
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from tests.service.conftest import redis_or_skip
from tests.support.polling import wait_capability  # noqa: F401 - imported from here by tests written before tests/support
from tests.support.processes import ApiServer, RedisServer, start_api, start_worker, stop_worker

CAPABILITY_NODES = 30  # node count of the probes in these tests (the worker prepares it at start)


@pytest.fixture(scope="session")
def cap_artifacts(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("capabilities")


@pytest.fixture(scope="session")
def cap_redis(cap_artifacts: Path) -> Iterator[RedisServer]:
    server = redis_or_skip(cap_artifacts / "redis")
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
    server.stop()


@pytest.fixture()
def cclient(cap_api: ApiServer) -> Iterator[httpx.Client]:
    with cap_api.client(timeout=30.0) as c:
        yield c
