"""Real parts for the service tests: a redis-server on a free port, a real RQ worker process, the real app over
HTTP (the harness in tests/support starts and stops them)."""

from __future__ import annotations

import subprocess
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
import redis

from tests.support.polling import wait_finished  # noqa: F401 - imported from here by tests written before tests/support
from tests.support.processes import (  # noqa: F401 - CACHE_DIR, REPO, start_api: as above
    CACHE_DIR,
    REPO,
    ApiServer,
    RedisServer,
    Unavailable,
    start_api,
    start_redis_server,
    start_worker,
    stop_proc,
    stop_worker,
)

TEST_NODES = 20  # node count used by the solve tests; the worker prepares (compiles) it at start
_stop = stop_proc  # the name tests written before tests/support import


def redis_or_skip(workdir: Path) -> RedisServer:
    try:
        return start_redis_server(workdir)
    except Unavailable as e:
        pytest.skip(str(e))


@pytest.fixture(scope="session")
def artifacts(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("service")


@pytest.fixture(scope="session")
def redis_server(artifacts: Path) -> Iterator[RedisServer]:
    server = redis_or_skip(artifacts / "redis-main")
    yield server
    server.stop()


@pytest.fixture(scope="session")
def worker_proc(redis_server: RedisServer, artifacts: Path) -> Iterator[subprocess.Popen]:
    """One real RQ worker process (the `sts worker` entry point), prepared for TEST_NODES."""
    proc = start_worker(redis_server.url, artifacts / "worker.log", TEST_NODES)
    yield proc
    stop_worker(proc)


@pytest.fixture(scope="session")
def api(redis_server: RedisServer, worker_proc: subprocess.Popen, artifacts: Path) -> Iterator[ApiServer]:
    server = start_api(redis_server.url, artifacts / "api.log", STS_SSE_POLL_INTERVAL_S="0.05")
    yield server
    server.stop()


@pytest.fixture()
def client(api: ApiServer) -> Iterator[httpx.Client]:
    with api.client() as c:
        yield c


@pytest.fixture(scope="session")
def rconn(redis_server: RedisServer) -> redis.Redis:
    return redis.Redis.from_url(redis_server.url)
