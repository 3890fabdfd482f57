"""The defaults that the reliability guarantees rest on (no processes)."""

from __future__ import annotations

from rq.job import Job

from worker import store
from worker.runner import ALLOWED_FUNCTIONS, AllowlistJob, StsWorker, build_worker
from worker.settings import WorkerSettings


def test_by_default_a_killed_worker_s_job_is_found_well_within_two_minutes() -> None:
    s = WorkerSettings()
    # last heartbeat -> entry expires (interval + grace) -> next maintenance pass of an idle worker, which runs
    # when its blocking dequeue returns (worker_ttl - 15 s) and at most every maintenance interval
    worst_s = (
        s.job_monitoring_interval_s + s.heartbeat_grace_s + s.maintenance_interval_s + (s.worker_ttl_s - 15)
    )
    assert worst_s <= 60


def test_the_worker_uses_the_allowlist_and_the_short_grace() -> None:
    from redis import Redis

    s = WorkerSettings()
    w = build_worker(s, Redis())  # no connection is made
    assert isinstance(w, StsWorker) and w.job_class is AllowlistJob
    assert all(q.job_class is AllowlistJob for q in w.queues)
    assert w.heartbeat_grace_s == s.heartbeat_grace_s
    job = Job.create(store.TASK, kwargs={"scenario": {}}, connection=Redis(), timeout=900)
    assert w.get_heartbeat_ttl(job) == s.job_monitoring_interval_s + s.heartbeat_grace_s  # RQ's own: + 60
    assert ALLOWED_FUNCTIONS == {
        "worker.tasks.run_solve",
        "worker.sensitivity.run_sensitivity",
        "worker.capability.run_capability",
    }


def test_workers_yield_the_cpu_to_the_api(procs) -> None:
    """A worker runs at STS_NICENESS (10 by default): solves are batch work, cache hits and /health come first."""
    import os

    import redis as redis_lib
    from rq import Worker

    r = procs.redis()
    procs.worker(r.url, prepare_nodes=None)
    pids = [w.pid for w in Worker.all(connection=redis_lib.Redis.from_url(r.url))]
    assert pids and all(os.getpriority(os.PRIO_PROCESS, pid) == os.getpriority(os.PRIO_PROCESS, 0) + 10 for pid in pids)
