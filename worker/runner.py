"""The worker process: prepare the solver for the default node count, then take jobs from the RQ queue.

RQ's forking Worker is used on purpose: the parent keeps heart-beating while the work horse is inside IPOPT, so a
killed or stuck solve is detected (short worker TTL, frequent maintenance); the horse inherits what the parent
prepared at start, so the first request does not pay for building or compiling the NLP.

Two guards on top of RQ's Worker:
- an allowlist: a job names its function by import path (JSON in Redis), so anyone who can write to Redis could
  name any function (`os.system`); `AllowlistJob` refuses every function but the task (worker.store.TASK), and
  every callback, before anything is imported. A refused job fails (never retried) and nothing runs.
- a short heartbeat grace: RQ keeps a started job's registry entry alive for the monitoring interval + 60 s; a
  job of a SIGKILLed worker is only found abandoned once that entry expires, so `StsWorker` shortens the grace
  to `heartbeat_grace_s` (the job is then re-run through its Retry by the next maintenance pass of any worker).
"""

from __future__ import annotations

import logging
import time
from typing import Any

from redis import Redis
from rq import Queue, Worker
from rq.job import Job
from rq.serializers import JSONSerializer

from worker import store
from worker.settings import WorkerSettings

log = logging.getLogger("sts.worker")

ALLOWED_FUNCTIONS = frozenset({store.TASK, store.SENSITIVITY_TASK})


class JobRefused(Exception):
    """A job that names a function outside the allowlist; it fails without running anything."""


class AllowlistJob(Job):
    """An RQ Job that resolves only allowlisted functions and never imports a callback named in Redis."""

    @property
    def func(self) -> Any:
        if self.func_name not in ALLOWED_FUNCTIONS or self.instance is not None:
            self.retries_left = 0  # refused for good: do not retry
            log.error("refused job %s: function %r is not on the allowlist", self.id, self.func_name)
            raise JobRefused(f"function {self.func_name!r} is not on the worker's allowlist")
        return super().func

    def _refuse_callback(self, kind: str, name: str | None) -> None:
        if name:
            log.error("job %s: ignored its %s callback %r (callbacks are not allowed)", self.id, kind, name)

    @property
    def success_callback(self) -> Any:
        self._refuse_callback("success", self._success_callback_name)
        return None

    @property
    def failure_callback(self) -> Any:
        self._refuse_callback("failure", self._failure_callback_name)
        return None

    @property
    def stopped_callback(self) -> Any:
        self._refuse_callback("stopped", self._stopped_callback_name)
        return None


class StsWorker(Worker):
    """RQ's forking Worker with a short grace on the started-job heartbeat (see the module docstring)."""

    heartbeat_grace_s = 15

    def subscribe(self) -> None:
        """RQ's subscribe with the pubsub thread waking every second instead of every 60 s: on a warm shutdown RQ
        unsubscribes and then joins that thread (redis-py 8 joins without a timeout), so an idle worker took up to
        a minute to exit on SIGTERM/SIGINT; now it exits within about a second."""
        self.log.info("Worker %s: subscribing to channel %s", self.name, self.pubsub_channel_name)
        self.pubsub = self.connection.pubsub()
        self.pubsub.subscribe(**{self.pubsub_channel_name: self.handle_payload})
        self.pubsub_thread = self.pubsub.run_in_thread(  # type: ignore[assignment]  # RQ types it None
            sleep_time=1, daemon=True, exception_handler=self._pubsub_exception_handler
        )

    def get_heartbeat_ttl(self, job: Job, working_time: float = 0.0) -> int:
        interval = self.job_monitoring_interval
        if job.timeout and job.timeout > 0:
            return int(min(job.timeout - working_time, interval)) + self.heartbeat_grace_s
        return int(interval) + self.heartbeat_grace_s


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
    queue = Queue(settings.queue_name, connection=conn, serializer=JSONSerializer, job_class=AllowlistJob)
    worker = StsWorker(
        [queue],
        name=name,
        connection=conn,
        serializer=JSONSerializer,
        job_class=AllowlistJob,
        worker_ttl=settings.worker_ttl_s,
        job_monitoring_interval=settings.job_monitoring_interval_s,
        maintenance_interval=settings.maintenance_interval_s,
    )
    worker.heartbeat_grace_s = settings.heartbeat_grace_s
    return worker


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
    conn = Redis.from_url(
        store.with_password(settings.redis_url, settings.redis_password), health_check_interval=15
    )
    worker = build_worker(settings, conn, name)
    log.info("listening on %s queue %s", store.redacted(settings.redis_url), settings.queue_name)
    worker.work(burst=burst, logging_level="INFO", with_scheduler=False)
    return 0
