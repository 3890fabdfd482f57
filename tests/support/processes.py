"""Real processes: a redis-server started with the service's own arguments (worker.serve.redis_server_args:
loopback, volatile-lru under maxmemory, AOF when persistent), RQ workers (`sts worker`) and the API as
`sts serve` runs it (worker.serve.api_cmd).

Used by every test tier's conftest and by bench/. Everything listens on 127.0.0.1 only, every wait is bounded,
and whoever starts a process here stops it (`Procs` stops what it started).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import httpx
import redis

from worker.serve import api_cmd, free_port, redis_server_args, wait_for_port

REPO = Path(__file__).resolve().parents[2]
CACHE_DIR = os.environ.get("STS_CACHE_DIR", str(REPO / ".sts-cache"))
WORKER_READY_S = 240  # a first compile of a node count on a fresh machine takes ~20 s
API_READY_S = 30
# Fast liveness for the tests that kill workers: heartbeat every 1 s, a started job is abandoned 4 s after its
# last heartbeat, and an idle worker wakes (and runs maintenance) every second.
FAST_LIVENESS = {
    "STS_WORKER_TTL_S": "16",
    "STS_JOB_MONITORING_INTERVAL_S": "1",
    "STS_HEARTBEAT_GRACE_S": "3",
    "STS_MAINTENANCE_INTERVAL_S": "2",
}


class Unavailable(RuntimeError):
    """A part the harness needs is not installed (the tests skip, saying which)."""


@dataclass
class RedisServer:
    workdir: Path
    persistent: bool = False
    password: str | None = None
    maxmemory: str = "0"
    port: int = field(default_factory=free_port)
    proc: subprocess.Popen | None = None

    @property
    def url(self) -> str:
        auth = f":{self.password}@" if self.password else ""
        return f"redis://{auth}127.0.0.1:{self.port}/0"

    def client(self) -> redis.Redis:
        return redis.Redis.from_url(self.url, socket_timeout=5)

    def start(self) -> None:
        exe = shutil.which("redis-server")
        if exe is None:
            raise Unavailable("redis-server is not installed (./scripts/install installs it)")
        self.workdir.mkdir(parents=True, exist_ok=True)
        args = redis_server_args(self.port, str(self.workdir), self.persistent, self.password, self.maxmemory)
        log = open(self.workdir / "redis.log", "a")  # noqa: SIM115 - closed with the process
        self.proc = subprocess.Popen([exe, *args], stdout=log, stderr=subprocess.STDOUT)
        assert wait_for_port("127.0.0.1", self.port, 10, self.proc), "redis-server did not start"
        deadline = time.monotonic() + 20  # an AOF is loaded before PING answers
        while True:
            try:
                if self.client().ping():
                    return
            except redis.exceptions.RedisError:
                pass
            assert time.monotonic() < deadline, "redis-server does not answer PING"
            time.sleep(0.05)

    def stop(self, sig: int = signal.SIGTERM) -> None:
        if self.proc is not None:
            stop_proc(self.proc, sig, timeout_s=10)
        self.proc = None


def start_redis_server(workdir: Path, **options: object) -> RedisServer:
    """A throwaway redis-server on a free loopback port (options: persistent, password, maxmemory)."""
    server = RedisServer(workdir, **options)  # type: ignore[arg-type]
    server.start()
    return server


def env_for(redis_url: str, **extra: str) -> dict[str, str]:
    env = dict(os.environ)
    env.update({"STS_REDIS_URL": redis_url, "STS_CACHE_DIR": CACHE_DIR, "PYTHONUNBUFFERED": "1"})
    env.update(extra)
    return env


def stop_proc(proc: subprocess.Popen, sig: int = signal.SIGTERM, timeout_s: float = 15) -> None:
    """`sig`, then SIGKILL if the process has not ended within `timeout_s`."""
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(timeout=timeout_s)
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

    def stop(self) -> None:
        stop_proc(self.proc)


def start_api(redis_url: str, log: Path | None, repo: Path = REPO, **env: str) -> ApiServer:
    """The API as `sts serve` runs it, on a free loopback port; returns once it accepts connections.

    `log` None drops its output (bench/); `repo` is the checkout whose code runs (bench/identical.py)."""
    port = free_port()
    fh = open(log, "w") if log else subprocess.DEVNULL  # noqa: SIM115 - closed when the process ends
    proc = subprocess.Popen(
        api_cmd("127.0.0.1", port),
        cwd=repo,
        env=env_for(redis_url, **{"PYTHONPATH": str(repo), **env}),
        stdout=fh,
        stderr=subprocess.STDOUT,
    )
    if not wait_for_port("127.0.0.1", port, API_READY_S, proc):
        stop_proc(proc)
        raise AssertionError("uvicorn did not start" + (f":\n{log.read_text()}" if log else ""))
    return ApiServer(proc, f"http://127.0.0.1:{port}", log or Path(os.devnull))


def start_worker(
    redis_url: str,
    log: Path | None,
    nodes: int | None,
    count: int = 1,
    wait: bool = True,
    prepare: bool = True,
    repo: Path = REPO,
    **env: str,
) -> subprocess.Popen:
    """Real RQ worker processes (the `sts worker` entry point) prepared for `nodes` (None: the worker's own
    default; prepare=False: nothing); with `wait`, returns once one of them has registered with RQ."""
    cmd = [sys.executable, "-m", "worker.cli", "worker", "--count", str(count)]
    if not prepare:
        cmd.append("--no-prepare")
    elif nodes is not None:
        env.setdefault("STS_PREPARE_NUM_NODES", str(nodes))
    fh = open(log, "w") if log else subprocess.DEVNULL  # noqa: SIM115 - closed when the process ends
    environ = env_for(redis_url, **{"PYTHONPATH": str(repo), **env})
    proc = subprocess.Popen(cmd, cwd=repo, env=environ, stdout=fh, stderr=subprocess.STDOUT)
    if wait:
        try:
            wait_registered(redis_url, proc, log, count)
        except AssertionError:
            stop_proc(proc)
            raise
    return proc


def stop_worker(proc: subprocess.Popen, timeout_s: float = 20) -> None:
    stop_proc(proc, signal.SIGINT, timeout_s=timeout_s)  # SIGINT: RQ's warm shutdown


class Procs:
    """Processes started by one test, stopped (workers warm first) when it ends."""

    def __init__(self, tmp: Path, missing: Callable[[str], object] | None = None) -> None:
        """`missing(reason)` is called when a part is not installed (tests pass pytest.skip)."""
        self.tmp = tmp
        self.missing = missing
        self.workers: list[subprocess.Popen] = []
        self.apis: list[subprocess.Popen] = []
        self.redises: list[RedisServer] = []

    def redis(
        self, persistent: bool = False, password: str | None = None, name: str = "redis", maxmemory: str = "0"
    ) -> RedisServer:
        server = RedisServer(self.tmp / name, persistent=persistent, password=password, maxmemory=maxmemory)
        self.redises.append(server)
        try:
            server.start()
        except Unavailable as e:
            if self.missing is None:
                raise
            self.missing(str(e))
        return server

    def worker(
        self, redis_url: str, prepare_nodes: int | None = 20, wait: bool = True, **env: str
    ) -> subprocess.Popen:
        """One `sts worker` process (fast liveness settings); waits until it has registered with RQ."""
        log = self.tmp / f"worker-{len(self.workers)}.log"
        extra = {**FAST_LIVENESS, **env}
        proc = start_worker(
            redis_url, log, prepare_nodes, wait=False, prepare=prepare_nodes is not None, **extra
        )
        self.workers.append(proc)
        if wait:
            wait_registered(redis_url, proc, log)
        return proc

    def api(self, redis_url: str, **env: str) -> str:
        server = start_api(
            redis_url, self.tmp / f"api-{len(self.apis)}.log", **{"STS_RATE_LIMIT_PER_MIN": "0", **env}
        )
        self.apis.append(server.proc)
        return server.base_url

    def close(self) -> None:
        for p in self.apis:
            stop_proc(p)
        for p in self.workers:
            stop_worker(p)
        for r in self.redises:
            r.stop()


def wait_registered(redis_url: str, proc: subprocess.Popen, log: Path | None, count: int = 1) -> None:
    """Until the worker process `proc` has registered with RQ (bounded; fails with its log). `--count N > 1`
    supervises N children: any of them registering means the group is up."""
    from rq import Worker

    conn = redis.Redis.from_url(redis_url)
    deadline = time.monotonic() + WORKER_READY_S
    while True:
        workers = Worker.all(connection=conn)
        if any(w.pid == proc.pid for w in workers) or (count > 1 and workers):
            return
        output = log.read_text() if log else ""
        assert proc.poll() is None, f"the worker exited:\n{output}"
        assert time.monotonic() < deadline, f"the worker did not register:\n{output}"
        time.sleep(0.1)
