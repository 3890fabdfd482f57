"""`sts serve` and `sts worker --count N`: start and supervise the service's processes on one machine.

serve: a private redis-server (unless STS_REDIS_URL is given) bound to loopback only (127.0.0.1 and, where the
machine has it, ::1) on a free port, with `--requirepass` when STS_REDIS_PASSWORD is set, `maxmemory`
(STS_REDIS_MAXMEMORY) with volatile-lru, and an append-only file (`appendfsync everysec`, as in compose): in a
temporary directory removed when serve stops by default (so a supervised restart of Redis loses nothing queued), or
in `--data-dir` so the queue and results also survive serve itself; N worker processes; uvicorn (api_cmd).
Every child is supervised: one that dies is restarted with backoff (Supervisor.watch) while the rest keep serving.
Ctrl-C or SIGTERM stops everything: uvicorn first, then the workers (a running solve may finish within the
workers' STS_SHUTDOWN_GRACE_S, then goes back on the queue without spending a retry; a second Ctrl-C gives it
back at once), then Redis.

A supervisor that dies without stopping them (kill -9, an OOM kill) takes its children with it (issue 25): each
child asks the kernel for a signal when its parent dies (PR_SET_PDEATHSIG, worker/lifeline.py: SIGKILL for the API,
whose port is then free at once; SIGTERM for Redis, which writes its append-only file and exits, and for the
workers, which also watch their parent and give a running job back to the queue at once). A restart waits for the
port and for the previous Redis of the data directory (its pid file) to be gone before it starts its own, and
refuses, saying why, when they are still held after a while. It also refuses a maxmemory too small for the backlog
cap (worker.store.min_maxmemory_bytes).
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
from dataclasses import dataclass
from pathlib import Path

from worker.lifeline import preexec
from worker.settings import WorkerSettings
from worker.store import memory_bytes, min_maxmemory_bytes, redacted, with_password

# The signal each kind of child gets when its supervisor dies (lifeline.preexec): the API holds nothing worth a
# grace (and a graceful uvicorn waits for open event streams, keeping the port); Redis and the workers shut down.
DEATH_SIGNALS = {"api": signal.SIGKILL, "redis": signal.SIGTERM, "workers": signal.SIGTERM}
SUPERVISOR_PID_ENV = (
    "STS_SUPERVISOR_PID"  # a worker watches this pid (worker.runner): gone, it gives its job back
)
REDIS_PIDFILE = "sts-redis.pid"  # in the data directory: the Redis using its append-only file
SERVE_PIDFILE = "sts-serve.pid"  # in a temporary Redis directory: the sts serve it belongs to


def check_maxmemory(maxmemory: str, max_queued_jobs: int) -> str | None:
    """Why `sts serve` must not start with this maxmemory (None: it may start; a warning is printed for an
    uncapped backlog). Waiting jobs cannot be evicted: a Redis they fill refuses the workers' own writes."""
    limit = memory_bytes(maxmemory)
    if limit == 0 or max_queued_jobs == 0:
        return None
    need = min_maxmemory_bytes(max_queued_jobs)
    if limit < need:
        return (
            f"STS_REDIS_MAXMEMORY = {maxmemory} ({limit / 2**20:.1f} MiB) is too small for STS_MAX_QUEUED_JOBS = "
            f"{max_queued_jobs}: waiting jobs are never evicted, and need at least {need / 2**20:.1f} MiB "
            f"(8 MiB + 12 KiB per waiting job, plus a tenth kept for the workers, at least 2 MiB); raise "
            f"STS_REDIS_MAXMEMORY or lower STS_MAX_QUEUED_JOBS"
        )
    return None


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:  # a zombie has ended
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True


def remove_orphaned_temp_dirs(parent: str | None = None) -> list[str]:
    """Remove the temporary Redis directories of services that were killed (kill -9 leaves no `finally` to remove
    them): those whose Redis pid file names a process that has ended. A directory without a pid file may be one
    being started right now, and is left alone."""
    removed = []
    for path in Path(parent or tempfile.gettempdir()).glob("sts-redis-*"):
        pids = []
        for name in (SERVE_PIDFILE, REDIS_PIDFILE):  # Redis removes its own when it stops cleanly
            try:
                pids.append(int((path / name).read_text().strip() or 0))
            except (OSError, ValueError):
                pids.append(0)
        serve_pid, redis_pid = pids
        if serve_pid and not _pid_alive(serve_pid) and not (redis_pid and _pid_alive(redis_pid)):
            shutil.rmtree(path, ignore_errors=True)
            removed.append(str(path))
    return removed


def wait_until_free(host: str, port: int, workdir: str | None, timeout_s: float = 20.0) -> str | None:
    """Wait (bounded) for the port and the data directory's previous Redis to be free; None when they are, else
    why not. A supervisor killed with -9 leaves children that are ending (PR_SET_PDEATHSIG) for a moment."""
    deadline = time.monotonic() + timeout_s
    pidfile = Path(workdir) / REDIS_PIDFILE if workdir else None
    while True:
        held = []
        if pidfile is not None and pidfile.exists():
            try:
                pid = int(pidfile.read_text().strip() or 0)
            except (OSError, ValueError):
                pid = 0
            if pid and pid != os.getpid() and _pid_alive(pid):
                held.append(f"the data directory {workdir} is used by redis-server pid {pid}")
        with socket.socket() as sock:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            try:
                sock.bind((host, port))
            except OSError:
                held.append(f"port {port} on {host or '0.0.0.0'} is in use")
        if not held:
            return None
        if time.monotonic() > deadline:
            return (
                "; ".join(held) + " (another sts serve, or one that was killed and whose children still end)"
            )
        time.sleep(0.2)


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


def redis_server_args(
    port: int, workdir: str, persistent: bool, password: str | None = None, maxmemory: str = "0"
) -> list[str]:
    """redis-server's arguments for the service: loopback only, protected mode, AOF when persistent, and
    `maxmemory` with volatile-lru: only keys with a TTL (results, seeds, labels, progress: a cache that can be
    rebuilt) are evicted, never the queue or a queued job (they have none); when nothing evictable is left a
    write is refused (the API answers 503) instead of anything accepted being dropped."""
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
        "--maxmemory",
        maxmemory,
        "--maxmemory-policy",
        "volatile-lru",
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
    data_dir: str | None = None,
    port: int | None = None,
    password: str | None = None,
    maxmemory: str = "0",
) -> tuple[subprocess.Popen, str, str | None, list[str]]:
    """A private redis-server on loopback; returns (process, url, temp dir to remove or None, its command: the
    supervisor restarts it on the same port and directory, the workers and the API reconnect)."""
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
        remove_orphaned_temp_dirs()
        tmp = workdir = tempfile.mkdtemp(prefix="sts-redis-")
        (Path(tmp) / SERVE_PIDFILE).write_text(str(os.getpid()))  # whose it is, for a later clean-up
    # AOF in the temporary directory too: if Redis dies, the supervisor restarts it on the same files
    cmd = [exe, *redis_server_args(port, workdir, True, password, maxmemory)]
    cmd += ["--pidfile", str(Path(workdir) / REDIS_PIDFILE)]  # a restart waits for this Redis to be gone
    proc = subprocess.Popen(cmd, preexec_fn=preexec(DEATH_SIGNALS["redis"]))  # its own session, dies with us
    if not wait_for_port("127.0.0.1", port, 10, proc):
        proc.kill()
        raise SystemExit(f"redis-server did not start on 127.0.0.1:{port}")
    return proc, with_password(f"redis://127.0.0.1:{port}/0", password), tmp, cmd


@dataclass
class Child:
    """One supervised process: how to start it, and its restart history."""

    group: str
    cmd: list[str]
    env: dict[str, str]
    proc: subprocess.Popen | None = None
    started_at: float = 0.0
    failures: int = 0  # consecutive deaths within RESTART_RESET_S of a start
    restart_at: float | None = None


RESTART_RESET_S = 60.0  # a child that lived this long starts its backoff afresh when it dies


class Supervisor:
    """Children in their own sessions, so one Ctrl-C reaches us only and we stop them in order.

    `watch` restarts a child that dies (kill -9, a crash, an outage it did not survive) after a backoff that
    doubles from `backoff_s` to `backoff_max_s` while it keeps dying soon after its start; the other children
    keep running meanwhile (the API keeps answering while a worker is replaced). Every death and restart is
    logged with the child's pid, exit status and the delay."""

    def __init__(self, backoff_s: float = 1.0, backoff_max_s: float = 30.0) -> None:
        self.children: list[Child] = []
        self.stopping = False
        self.hurry = False  # a second signal while stopping: the workers were told to give their jobs back
        self.backoff_s, self.backoff_max_s = backoff_s, backoff_max_s

    def _spawn(self, child: Child) -> subprocess.Popen:
        # its own session (Ctrl-C reaches us only), and it dies with us however we die (worker/lifeline.py)
        sig = DEATH_SIGNALS.get(child.group, signal.SIGTERM)
        env = {**child.env, SUPERVISOR_PID_ENV: str(os.getpid())}
        child.proc = subprocess.Popen(child.cmd, env=env, preexec_fn=preexec(sig))
        child.started_at = time.monotonic()
        child.restart_at = None
        return child.proc

    def start(self, group: str, cmd: list[str], env: dict[str, str]) -> subprocess.Popen:
        child = Child(group, cmd, env)
        self.children.append(child)
        return self._spawn(child)

    def adopt(self, group: str, proc: subprocess.Popen, cmd: list[str] | None = None) -> None:
        """A child started elsewhere (the private Redis); with `cmd` it is restarted like the others."""
        child = Child(group, cmd or [], {}, proc=proc, started_at=time.monotonic())
        self.children.append(child)

    def all(self) -> list[subprocess.Popen]:
        return [c.proc for c in self.children if c.proc is not None]

    def procs(self, group: str) -> list[subprocess.Popen]:
        return [c.proc for c in self.children if c.group == group and c.proc is not None]

    def stop(self, order: list[str], grace_s: float = 5.0, worker_grace_s: float | None = None) -> None:
        """Stop the groups in order. Workers get SIGTERM (RQ's warm shutdown: a running solve may finish within
        the worker's own STS_SHUTDOWN_GRACE_S, then it is put back on the queue without spending a retry), then
        a second SIGTERM (give the job back now), then SIGKILL."""
        self.stopping = True
        for name in order:
            procs = [p for p in self.procs(name) if p.poll() is None]
            for p in procs:
                p.send_signal(signal.SIGTERM)
            wait_s = grace_s if name != "workers" or worker_grace_s is None else worker_grace_s + 10
            deadline = time.monotonic() + wait_s
            for p in procs:
                try:
                    while p.poll() is None and time.monotonic() < deadline:
                        if self.hurry and name == "workers":  # told to give back: 10 s from now at most
                            deadline = min(deadline, time.monotonic() + 10)
                        time.sleep(0.1)
                    p.wait(timeout=0.1)
                except subprocess.TimeoutExpired:
                    if name == "workers":
                        _log(f"worker pid {p.pid} still busy after {wait_s:.0f} s: giving its job back now")
                        p.send_signal(signal.SIGTERM)
                        try:
                            p.wait(timeout=10)
                            continue
                        except subprocess.TimeoutExpired:
                            pass
                    _log(f"{name} pid {p.pid} did not stop: killed")
                    p.kill()
                    p.wait(timeout=5)

    def watch(self, stop_flag: list[bool], once: bool = False) -> None:
        """Until asked to stop: restart every child that dies, with backoff (see the class docstring)."""
        while not stop_flag[0]:
            now = time.monotonic()
            for child in self.children:
                proc = child.proc
                if child.restart_at is not None:
                    if now >= child.restart_at and not stop_flag[0]:
                        self._spawn(child)
                        _log(f"{child.group}: restarted as pid {child.proc.pid if child.proc else '?'}")
                    continue
                if proc is None or proc.poll() is None:
                    continue
                lived = now - child.started_at
                child.failures = 1 if lived >= RESTART_RESET_S else child.failures + 1
                delay = min(self.backoff_max_s, self.backoff_s * 2 ** (child.failures - 1))
                code = proc.returncode
                how = f"killed by signal {-code}" if code is not None and code < 0 else f"exited with {code}"
                if not child.cmd:
                    _log(f"{child.group} (pid {proc.pid}) {how}; it cannot be restarted from here")
                    child.proc = None
                    continue
                _log(
                    f"{child.group} (pid {proc.pid}) {how} after {lived:.1f} s; restarting in {delay:.1f} s "
                    f"(death {child.failures} in a row)"
                )
                child.restart_at = now + delay
            if once:
                return
            time.sleep(0.2)


def _log(message: str) -> None:
    print(f"{time.strftime('%H:%M:%S')} sts serve: {message}", file=sys.stderr, flush=True)


def _install_stop_handlers(flag: list[bool], sup: Supervisor | None = None) -> None:
    """The first Ctrl-C/SIGTERM stops the service (running solves may finish); a second one, while stopping,
    has the workers give their jobs back to the queue at once."""

    def handler(signum: int, frame: object) -> None:
        if flag[0] and sup is not None and sup.stopping and not sup.hurry:
            sup.hurry = True
            for p in sup.procs("workers"):
                if p.poll() is None:
                    p.send_signal(signal.SIGTERM)
        flag[0] = True

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)


def worker_cmd(prepare: bool = True) -> list[str]:
    cmd = [sys.executable, "-m", "worker.cli", "worker", "--count", "1"]
    return cmd if prepare else [*cmd, "--no-prepare"]


def api_cmd(host: str, port: int) -> list[str]:
    """uvicorn with the API's own protocol (app/server.py: a read deadline per request, so slow clients are
    closed) and without X-Forwarded-For (uvicorn trusts it from loopback: a local client could pick its own
    address, the identity rate limits and caps are kept per). The same in docker-compose.yml."""
    return [
        sys.executable,
        "-m",
        "uvicorn",
        "app.main:app",
        "--host",
        host,
        "--port",
        str(port),
        "--http",
        "app.server:DeadlineProtocol",
        "--no-proxy-headers",
        "--no-access-log",
    ]


def serve(host: str, port: int, workers: int, data_dir: str | None = None) -> int:
    env = dict(os.environ)
    settings = WorkerSettings()
    sup = Supervisor(settings.restart_backoff_s, settings.restart_backoff_max_s)
    stop = [False]
    _install_stop_handlers(stop, sup)
    tmp = None
    redis_url = env.get("STS_REDIS_URL")
    if not redis_url:
        why = check_maxmemory(settings.redis_maxmemory, settings.max_queued_jobs)
        if why is not None:
            raise SystemExit(f"sts serve: {why}")
        if settings.max_queued_jobs == 0 and memory_bytes(settings.redis_maxmemory) > 0:
            _log(
                "warning: STS_MAX_QUEUED_JOBS = 0 (no backlog cap): waiting jobs may fill Redis' maxmemory "
                f"{settings.redis_maxmemory}; the API then refuses new work (503 redis-full)"
            )
    why = wait_until_free(host, port, None if redis_url else data_dir)
    if why is not None:
        raise SystemExit(f"sts serve: cannot start: {why}")
    try:
        if redis_url:
            print(f"using Redis at {redacted(redis_url)}", flush=True)
        else:
            password = env.get("STS_REDIS_PASSWORD") or None
            proc, redis_url, tmp, cmd = start_redis(
                data_dir, password=password, maxmemory=settings.redis_maxmemory
            )
            sup.adopt("redis", proc, cmd)
            env["STS_REDIS_URL"] = redis_url
            print(
                f"started redis-server at {redacted(redis_url)} "
                f"(AOF in {data_dir if data_dir else 'a temporary directory, removed at the end'}"
                f"{', password required' if password else ''}, maxmemory {settings.redis_maxmemory} volatile-lru)",
                flush=True,
            )
        for _ in range(workers):
            sup.start("workers", worker_cmd(), env)
        api = sup.start("api", api_cmd(host, port), env)
        shown = "127.0.0.1" if host in ("0.0.0.0", "") else host
        if wait_for_port(shown, port, 30, api):
            print(
                f"STS Optimizer is up: http://{shown}:{port}/  (API docs http://{shown}:{port}/docs; "
                f"{workers} worker{'s' if workers != 1 else ''}; Ctrl-C stops)",
                flush=True,
            )
        sup.watch(stop)
        return 0
    finally:
        print("stopping the service...", flush=True)
        sup.stop(["api", "workers", "redis"], worker_grace_s=settings.shutdown_grace_s)
        if tmp:
            shutil.rmtree(tmp, ignore_errors=True)
        print("stopped", flush=True)


def workers_only(count: int, prepare: bool = True) -> int:
    """`sts worker --count N` with N > 1: N worker processes joining STS_REDIS_URL, supervised (restarted)."""
    settings = WorkerSettings()
    print(
        f"starting {count} workers on {redacted(settings.redis_url)} queue {settings.queue_name}", flush=True
    )
    sup = Supervisor(settings.restart_backoff_s, settings.restart_backoff_max_s)
    stop = [False]
    _install_stop_handlers(stop, sup)
    try:
        for _ in range(count):
            sup.start("workers", worker_cmd(prepare), dict(os.environ))
        sup.watch(stop)
        return 0
    finally:
        sup.stop(["workers"], worker_grace_s=settings.shutdown_grace_s)
