"""Dying parts: `sts serve` replaces a killed worker while the API keeps answering, and its killed Redis without
losing a queued job; a worker rides out a Redis
outage in the middle of a solve and needs no restart by hand; SIGTERM lets a running solve finish within the
grace, or gives the job back to the queue without spending one of its retries. Real processes throughout."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest
from rq.job import Job
from rq.serializers import JSONSerializer

from tests.support.polling import poll_until_done, wait_status
from tests.support.processes import FAST_LIVENESS, REPO, Procs, env_for
from worker import store
from worker.serve import free_port

pytestmark = pytest.mark.slow
# ~8 s at 400 nodes: long enough to act in the middle of it (the NLP is compiled once per machine, ~20 s)
# A solve that runs for seconds, so that a signal lands in its middle: one that no atlas point carries over to
# (cold_after_atlas, 6.5 s idle). A 2.55 s rise at 400 nodes was used until it came to lie on the atlas' duration
# line and finished within the one-second grace.
LONG = {"num_nodes": 100, "duration_s": 2.26, "seat_height_pct": 80.1, "knee_effort_weight": 2.17,
        "trunk_flexion_deg": 11.5, "shank_angle_deg": -7.1, "body_mass_kg": 73.2, "body_height_m": 1.949}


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


def _workers(serve_pid: int) -> list[int]:
    return [pid for pid, cmd in _children(serve_pid).items() if "worker.cli worker" in cmd]


def _serve(tmp_path: Path) -> tuple[subprocess.Popen, int, Path]:
    """`sts serve --workers 1` with its private Redis, fast liveness and a short restart backoff."""
    port = free_port()
    env = {k: v for k, v in env_for("").items() if k != "STS_REDIS_URL"}
    env.update(
        FAST_LIVENESS, STS_PREPARE_NUM_NODES="20", STS_RESTART_BACKOFF_S="0.5", STS_RATE_LIMIT_PER_MIN="0"
    )
    log = tmp_path / "serve.log"
    with open(log, "w") as fh:
        serve = subprocess.Popen(
            [sys.executable, "-m", "worker.cli", "serve", "--port", str(port), "--workers", "1"],
            cwd=REPO, env=env, stdout=fh, stderr=subprocess.STDOUT,
        )  # fmt: skip
    return serve, port, log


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


def _stop(serve: subprocess.Popen) -> None:
    serve.send_signal(signal.SIGINT)
    try:
        serve.wait(timeout=60)
    except subprocess.TimeoutExpired:
        serve.kill()
        serve.wait(timeout=10)


def test_a_killed_worker_is_replaced_while_the_api_keeps_answering(tmp_path: Path) -> None:
    serve, port, log = _serve(tmp_path)
    try:
        with httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=5) as client:
            _wait_live(client, serve, log)
            first = client.post("/api/v1/solves", json={"num_nodes": 20, "duration_s": 1.55}).json()["id"]
            assert poll_until_done(client, first, 120)["status"] == "finished"
            (victim,) = _workers(serve.pid)
            os.kill(victim, signal.SIGKILL)
            # the API answers throughout while the worker is replaced (each probe within the client's 5 s: a hang
            # guard, not a latency target)
            deadline = time.monotonic() + 120
            while True:
                assert client.get("/api/v1/health").status_code == 200
                now = _workers(serve.pid)
                if now and victim not in now:
                    break
                assert serve.poll() is None, log.read_text()
                assert time.monotonic() < deadline, f"no new worker:\n{log.read_text()}"
                time.sleep(0.1)
            # the new worker takes work (it registers once prepared)
            sid = client.post("/api/v1/solves", json={"num_nodes": 20, "duration_s": 1.65}).json()["id"]
            assert poll_until_done(client, sid, 240)["status"] == "finished"
        text = log.read_text()
        assert f"workers (pid {victim}) killed by signal 9" in text and "restarting in" in text, text
        assert "workers: restarted as pid" in text, text
    finally:
        _stop(serve)


def test_sts_serve_restarts_its_redis_and_loses_no_queued_job(tmp_path: Path) -> None:
    serve, port, log = _serve(tmp_path)
    try:
        with httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=5) as client:
            _wait_live(client, serve, log)
            sids = [
                client.post("/api/v1/solves", json={"num_nodes": 100, "duration_s": 1.0 + i / 10}).json()[
                    "id"
                ]
                for i in range(5)
            ]
            time.sleep(1.5)  # the append-only file is synced every second
            (redis_pid,) = [pid for pid, cmd in _children(serve.pid).items() if "redis-server" in cmd]
            os.kill(redis_pid, signal.SIGKILL)
            for sid in sids:
                assert poll_until_done(client, sid, 240)["status"] == "finished", sid
        text = log.read_text()
        assert f"redis (pid {redis_pid}) killed by signal 9" in text and "redis: restarted as pid" in text, (
            text
        )
    finally:
        _stop(serve)


def test_a_redis_outage_during_a_solve_needs_no_restart_by_hand(procs: Procs) -> None:
    r = procs.redis(persistent=True)
    worker = procs.worker(r.url, prepare_nodes=None)
    with httpx.Client(base_url=procs.api(r.url), timeout=10) as client:
        sid = client.post("/api/v1/solves", json=LONG).json()["id"]
        wait_status(client, sid, "started", 240, progress=True)
        r.stop()
        time.sleep(4)
        r.start()  # same port, same AOF
        body = poll_until_done(client, sid, 240)
        assert body["status"] == "finished", body
        assert worker.poll() is None, "the worker quit over the outage"
        after = client.post("/api/v1/solves", json={"num_nodes": 20, "duration_s": 1.45}).json()["id"]
        assert poll_until_done(client, after, 120)["status"] == "finished"
    assert worker.poll() is None


def test_sigterm_gives_the_job_back_without_a_retry_or_lets_it_finish(procs: Procs) -> None:
    r = procs.redis()
    conn = r.client()
    quick = procs.worker(r.url, prepare_nodes=None, STS_SHUTDOWN_GRACE_S="1")
    with httpx.Client(base_url=procs.api(r.url), timeout=10) as client:
        sid = client.post("/api/v1/solves", json=LONG).json()["id"]
        wait_status(client, sid, "started", 240, progress=True)
        retries = Job.fetch(sid, connection=conn, serializer=JSONSerializer).retries_left
        quick.send_signal(signal.SIGTERM)
        quick.wait(timeout=30)  # a hang guard: the outcome is the job's state below
        job = Job.fetch(sid, connection=conn, serializer=JSONSerializer)
        assert job.get_status() == "queued" and job.retries_left == retries, (
            job.get_status(),
            job.retries_left,
        )
        # a worker with a long grace: SIGTERM in the middle of the solve lets it finish, then the worker exits
        patient = procs.worker(r.url, prepare_nodes=None)
        wait_status(client, sid, "started", 120, progress=True)
        patient.send_signal(signal.SIGTERM)
        patient.wait(timeout=120)
        body = client.get(f"/api/v1/solves/{sid}").json()
        assert body["status"] == "finished", body
        assert store.runs(conn, sid) == 2  # given back once, run to the end once; never failed
