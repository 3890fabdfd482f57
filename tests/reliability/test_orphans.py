"""A supervisor killed with -9 takes its children with it (issue 25): its Redis, API and workers end (each asked the
kernel for a signal on its parent's death), and a restarted `sts serve` finds the port and the data directory free.
`sts serve` also refuses a maxmemory too small for its backlog cap. Real processes throughout."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest

from tests.support.processes import FAST_LIVENESS, REPO, env_for
from worker.serve import check_maxmemory, free_port
from worker.store import memory_bytes, min_maxmemory_bytes

pytestmark = pytest.mark.slow


def _children(pid: int) -> dict[int, str]:
    out = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
                if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                    out[int(entry)] = Path(f"/proc/{entry}/cmdline").read_text().replace("\0", " ")
            except (OSError, ValueError, IndexError):
                pass
    return out


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return False


def _serve(
    tmp_path: Path, port: int, data_dir: Path, name: str, **extra: str
) -> tuple[subprocess.Popen, Path]:
    env = {k: v for k, v in env_for("").items() if k != "STS_REDIS_URL"}
    env.update(FAST_LIVENESS, STS_PREPARE_NUM_NODES="20", STS_RATE_LIMIT_PER_MIN="0", **extra)
    log = tmp_path / f"{name}.log"
    with open(log, "w") as fh:
        proc = subprocess.Popen(
            [sys.executable, "-m", "worker.cli", "serve", "--port", str(port), "--workers", "1",
             "--data-dir", str(data_dir)],
            cwd=REPO, env=env, stdout=fh, stderr=subprocess.STDOUT,
        )  # fmt: skip
    return proc, log


def _wait_live(client: httpx.Client, serve: subprocess.Popen, log: Path) -> None:
    deadline = time.monotonic() + 240
    while True:
        try:
            if client.get("/api/v1/health").json()["workers"]["live"] >= 1:
                return
        except (httpx.HTTPError, ValueError, KeyError):
            pass
        assert serve.poll() is None and time.monotonic() < deadline, log.read_text()
        time.sleep(0.2)


def test_a_supervisor_killed_with_9_takes_its_children_and_a_restart_finds_all_free(tmp_path: Path) -> None:
    port, data = free_port(), tmp_path / "redis-data"
    first, log = _serve(tmp_path, port, data, "first")
    second = None
    try:
        with httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=5) as client:
            _wait_live(client, first, log)
            sid = client.post("/api/v1/solves", json={"num_nodes": 20, "duration_s": 1.55}).json()["id"]
            deadline = time.monotonic() + 120
            while client.get(f"/api/v1/solves/{sid}").json()["status"] != "finished":
                assert time.monotonic() < deadline, log.read_text()
                time.sleep(0.2)
            children = _children(first.pid)
            kinds = {
                k
                for k in ("redis-server", "uvicorn", "worker.cli worker")
                for c in children.values()
                if k in c
            }
            assert kinds == {"redis-server", "uvicorn", "worker.cli worker"}, children
            time.sleep(1.2)  # the append-only file is synced every second
            os.kill(first.pid, signal.SIGKILL)
            first.wait(timeout=10)
            deadline = time.monotonic() + 20
            while any(_alive(pid) for pid in children):
                left = {pid: cmd for pid, cmd in children.items() if _alive(pid)}
                assert time.monotonic() < deadline, f"orphans still running 20 s after the kill: {left}"
                time.sleep(0.1)
        # a restart on the same port and data directory comes up, with what the first one had finished
        second, log2 = _serve(tmp_path, port, data, "second")
        with httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=5) as client:
            _wait_live(client, second, log2)
            body = client.get(f"/api/v1/solves/{sid}").json()
            assert body["status"] == "finished", body
    finally:
        for proc in (first, second):
            if proc is not None and proc.poll() is None:
                proc.send_signal(signal.SIGINT)
                try:
                    proc.wait(timeout=60)
                except subprocess.TimeoutExpired:
                    proc.kill()


def test_sts_serve_refuses_a_maxmemory_too_small_for_the_backlog_cap(tmp_path: Path) -> None:
    assert min_maxmemory_bytes(2000) < memory_bytes("1gb")  # the defaults fit
    assert check_maxmemory("1gb", 2000) is None and check_maxmemory("0", 2000) is None
    assert check_maxmemory("3mb", 0) is None  # no cap: a warning, not a refusal
    why = check_maxmemory("3mb", 2000)
    assert why is not None and "STS_REDIS_MAXMEMORY = 3mb" in why and "STS_MAX_QUEUED_JOBS = 2000" in why
    proc, log = _serve(tmp_path, free_port(), tmp_path / "d", "small", STS_REDIS_MAXMEMORY="3mb")
    assert proc.wait(timeout=30) != 0
    text = log.read_text()
    assert "too small for STS_MAX_QUEUED_JOBS" in text and "MiB" in text, text
    assert not (tmp_path / "d" / "appendonlydir").exists()  # nothing was started


def test_a_restart_removes_the_temporary_redis_directories_of_killed_services(tmp_path: Path) -> None:
    from worker.serve import REDIS_PIDFILE, SERVE_PIDFILE, remove_orphaned_temp_dirs

    gone = subprocess.Popen(["true"])
    gone.wait()  # a pid that has ended
    killed, running, starting = (tmp_path / f"sts-redis-{n}" for n in ("killed", "running", "starting"))
    for d in (killed, running, starting):
        d.mkdir()
        (d / "appendonly.aof").write_text("x")
    (killed / SERVE_PIDFILE).write_text(str(gone.pid))  # its Redis stopped cleanly: no pid file of its own
    (running / SERVE_PIDFILE).write_text(str(os.getpid()))
    (running / REDIS_PIDFILE).write_text(str(gone.pid))
    assert remove_orphaned_temp_dirs(str(tmp_path)) == [str(killed)]
    assert not killed.exists() and running.exists() and starting.exists()
