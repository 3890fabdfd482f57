"""The worker registry stays true after faults (issue 25): a worker killed with -9 takes its work horse with it and
leaves no record that counts as live (its horse used to write counters into it, recreating it with no TTL); a
worker paused (SIGSTOP) until its registration lapsed registers again when it resumes. /health counts a worker live
by its heartbeat. Real redis-server, worker processes and API."""

from __future__ import annotations

import os
import signal
import time

import httpx
import pytest
from rq import Queue, Worker, worker_registration
from rq.job import Job
from rq.serializers import JSONSerializer

from tests.support.polling import horse_pids, poll_until_done, wait_status
from tests.support.processes import Procs
from worker import store

pytestmark = pytest.mark.slow
# a solve that runs for seconds at 100 nodes (tests/reliability/test_supervise.py's)
LONG = {"num_nodes": 100, "duration_s": 2.26, "seat_height_pct": 80.1, "knee_effort_weight": 2.17,
        "trunk_flexion_deg": 11.5, "shank_angle_deg": -7.1, "body_mass_kg": 73.2, "body_height_m": 1.949}  # fmt: skip


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return False


def _workers(client: httpx.Client) -> dict:
    return client.get("/api/v1/health").json()["workers"]


def test_a_killed_worker_takes_its_horse_and_leaves_no_live_record(procs: Procs) -> None:
    r = procs.redis()
    conn = r.client()
    w1 = procs.worker(r.url, prepare_nodes=None)
    w2 = procs.worker(r.url, prepare_nodes=None)
    with httpx.Client(base_url=procs.api(r.url), timeout=10) as client:
        assert _workers(client)["live"] == 2
        sid = client.post("/api/v1/solves", json=LONG).json()["id"]
        wait_status(client, sid, "started", 240, progress=True)
        job = Job.fetch(sid, connection=conn, serializer=JSONSerializer)
        owner = {w.name: w.pid for w in Worker.all(connection=conn)}[job.worker_name]
        (horse,) = horse_pids(owner)
        os.kill(owner, signal.SIGKILL)  # the worker only: its horse must not solve on for nobody
        deadline = time.monotonic() + 5
        while _alive(horse):
            assert time.monotonic() < deadline, "the work horse outlived its killed worker"
            time.sleep(0.05)
        # re-run by the other worker, to its end (what the solver answers is not this test's matter)
        assert poll_until_done(client, sid, 180)["status"] in ("finished", "failed")
        assert store.runs(conn, sid) == 2
        # live is counted by heartbeat: the dead one drops out once its last beat is older than STS_WORKER_TTL_S
        deadline = time.monotonic() + 30
        while (seen := _workers(client))["live"] != 1:
            assert time.monotonic() < deadline, seen
            time.sleep(0.5)
        # no worker record without a TTL (the dead one's expires; the horse wrote nothing into it)
        for key in conn.scan_iter("rq:worker:*"):
            if not key.startswith(b"rq:worker:") or b":executions" in key:
                continue
            assert conn.ttl(key) != -1, (key, conn.hgetall(key))
    assert (w1.poll() is None) != (w2.poll() is None)


def test_a_paused_worker_whose_registration_lapsed_registers_again_on_resuming(procs: Procs) -> None:
    r = procs.redis()
    conn = r.client()
    w = procs.worker(r.url, prepare_nodes=None)
    with httpx.Client(base_url=procs.api(r.url), timeout=10) as client:
        (before,) = Worker.all(connection=conn)
        os.kill(w.pid, signal.SIGSTOP)
        try:
            # what a long pause does: its hash expires and a maintenance pass drops it from the registry
            conn.pexpire(before.key, 1)
            time.sleep(0.2)
            worker_registration.clean_worker_registry(Queue("sts-solves", connection=conn))
            assert Worker.count(connection=conn) == 0
            assert _workers(client)["live"] == 0
        finally:
            os.kill(w.pid, signal.SIGCONT)
        deadline = time.monotonic() + 20
        while _workers(client)["live"] != 1:
            assert time.monotonic() < deadline, (
                f"the resumed worker did not register again: {_workers(client)}"
            )
            time.sleep(0.2)
        assert [x.pid for x in Worker.all(connection=conn)] == [w.pid]
        sid = client.post("/api/v1/solves", json={"num_nodes": 20, "duration_s": 1.45}).json()["id"]
        assert poll_until_done(client, sid, 180)["status"] in ("finished", "failed")
        job = Job.fetch(sid, connection=conn, serializer=JSONSerializer)
        assert job.worker_name == before.name  # the same worker, listed again, took it
        assert conn.ttl(before.key) > 0
