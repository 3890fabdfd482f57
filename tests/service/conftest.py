"""Real parts: a redis-server on a free port, a real RQ worker process, the real app over HTTP (uvicorn).

Every wait is bounded; every process started here is stopped here.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import httpx
import pytest
import redis

from worker.serve import free_port, wait_for_port

REPO = Path(__file__).resolve().parents[2]
CACHE_DIR = os.environ.get("STS_CACHE_DIR", str(REPO / ".sts-cache"))
TEST_NODES = 20  # node count used by the solve tests; the worker prepares (compiles) it at start
WORKER_READY_S = 240  # a first compile on a fresh machine takes ~20 s per node count


@dataclass
class RedisServer:
    port: int
    workdir: Path
    proc: subprocess.Popen | None = None

    @property
    def url(self) -> str:
        return f"redis://127.0.0.1:{self.port}/0"

    def start(self) -> None:
        exe = shutil.which("redis-server")
        if exe is None:
            pytest.skip("redis-server is not installed (./scripts/install installs it)")
        self.proc = subprocess.Popen(
            [exe, "--port", str(self.port), "--bind", "127.0.0.1", "--save", "", "--appendonly", "no",
             "--dir", str(self.workdir), "--loglevel", "warning"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )
        assert wait_for_port("127.0.0.1", self.port, 10, self.proc), "redis-server did not start"
        client = redis.Redis.from_url(self.url)
        deadline = time.monotonic() + 10
        while True:
            try:
                client.ping()
                break
            except redis.exceptions.RedisError:
                assert time.monotonic() < deadline, "redis-server does not answer PING"
                time.sleep(0.05)

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5)
        self.proc = None


def _env(redis_url: str, **extra: str) -> dict[str, str]:
    env = dict(os.environ)
    env.update({"STS_REDIS_URL": redis_url, "STS_CACHE_DIR": CACHE_DIR, "PYTHONUNBUFFERED": "1"})
    env.update(extra)
    return env


def _stop(proc: subprocess.Popen, sig_first: int = 15) -> None:
    if proc.poll() is None:
        proc.send_signal(sig_first)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)


@dataclass
class ApiServer:
    proc: subprocess.Popen
    base_url: str
    log: Path

    def client(self, timeout: float = 15.0) -> httpx.Client:
        return httpx.Client(base_url=self.base_url, timeout=timeout)


def start_api(redis_url: str, log: Path, **env: str) -> ApiServer:
    port = free_port()
    fh = open(log, "w")  # noqa: SIM115 - closed when the process ends
    proc = subprocess.Popen(
        [sys.executable, "-m", "uvicorn", "app.main:app", "--host", "127.0.0.1", "--port", str(port),
         "--no-access-log"],
        cwd=REPO, env=_env(redis_url, **env), stdout=fh, stderr=subprocess.STDOUT,
    )
    if not wait_for_port("127.0.0.1", port, 30, proc):
        _stop(proc)
        raise AssertionError(f"uvicorn did not start:\n{log.read_text()}")
    return ApiServer(proc, f"http://127.0.0.1:{port}", log)


@pytest.fixture(scope="session")
def artifacts(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("service")


@pytest.fixture(scope="session")
def redis_server(artifacts: Path) -> Iterator[RedisServer]:
    server = start_redis_server(artifacts / "redis-main")
    yield server
    server.stop()


def start_redis_server(workdir: Path) -> RedisServer:
    """A throwaway redis-server on a free loopback port, keeping nothing on disk."""
    workdir.mkdir(parents=True, exist_ok=True)
    server = RedisServer(free_port(), workdir)
    server.start()
    return server


def start_worker(redis_url: str, log: Path, nodes: int, count: int = 1, **env: str) -> subprocess.Popen:
    """Real RQ worker processes (the `sts worker` entry point), prepared for `nodes`; returns once one registered."""
    fh = open(log, "w")  # noqa: SIM115 - closed when the process ends
    proc = subprocess.Popen(
        [sys.executable, "-m", "worker.cli", "worker", "--count", str(count)],
        cwd=REPO,
        env=_env(redis_url, STS_PREPARE_NUM_NODES=str(nodes), **env),
        stdout=fh,
        stderr=subprocess.STDOUT,
    )
    conn = redis.Redis.from_url(redis_url)
    from rq import Worker

    deadline = time.monotonic() + WORKER_READY_S
    while Worker.count(connection=conn) < 1:
        if proc.poll() is not None or time.monotonic() > deadline:
            _stop(proc)
            raise AssertionError(f"the worker did not register:\n{log.read_text()}")
        time.sleep(0.2)
    return proc


def stop_worker(proc: subprocess.Popen) -> None:
    _stop(proc, sig_first=2)  # SIGINT: RQ's warm shutdown
    if proc.poll() is None:
        proc.kill()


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
    _stop(server.proc)


@pytest.fixture()
def client(api: ApiServer) -> Iterator[httpx.Client]:
    with api.client() as c:
        yield c


@pytest.fixture(scope="session")
def rconn(redis_server: RedisServer) -> redis.Redis:
    return redis.Redis.from_url(redis_server.url)


def wait_finished(client: httpx.Client, sid: str, timeout_s: float = 120.0) -> dict:
    """Poll GET /solves/{id} until finished or failed (bounded)."""
    deadline = time.monotonic() + timeout_s
    while True:
        r = client.get(f"/api/v1/solves/{sid}")
        assert r.status_code == 200, r.text
        body = r.json()
        if body["status"] in ("finished", "failed"):
            return body
        assert time.monotonic() < deadline, f"solve {sid} still {body['status']} after {timeout_s} s"
        time.sleep(0.1)
