"""`sts serve`: one command brings Redis, a worker and the API up, prints the URL, and Ctrl-C stops them all."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import httpx

from tests.support.processes import CACHE_DIR, REPO
from worker.serve import free_port


def _children(pid: int) -> set[int]:
    out = set()
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as fh:
                    if int(fh.read().rsplit(")", 1)[1].split()[1]) == pid:
                        out.add(int(entry))
            except (OSError, ValueError, IndexError):
                pass
    return out


def test_sts_serve_starts_everything_and_stops_cleanly_on_ctrl_c():
    port = free_port()
    env = {k: v for k, v in os.environ.items() if k != "STS_REDIS_URL"}
    env.update(STS_CACHE_DIR=CACHE_DIR, STS_PREPARE_NUM_NODES="20", PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "worker.cli", "serve", "--port", str(port), "--workers", "1"],
                            cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    children: set[int] = set()
    try:
        deadline = time.monotonic() + 120
        lines = []
        while True:
            line = proc.stdout.readline()  # type: ignore[union-attr]
            lines.append(line)
            if "STS Optimizer is up" in line:
                break
            assert line and time.monotonic() < deadline, "".join(lines)
        assert f"http://127.0.0.1:{port}/" in line
        children = _children(proc.pid)
        assert len(children) == 3, children  # redis-server, a worker, uvicorn
        with httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=10) as c:
            deadline = time.monotonic() + 120
            while c.get("/api/v1/health").json()["workers"]["live"] < 1:
                assert time.monotonic() < deadline
                time.sleep(0.2)
            assert c.get("/api/v1/presets").status_code == 200
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=30)
        assert proc.returncode == 0
        assert not any(os.path.exists(f"/proc/{pid}") and open(f"/proc/{pid}/stat").read().split()[2] != "Z"
                       for pid in children)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
        for pid in children:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
