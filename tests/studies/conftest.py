"""Real parts for the studies tests: a redis-server, one real RQ worker process, the app over HTTP (uvicorn).

Mirrors tests/service/conftest.py (its helpers are reused); every process started here is stopped here.
"""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
import redis

from tests.service.conftest import REPO, WORKER_READY_S, ApiServer, RedisServer, _env, _stop, start_api
from worker.serve import free_port

STUDY_NODES = 50  # node count of the study tests (the worker prepares it at start; 2N = 100 for convergence)


@pytest.fixture(scope="session")
def study_artifacts(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("studies")


@pytest.fixture(scope="session")
def study_redis(study_artifacts: Path) -> Iterator[RedisServer]:
    workdir = study_artifacts / "redis"
    workdir.mkdir()
    server = RedisServer(free_port(), workdir)
    server.start()
    yield server
    server.stop()


@pytest.fixture(scope="session")
def study_worker(study_redis: RedisServer, study_artifacts: Path) -> Iterator[subprocess.Popen]:
    log = study_artifacts / "worker.log"
    fh = open(log, "w")  # noqa: SIM115 - closed when the process ends
    proc = subprocess.Popen(
        [sys.executable, "-m", "worker.cli", "worker", "--count", "1"],
        cwd=REPO,
        env=_env(study_redis.url, STS_PREPARE_NUM_NODES=str(STUDY_NODES)),
        stdout=fh,
        stderr=subprocess.STDOUT,
    )
    conn = redis.Redis.from_url(study_redis.url)
    from rq import Worker

    deadline = time.monotonic() + WORKER_READY_S
    while Worker.count(connection=conn) < 1:
        if proc.poll() is not None or time.monotonic() > deadline:
            _stop(proc)
            raise AssertionError(f"the worker did not register:\n{log.read_text()}")
        time.sleep(0.2)
    yield proc
    _stop(proc, sig_first=2)
    if proc.poll() is None:
        proc.kill()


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
