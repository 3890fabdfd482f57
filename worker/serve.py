"""`sts serve` and `sts worker --count N`: start and supervise the service's processes on one machine.

serve: a private redis-server (unless STS_REDIS_URL is given) bound to loopback only (127.0.0.1 and, where the
machine has it, ::1) on a free port, with `--requirepass` when STS_REDIS_PASSWORD is set and `noeviction` -- ephemeral
(`--save "" --appendonly no`, in a temporary directory) by default, or with an append-only file in `--data-dir`
(`appendfsync everysec`, as in compose) so the queue and results survive a restart; N worker processes; uvicorn.
Ctrl-C or SIGTERM stops everything: uvicorn first, then the workers (warm shutdown: a running solve may finish; then
cold after 5 s, since an idle RQ worker only notices a warm shutdown when its blocking dequeue returns), then Redis.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from worker.settings import WorkerSettings
from worker.store import redacted, with_password


def free_port(host: str = "127.0.0.1") -> int:
    with socket.socket() as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def wait_for_port(host: str, port: int, timeout_s: float, proc: subprocess.Popen | None = None) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc is not None and proc.poll() is not None:
            return False
        try:
            with socket.create_connection((host, port), timeout=0.5):
                return True
        except OSError:
            time.sleep(0.05)
    return False


def redis_server_args(port: int, workdir: str, persistent: bool, password: str | None = None) -> list[str]:
    """redis-server's arguments for the service: loopback only, protected mode, noeviction, AOF when persistent."""
    persistence = (
        ["--appendonly", "yes", "--appendfsync", "everysec"] if persistent else ["--appendonly", "no"]
    )
    args = [
        "--port",
        str(port),
        "--bind",
        "127.0.0.1",
        "-::1",  # "-": skipped where the machine has no IPv6 loopback
        "--protected-mode",
        "yes",
        "--dir",
        workdir,
        "--maxmemory-policy",
        "noeviction",
        "--daemonize",
        "no",
        "--loglevel",
        "warning",
        "--save",
        "",
        *persistence,
    ]
    if password:
        args += ["--requirepass", password]
    return args


def start_redis(
    data_dir: str | None = None, port: int | None = None, password: str | None = None
) -> tuple[subprocess.Popen, str, str | None]:
    """A private redis-server on loopback; returns (process, url, temp dir to remove or None)."""
    exe = shutil.which("redis-server")
    if exe is None:
        raise SystemExit(
            "redis-server not found: run ./scripts/install (it installs it) or set STS_REDIS_URL"
        )
    port = port or free_port()
    tmp = None
    if data_dir:
        Path(data_dir).mkdir(parents=True, exist_ok=True)
        workdir = data_dir
    else:
        tmp = workdir = tempfile.mkdtemp(prefix="sts-redis-")
    cmd = [exe, *redis_server_args(port, workdir, bool(data_dir), password)]
    proc = subprocess.Popen(cmd, start_new_session=True)
    if not wait_for_port("127.0.0.1", port, 10, proc):
        proc.kill()
        raise SystemExit(f"redis-server did not start on 127.0.0.1:{port}")
    return proc, with_password(f"redis://127.0.0.1:{port}/0", password), tmp


class Supervisor:
    """Children in their own sessions, so one Ctrl-C reaches us only and we stop them in order."""

    def __init__(self) -> None:
        self.groups: list[tuple[str, list[subprocess.Popen]]] = []
        self.stopping = False

    def start(self, group: str, cmd: list[str], env: dict[str, str]) -> subprocess.Popen:
        proc = subprocess.Popen(cmd, env=env, start_new_session=True)
        for name, procs in self.groups:
            if name == group:
                procs.append(proc)
                return proc
        self.groups.append((group, [proc]))
        return proc

    def adopt(self, group: str, proc: subprocess.Popen) -> None:
        self.groups.append((group, [proc]))

    def all(self) -> list[subprocess.Popen]:
        return [p for _, procs in self.groups for p in procs]

    def stop(self, order: list[str], grace_s: float = 5.0) -> None:
        self.stopping = True
        by_name = dict(self.groups)
        for name in order:
            procs = [p for p in by_name.get(name, []) if p.poll() is None]
            for p in procs:
                p.send_signal(signal.SIGTERM if name != "workers" else signal.SIGINT)
            deadline = time.monotonic() + grace_s
            for p in procs:
                try:
                    p.wait(timeout=max(0.1, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    if name == "workers":  # second signal: RQ's cold shutdown (kills the work horse)
                        p.send_signal(signal.SIGINT)
                        try:
                            p.wait(timeout=3)
                            continue
                        except subprocess.TimeoutExpired:
                            pass
                    p.kill()
                    p.wait(timeout=5)

    def watch(self, stop_flag: list[bool]) -> str | None:
        """Block until asked to stop or a child dies; returns the dead child's group, if any."""
        while not stop_flag[0]:
            for name, procs in self.groups:
                for p in procs:
                    if p.poll() is not None:
                        return f"{name} (pid {p.pid}) exited with {p.returncode}"
            time.sleep(0.2)
        return None


def _install_stop_handlers(flag: list[bool]) -> None:
    def handler(signum: int, frame: object) -> None:
        flag[0] = True

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)


def worker_cmd(prepare: bool = True) -> list[str]:
    cmd = [sys.executable, "-m", "worker.cli", "worker", "--count", "1"]
    return cmd if prepare else [*cmd, "--no-prepare"]


def serve(host: str, port: int, workers: int, data_dir: str | None = None) -> int:
    env = dict(os.environ)
    sup = Supervisor()
    stop = [False]
    _install_stop_handlers(stop)
    tmp = None
    redis_url = env.get("STS_REDIS_URL")
    try:
        if redis_url:
            print(f"using Redis at {redacted(redis_url)}", flush=True)
        else:
            proc, redis_url, tmp = start_redis(data_dir, password=env.get("STS_REDIS_PASSWORD") or None)
            sup.adopt("redis", proc)
            env["STS_REDIS_URL"] = redis_url
            print(
                f"started redis-server at {redacted(redis_url)} "
                f"({'AOF in ' + data_dir if data_dir else 'ephemeral'}"
                f"{', password required' if env.get('STS_REDIS_PASSWORD') else ''})",
                flush=True,
            )
        for _ in range(workers):
            sup.start("workers", worker_cmd(), env)
        api = sup.start(
            "api",
            [
                sys.executable,
                "-m",
                "uvicorn",
                "app.main:app",
                "--host",
                host,
                "--port",
                str(port),
                "--no-access-log",
            ],
            env,
        )
        shown = "127.0.0.1" if host in ("0.0.0.0", "") else host
        if wait_for_port(shown, port, 30, api):
            print(
                f"STS Optimizer is up: http://{shown}:{port}/  (API docs http://{shown}:{port}/docs; "
                f"{workers} worker{'s' if workers != 1 else ''}; Ctrl-C stops)",
                flush=True,
            )
        died = sup.watch(stop)
        if died:
            print(f"stopping: {died}", file=sys.stderr, flush=True)
        return 1 if died else 0
    finally:
        print("stopping the service...", flush=True)
        sup.stop(["api", "workers", "redis"])
        if tmp:
            shutil.rmtree(tmp, ignore_errors=True)
        print("stopped", flush=True)


def workers_only(count: int, prepare: bool = True) -> int:
    """`sts worker --count N` with N > 1: N worker processes joining STS_REDIS_URL, supervised."""
    settings = WorkerSettings()
    print(
        f"starting {count} workers on {redacted(settings.redis_url)} queue {settings.queue_name}", flush=True
    )
    sup = Supervisor()
    stop = [False]
    _install_stop_handlers(stop)
    try:
        for _ in range(count):
            sup.start("workers", worker_cmd(prepare), dict(os.environ))
        died = sup.watch(stop)
        return 1 if died else 0
    finally:
        sup.stop(["workers"])
