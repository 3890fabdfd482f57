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
import os
import signal
import threading
import time
from collections.abc import Callable
from typing import Any

import redis.exceptions
from redis import Redis
from redis.backoff import ExponentialBackoff
from redis.retry import Retry
from rq import Queue, Worker
from rq.job import Job
from rq.serializers import JSONSerializer

from worker import store
from worker.settings import WorkerSettings

log = logging.getLogger("sts.worker")

ALLOWED_FUNCTIONS = frozenset({store.TASK, store.SENSITIVITY_TASK, store.CAPABILITY_TASK})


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


_REDIS_DOWN = (redis.exceptions.ConnectionError, redis.exceptions.TimeoutError)


def wait_for_redis(conn: Redis, stop: Callable[[], bool] = lambda: False, cap_s: float = 5.0) -> bool:
    """Block until Redis answers PING (backoff 0.2 s doubling to `cap_s`); False if `stop()` turned true first."""
    delay = 0.2
    while not stop():
        try:
            if conn.ping():
                return True
        except _REDIS_DOWN:
            pass
        time.sleep(delay)
        delay = min(delay * 2, cap_s)
    return False


class StsWorker(Worker):
    """RQ's forking Worker with a short grace on the started-job heartbeat, a solve that rides out a Redis outage,
    and a shutdown that gives a running job back instead of spending one of its retries (module docstring)."""

    heartbeat_grace_s = 15
    shutdown_grace_s = 330.0
    _give_back_id: str | None = None
    _grace_timer: threading.Timer | None = None

    # --- a Redis outage while a solve runs: keep monitoring the horse, heart-beat again when Redis is back ------
    def maintain_heartbeats(self, job: Job, execution: Any) -> None:
        try:
            super().maintain_heartbeats(job, execution)
        except _REDIS_DOWN as exc:
            self.log.warning(
                "job %s: Redis unreachable (%s); the solve goes on, heartbeat skipped", job.id, exc
            )

    def execute_job(self, job: Job, queue: Queue) -> None:
        try:
            super().execute_job(job, queue)
        except _REDIS_DOWN as exc:
            # The horse has ended but its outcome could not be recorded; the job stays in the started registry
            # and is run again once it is found abandoned (its Retry), so nothing accepted is lost.
            self.log.warning("job %s: Redis unreachable after the solve (%s); waiting for it", job.id, exc)
            wait_for_redis(self.connection, lambda: self._stop_requested)

    # --- SIGTERM: finish within the grace, or give the job back without spending a retry ------------------------
    def request_stop(self, signum: int, frame: Any) -> None:
        job_id = self.get_current_job_id() if self.horse_pid else None
        if job_id is not None:
            self.log.info(
                "shutdown requested: job %s may finish for up to %.0f s, then goes back to the queue",
                job_id,
                self.shutdown_grace_s,
            )
            self._grace_timer = threading.Timer(self.shutdown_grace_s, self._give_back, args=(job_id,))
            self._grace_timer.daemon = True
            self._grace_timer.start()
        super().request_stop(signum, frame)

    def request_force_stop(self, signum: int, frame: Any) -> None:
        """A second SIGTERM/SIGINT: give the running job back now (RQ's cold shutdown would spend a retry)."""
        job_id = self.get_current_job_id() if self.horse_pid else None
        if job_id is None:
            raise SystemExit()
        self._give_back(job_id)

    def _give_back(self, job_id: str) -> None:
        if not self.horse_pid or self._give_back_id is not None:
            return
        self._give_back_id = job_id
        self.log.warning(
            "shutdown: stopping job %s and putting it back on the queue (no retry spent)", job_id
        )
        self.kill_horse()

    def handle_job_failure(self, job: Job, queue: Queue, *args: Any, **kwargs: Any) -> None:
        if job.id == self._give_back_id:
            # job.retry() spends one retry and re-enqueues: give it one first, so its budget is what it was
            job.retries_left = (job.retries_left or 0) + 1
            self._give_back_id = None
        super().handle_job_failure(job, queue, *args, **kwargs)

    def teardown(self) -> None:
        if self._grace_timer is not None:
            self._grace_timer.cancel()
        try:
            super().teardown()
        except _REDIS_DOWN as exc:
            self.log.warning("could not deregister from Redis (%s); the registration expires by itself", exc)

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
    worker.shutdown_grace_s = settings.shutdown_grace_s
    return worker


def connect(settings: WorkerSettings) -> Redis:
    """The worker's Redis client: each command retried through a short outage (backoff capped at 1 s, about
    STS_REDIS_OUTAGE_S in all) before the error reaches RQ."""
    retries = max(1, int(settings.redis_outage_s))
    return Redis.from_url(
        store.with_password(settings.redis_url, settings.redis_password),
        health_check_interval=15,
        socket_connect_timeout=2,
        retry=Retry(ExponentialBackoff(cap=1.0, base=0.1), retries),
        retry_on_error=[redis.exceptions.ConnectionError, redis.exceptions.TimeoutError],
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
    if settings.niceness:
        os.nice(
            settings.niceness
        )  # batch work yields to the API on a shared machine; forked work horses inherit it
    if prepare:
        spent = prepare_solver(settings)
        log.info("prepared num_nodes=%d in %.1f s", settings.prepare_num_nodes, spent)
    conn = connect(settings)
    stopping = [False]
    while True:
        worker = build_worker(settings, conn, name)
        log.info("listening on %s queue %s", store.redacted(settings.redis_url), settings.queue_name)
        try:
            worker.work(burst=burst, logging_level="INFO", with_scheduler=False)
        except _REDIS_DOWN as exc:  # while registering: Redis is away at start
            log.warning("Redis unreachable (%s)", exc)
        stopping[0] = worker._stop_requested or burst
        if stopping[0]:
            return 0
        # RQ's loop quits on an error it does not handle (a Redis outage longer than the retries): reconnect
        # and work on, instead of leaving the queue undrained until someone restarts us.
        try:
            conn.ping()
            return 0  # Redis is fine: the loop ended for another reason (an idle limit, a signal)
        except _REDIS_DOWN:
            pass
        log.warning("Redis unreachable: waiting for it, then rejoining the queue")
        _stop_on_signal(stopping)
        if not wait_for_redis(conn, lambda: stopping[0]):
            return 0
        log.info("Redis is back: rejoining the queue")
        name = None  # a fresh registration (the old one may still be expiring)


def _stop_on_signal(flag: list[bool]) -> None:
    def handler(signum: int, frame: object) -> None:
        flag[0] = True

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
