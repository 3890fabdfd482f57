"""Real processes for the reliability tests: redis-server started with the service's own arguments
(worker.serve.redis_server_args: loopback, volatile-lru under maxmemory, AOF when persistent), RQ workers
(`sts worker`) and the API as `sts serve` runs it (worker.serve.api_cmd).

Everything listens on 127.0.0.1 only, every wait is bounded, and every process started here is stopped here.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import httpx
import pytest
import redis

from worker.serve import api_cmd, free_port, redis_server_args, wait_for_port

REPO = Path(__file__).resolve().parents[2]
CACHE_DIR = os.environ.get("STS_CACHE_DIR", str(REPO / ".sts-cache"))
WORKER_READY_S = 240  # a first compile of a node count on a fresh machine takes ~20 s
# Fast liveness for the tests: heartbeat every 1 s, a started job is abandoned 4 s after its last heartbeat,
# and an idle worker wakes (and runs maintenance) every second.
FAST_LIVENESS = {
    "STS_WORKER_TTL_S": "16",
    "STS_JOB_MONITORING_INTERVAL_S": "1",
    "STS_HEARTBEAT_GRACE_S": "3",
    "STS_MAINTENANCE_INTERVAL_S": "2",
}


@dataclass
class RedisProc:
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
            pytest.skip("redis-server is not installed (./scripts/install installs it)")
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
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5)
        self.proc = None


def env_for(redis_url: str, **extra: str) -> dict[str, str]:
    env = dict(os.environ)
    env.update({"STS_REDIS_URL": redis_url, "STS_CACHE_DIR": CACHE_DIR, "PYTHONUNBUFFERED": "1"})
    env.update(extra)
    return env


def stop_proc(proc: subprocess.Popen, sig: int = signal.SIGTERM, timeout_s: float = 15) -> None:
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)


class Procs:
    """Processes started by one test, stopped (workers warm first) when it ends."""

    def __init__(self, tmp: Path) -> None:
        self.tmp = tmp
        self.workers: list[subprocess.Popen] = []
        self.apis: list[subprocess.Popen] = []
        self.redises: list[RedisProc] = []

    def redis(
        self, persistent: bool = False, password: str | None = None, name: str = "redis", maxmemory: str = "0"
    ) -> RedisProc:
        workdir = self.tmp / name
        workdir.mkdir(exist_ok=True)
        server = RedisProc(workdir, persistent=persistent, password=password, maxmemory=maxmemory)
        server.start()
        self.redises.append(server)
        return server

    def worker(
        self, redis_url: str, prepare_nodes: int | None = 20, wait: bool = True, **env: str
    ) -> subprocess.Popen:
        """One `sts worker` process (fast liveness settings); waits until it has registered with RQ."""
        from rq import Worker

        conn = redis.Redis.from_url(redis_url)
        cmd = [sys.executable, "-m", "worker.cli", "worker", "--count", "1"]
        extra = {**FAST_LIVENESS, **env}
        if prepare_nodes is None:
            cmd.append("--no-prepare")
        else:
            extra.setdefault("STS_PREPARE_NUM_NODES", str(prepare_nodes))
        log = self.tmp / f"worker-{len(self.workers)}.log"
        fh = open(log, "w")  # noqa: SIM115
        proc = subprocess.Popen(
            cmd, cwd=REPO, env=env_for(redis_url, **extra), stdout=fh, stderr=subprocess.STDOUT
        )
        self.workers.append(proc)
        deadline = time.monotonic() + WORKER_READY_S
        while wait:
            if any(w.pid == proc.pid for w in Worker.all(connection=conn)):
                break
            assert proc.poll() is None, f"the worker exited:\n{log.read_text()}"
            assert time.monotonic() < deadline, f"the worker did not register:\n{log.read_text()}"
            time.sleep(0.1)
        return proc

    def api(self, redis_url: str, **env: str) -> str:
        port = free_port()
        log = self.tmp / f"api-{len(self.apis)}.log"
        fh = open(log, "w")  # noqa: SIM115
        extra = {"STS_RATE_LIMIT_PER_MIN": "0", **env}
        proc = subprocess.Popen(
            api_cmd("127.0.0.1", port),  # the server `sts serve` and compose run
            cwd=REPO,
            env=env_for(redis_url, **extra),
            stdout=fh,
            stderr=subprocess.STDOUT,
        )
        self.apis.append(proc)
        assert wait_for_port("127.0.0.1", port, 30, proc), f"uvicorn did not start:\n{log.read_text()}"
        return f"http://127.0.0.1:{port}"

    def close(self) -> None:
        for p in self.apis:
            stop_proc(p)
        for p in self.workers:
            stop_proc(p, signal.SIGINT, timeout_s=20)
        for r in self.redises:
            r.stop()


@pytest.fixture()
def procs(tmp_path: Path) -> Iterator[Procs]:
    p = Procs(tmp_path)
    try:
        yield p
    finally:
        p.close()


def poll_until_done(client: httpx.Client, sid: str, timeout_s: float) -> dict:
    """GET /solves/{id} until finished or failed (bounded); a 503 while Redis is away is retried."""
    deadline = time.monotonic() + timeout_s
    while True:
        r = client.get(f"/api/v1/solves/{sid}")
        if r.status_code == 200 and r.json()["status"] in ("finished", "failed"):
            return r.json()
        assert r.status_code in (200, 503), r.text
        assert time.monotonic() < deadline, f"solve {sid} not done after {timeout_s} s: {r.text[:300]}"
        time.sleep(0.1)


def wait_status(
    client: httpx.Client, sid: str, wanted: str, timeout_s: float, progress: bool = False
) -> dict:
    """Poll until the solve is `wanted` (and, with progress=True, IPOPT has reported an iteration: mid-solve)."""
    deadline = time.monotonic() + timeout_s
    while True:
        body = client.get(f"/api/v1/solves/{sid}").json()
        if body["status"] == wanted and (not progress or body["progress"] is not None):
            return body
        assert body["status"] not in ("finished", "failed") or body["status"] == wanted, body
        assert time.monotonic() < deadline, f"solve {sid} not {wanted} after {timeout_s} s: {body['status']}"
        time.sleep(0.05)


def horse_pids(worker_pid: int) -> list[int]:
    """The work horse(s) of an RQ worker: its child processes, read from /proc."""
    out: list[int] = []
    task_dir = Path(f"/proc/{worker_pid}/task")
    for task in task_dir.iterdir() if task_dir.exists() else []:
        children = (task / "children").read_text().split()
        out += [int(c) for c in children]
    return out
