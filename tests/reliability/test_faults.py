"""Workers killed (SIGKILL) and stopped (SIGTERM) mid-solve: nothing is lost.

A SIGKILLed worker leaves its job in RQ's StartedJobRegistry with a heartbeat that is no longer renewed; once it is
older than the monitoring interval + heartbeat grace, the maintenance pass of another worker finds it abandoned
and re-enqueues it through its Retry. A SIGTERMed worker (RQ's warm shutdown) finishes the solve in hand, then exits.
"""

from __future__ import annotations

import os
import signal

import httpx
import pytest
from rq import Worker
from rq.job import Job
from rq.serializers import JSONSerializer

from tests.support.polling import horse_pids, poll_until_done, wait_status
from tests.support.processes import Procs
from worker import store

pytestmark = pytest.mark.slow

# ~8 s at 400 nodes on this machine: long enough to be killed or stopped mid-way.
SLOW_SCENARIO = {"num_nodes": 400, "duration_s": 1.8}


def test_a_killed_worker_s_job_is_run_again_by_another_worker_and_finishes(procs: Procs) -> None:
    r = procs.redis()
    conn = r.client()
    w1 = procs.worker(r.url, prepare_nodes=None)
    w2 = procs.worker(r.url, prepare_nodes=None)
    base = procs.api(r.url)
    with httpx.Client(base_url=base, timeout=15) as client:
        resp = client.post("/api/v1/solves", json=SLOW_SCENARIO)
        assert resp.status_code == 202, resp.text
        sid = resp.json()["id"]
        wait_status(client, sid, "started", 240, progress=True)
        job = Job.fetch(sid, connection=conn, serializer=JSONSerializer)
        owner = {w.name: w.pid for w in Worker.all(connection=conn)}[job.worker_name]
        assert owner in (w1.pid, w2.pid)
        horses = horse_pids(owner)
        assert horses, "no work horse found for the worker that started the job"
        for pid in (owner, *horses):  # the worker and its work horse, with no chance to clean up
            os.kill(pid, signal.SIGKILL)
        survivor = w2 if owner == w1.pid else w1
        # 120 s: a hang guard; how long the re-run took is not asserted
        body = poll_until_done(client, sid, timeout_s=120)
    assert body["status"] == "finished", body
    assert body["result"]["solver"]["status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level"), body[
        "result"
    ]["solver"]["status"]
    assert store.runs(conn, sid) == 2  # started twice: the killed attempt and the re-run
    again = Job.fetch(sid, connection=conn, serializer=JSONSerializer)
    assert again.worker_name != job.worker_name
    assert {w.name: w.pid for w in Worker.all(connection=conn)}.get(again.worker_name) == survivor.pid


def test_a_stopped_worker_finishes_the_solve_in_hand_then_exits(procs: Procs) -> None:
    r = procs.redis()
    conn = r.client()
    w = procs.worker(r.url, prepare_nodes=None)
    base = procs.api(r.url)
    scenario = {**SLOW_SCENARIO, "duration_s": 2.0}
    with httpx.Client(base_url=base, timeout=15) as client:
        sid = client.post("/api/v1/solves", json=scenario).json()["id"]
        wait_status(client, sid, "started", 240, progress=True)
        w.send_signal(signal.SIGTERM)  # RQ: warm shutdown
        rc = w.wait(timeout=120)
        body = client.get(f"/api/v1/solves/{sid}").json()
    assert rc == 0
    assert body["status"] == "finished", body
    assert store.runs(conn, sid) == 1
    assert Worker.count(connection=conn) == 0  # it left the registry on its way out
