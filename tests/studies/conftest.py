"""Real parts for the studies tests: a redis-server, one real RQ worker process, the app over HTTP (the harness in
tests/support starts and stops them)."""

from __future__ import annotations

import subprocess
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from tests.service.conftest import redis_or_skip
from tests.support.polling import wait_study  # noqa: F401 - imported from here by tests written before tests/support
from tests.support.processes import ApiServer, RedisServer, start_api, start_worker, stop_worker

STUDY_NODES = 50  # node count of the study tests (the worker prepares it at start; 2N = 100 for convergence)


@pytest.fixture(scope="session")
def study_artifacts(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("studies")


@pytest.fixture(scope="session")
def study_redis(study_artifacts: Path) -> Iterator[RedisServer]:
    server = redis_or_skip(study_artifacts / "redis")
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
    server.stop()


@pytest.fixture()
def sclient(study_api: ApiServer) -> Iterator[httpx.Client]:
    with study_api.client(timeout=30.0) as c:
        yield c
