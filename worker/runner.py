"""The worker process: prepare the solver for the default node count, then take jobs from the RQ queue.

RQ's forking Worker is used on purpose: the parent keeps heart-beating while the work horse is inside IPOPT, so a
killed or stuck solve is detected (short worker TTL, frequent maintenance); the horse inherits what the parent
prepared at start, so the first request does not pay for building or compiling the NLP.
"""

from __future__ import annotations

import logging
import time

from redis import Redis
from rq import Queue, Worker
from rq.serializers import JSONSerializer

from worker.settings import WorkerSettings

log = logging.getLogger("sts.worker")


def prepare_solver(settings: WorkerSettings) -> float:
    """Build (and compile, the first time on this machine) the default node count, then solve the default
    scenario once, unstored: that loads every grid the solve path uses (the coarse one too) and warms the
    libraries, so the work horses forked from this process start warm. Returns seconds spent."""
    from solver.api import prepare, solve
    from solver.exceptions import SolveFailed
    from solver.scenario import Scenario

    t0 = time.perf_counter()
    prepare(settings.prepare_num_nodes)
    if settings.warmup_solve:
        try:
            solve(
                Scenario.model_validate({"num_nodes": settings.prepare_num_nodes}),
                time_limit_s=settings.solver_time_limit_s,
            )
        except SolveFailed as exc:  # a warm-up only; the worker serves anyway
            log.warning("warm-up solve failed: %s", exc)
    return time.perf_counter() - t0


def build_worker(settings: WorkerSettings, conn: Redis, name: str | None = None) -> Worker:
    queue = Queue(settings.queue_name, connection=conn, serializer=JSONSerializer)
    return Worker(
        [queue],
        name=name,
        connection=conn,
        serializer=JSONSerializer,
        worker_ttl=settings.worker_ttl_s,
        job_monitoring_interval=settings.job_monitoring_interval_s,
        maintenance_interval=settings.maintenance_interval_s,
    )


def run_worker(
    settings: WorkerSettings | None = None,
    *,
    prepare: bool = True,
    burst: bool = False,
    name: str | None = None,
) -> int:
    settings = settings or WorkerSettings()
    logging.basicConfig(level=logging.INFO, format="%(asctime)s worker %(process)d %(message)s")
    if prepare:
        spent = prepare_solver(settings)
        log.info("prepared num_nodes=%d in %.1f s", settings.prepare_num_nodes, spent)
    conn = Redis.from_url(settings.redis_url, health_check_interval=15)
    worker = build_worker(settings, conn, name)
    log.info("listening on %s queue %s", settings.redis_url, settings.queue_name)
    worker.work(burst=burst, logging_level="INFO", with_scheduler=False)
    return 0
