"""Bounded waits on the API's resources (every loop ends with an assertion naming what it waited for)."""

from __future__ import annotations

import time
from pathlib import Path

import httpx


def _poll(
    client: httpx.Client,
    path: str,
    done: tuple[str, ...],
    timeout_s: float,
    retry: tuple[int, ...] = (),
    interval_s: float = 0.1,
) -> dict:
    deadline = time.monotonic() + timeout_s
    while True:
        r = client.get(path)
        if r.status_code not in retry:
            assert r.status_code == 200, r.text
            body = r.json()
            if body["status"] in done:
                return body
        assert time.monotonic() < deadline, f"{path} not done after {timeout_s} s: {r.text[:300]}"
        time.sleep(interval_s)


def wait_finished(client: httpx.Client, sid: str, timeout_s: float = 120.0) -> dict:
    """GET /solves/{id} until finished or failed (bounded)."""
    return _poll(client, f"/api/v1/solves/{sid}", ("finished", "failed"), timeout_s)


def poll_until_done(client: httpx.Client, sid: str, timeout_s: float) -> dict:
    """GET /solves/{id} until finished or failed (bounded); a 503 while Redis is away is retried."""
    return _poll(client, f"/api/v1/solves/{sid}", ("finished", "failed"), timeout_s, retry=(503,))


def wait_study(client: httpx.Client, study_id: str, timeout_s: float = 150.0) -> dict:
    """GET /studies/{id} until finished or failed (bounded)."""
    return _poll(client, f"/api/v1/studies/{study_id}", ("finished", "failed"), timeout_s, interval_s=0.2)


def wait_capability(client: httpx.Client, cid: str, timeout_s: float = 120.0) -> list[dict]:
    """GET /capabilities/{id} until finished or failed; returns every body seen (the progress over time)."""
    deadline = time.monotonic() + timeout_s
    seen = []
    while True:
        r = client.get(f"/api/v1/capabilities/{cid}")
        assert r.status_code in (200, 202), r.text
        body = r.json()
        seen.append(body)
        if body["status"] in ("finished", "failed"):
            return seen
        assert time.monotonic() < deadline, f"question {cid} still {body['status']}: {body['progress']}"
        time.sleep(0.2)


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
