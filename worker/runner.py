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

And three for a registry that stays true (issue 25): every heartbeat re-registers a worker whose registration
lapsed (a pause under SIGSTOP, an outage, a full Redis); a work horse dies with its worker (PR_SET_PDEATHSIG:
SIGKILL; the job is run again as for any killed worker) and never writes counters into the record of a worker
that is gone (which recreated it without a TTL); a full Redis (OutOfMemoryError on a write) is waited out like
an outage, with backoff, instead of ending the worker: it keeps trying its heartbeat, takes no job while Redis
refuses writes, and works on when memory frees.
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
from rq import Queue, Worker, worker_registration
from rq.job import Job
from rq.serializers import JSONSerializer

from worker import store
from worker.lifeline import die_with_parent, watch_parent
from worker.settings import WorkerSettings

log = logging.getLogger("sts.worker")

ALLOWED_FUNCTIONS = frozenset({store.TASK, store.SENSITIVITY_TASK, store.CAPABILITY_TASK})
# Jobs that may hold a worker for many minutes (a capability question's probes, a sensitivity's re-solves): at
# most one fewer of them run at once than there are workers (issue 25: two questions held both workers for six
# minutes while another client's single solve waited). A slot is a lease in store.LONG_RUNNING_KEY, renewed with
# the job's heartbeat: a killed worker's slot lapses.
LONG_TASKS = frozenset({store.SENSITIVITY_TASK, store.CAPABILITY_TASK})
LONG_LEASE_S = 90
# KEYS: the running set, the owners hash. ARGV: slots, lease (s), job id, client, slots per client. 1: taken.
_TAKE_SLOT_LUA = """
local t = redis.call('TIME')
local now = tonumber(t[1]) + tonumber(t[2]) / 1e6
for _, gone in ipairs(redis.call('ZRANGEBYSCORE', KEYS[1], '-inf', now)) do
  redis.call('ZREM', KEYS[1], gone)
  redis.call('HDEL', KEYS[2], gone)
end
if redis.call('ZSCORE', KEYS[1], ARGV[3]) then return 1 end
if redis.call('ZCARD', KEYS[1]) >= tonumber(ARGV[1]) then return 0 end
local mine = 0
for _, id in ipairs(redis.call('ZRANGE', KEYS[1], 0, -1)) do
  if redis.call('HGET', KEYS[2], id) == ARGV[4] then mine = mine + 1 end
end
if mine >= tonumber(ARGV[5]) then return 0 end
redis.call('ZADD', KEYS[1], now + tonumber(ARGV[2]), ARGV[3])
redis.call('HSET', KEYS[2], ARGV[3], ARGV[4])
return 1
"""


def slots_per_client(slots: int) -> int:
    """A client's share of the long-job slots: half of them, rounded up (so two clients asking at once each get
    theirs; one client alone still uses more than one slot when there are three or more)."""
    return max(1, -(-slots // 2))


def take_long_slot(conn: Redis, job_id: str, client: str, slots: int) -> bool:
    """Take a long-job slot for `job_id` of `client` (a lease of LONG_LEASE_S): False when every slot is taken,
    or `client` holds its share already."""
    script = conn.register_script(_TAKE_SLOT_LUA)
    keys = [store.LONG_RUNNING_KEY, store.LONG_OWNERS_KEY]
    return bool(script(keys=keys, args=[slots, LONG_LEASE_S, job_id, client, slots_per_client(slots)]))


def give_back_long_slot(conn: Redis, job_id: str) -> None:
    pipe = conn.pipeline(transaction=True)
    pipe.zrem(store.LONG_RUNNING_KEY, job_id)
    pipe.hdel(store.LONG_OWNERS_KEY, job_id)
    pipe.execute()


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
# Redis at its maxmemory with nothing left to evict: every write that could grow it is refused ("OOM command not
# allowed"); reads, DEL and EXPIRE still answer. Waited out like an outage (memory frees as results are evicted,
# jobs end or the operator raises maxmemory).
_REDIS_FULL = (redis.exceptions.OutOfMemoryError,)


def writable(conn: Redis, name: str = "probe") -> bool:
    """True when Redis takes a write now (a small key with a TTL, so it never adds to what cannot be evicted)."""
    try:
        conn.set(f"{store.PREFIX}:writable:{name}", "1", ex=30)
        return True
    except _REDIS_FULL:
        return False


def wait_for_writes(
    conn: Redis, stop: Callable[[], bool] = lambda: False, cap_s: float = 5.0, name: str = "probe"
) -> bool:
    """Block until Redis takes writes again (backoff 0.5 s doubling to `cap_s`; an outage meanwhile is waited out
    too); False if `stop()` turned true first."""
    delay = 0.5
    told = False
    while not stop():
        try:
            if writable(conn, name):
                if told:
                    log.info("Redis takes writes again")
                return True
        except _REDIS_DOWN:
            pass
        if not told:
            log.warning("Redis is full (it refuses writes): waiting for memory, taking no job meanwhile")
            told = True
        time.sleep(delay)
        delay = min(delay * 2, cap_s)
    return False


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


def _is_long(job: Job) -> bool:
    try:
        return job.func_name in LONG_TASKS
    except Exception:  # a job whose data cannot be read: RQ fails it as it would
        return False


class StsWorker(Worker):
    """RQ's forking Worker with a short grace on the started-job heartbeat, a solve that rides out a Redis outage,
    and a shutdown that gives a running job back instead of spending one of its retries (module docstring)."""

    heartbeat_grace_s = 15
    shutdown_grace_s = 330.0
    _give_back_id: str | None = None
    _grace_timer: threading.Timer | None = None
    _worker_pid: int | None = None  # in a work horse: the worker that forked it
    _long_job_id: str | None = None  # the long job this worker runs, holding a slot
    _told_waiting: set[str] = set()
    saw_full = False  # Redis refused a write during this worker's run (run_worker then waits and rejoins)
    # SIGTERM/SIGINT seen (RQ sets _stop_requested only while busy; idle, it raises StopRequested instead)
    stop_asked = False
    _full_logged_at = float("-inf")

    def _full(self, what: str, exc: Exception) -> None:
        self.saw_full = True
        if time.monotonic() - self._full_logged_at > 60:  # at most one line a minute
            self._full_logged_at = time.monotonic()
            self.log.warning("Redis is full (%s): %s skipped; retrying", exc, what)

    # --- registration: every heartbeat puts a lapsed registration back --------------------------------------------
    def heartbeat(self, timeout: int | None = None, pipeline: Any = None) -> None:
        """RQ's heartbeat, also re-adding this worker to the registries (idempotent); when the worker's hash had
        expired meanwhile (a SIGSTOP longer than its TTL, an outage, a full Redis) it is written whole again, so a
        worker that takes jobs is always listed. A full Redis skips the beat (logged) instead of ending the worker."""
        if self._orphaned():  # a work horse whose worker is gone: nothing of it may be written
            return
        if pipeline is not None:  # maintain_heartbeats: its own pipeline rewrites a hash that had expired
            super().heartbeat(timeout, pipeline=pipeline)
            worker_registration.register(self, pipeline)
            return
        timeout = timeout or self.worker_ttl + 60
        try:
            with self.connection.pipeline() as p:
                super().heartbeat(timeout, pipeline=p)
                worker_registration.register(self, p)
                created = p.execute()[0]  # HSET's count of new fields: 1 when the hash was gone
            if created and not self._is_horse:
                self.log.warning("worker %s: its registration had lapsed; registered again", self.name)
                with self.connection.pipeline() as p:
                    p.hset(self.key, mapping=self.serialize())
                    p.expire(self.key, timeout)
                    p.execute()
        except _REDIS_FULL as exc:
            self._full("heartbeat", exc)

    # --- a Redis outage while a solve runs: keep monitoring the horse, heart-beat again when Redis is back ------
    def maintain_heartbeats(self, job: Job, execution: Any) -> None:
        try:
            super().maintain_heartbeats(job, execution)
            if self._long_job_id is not None:  # the long job's slot: its lease renewed with the heartbeat
                self.connection.zadd(
                    store.LONG_RUNNING_KEY, {self._long_job_id: time.time() + LONG_LEASE_S}, xx=True
                )
        except _REDIS_DOWN as exc:
            self.log.warning(
                "job %s: Redis unreachable (%s); the solve goes on, heartbeat skipped", job.id, exc
            )
        except _REDIS_FULL as exc:
            self._full(f"job {job.id}'s heartbeat (the solve goes on)", exc)

    def check_for_suspension(self, burst: bool) -> None:
        try:  # RQ's look at `rq suspend` carries a heartbeat: a full Redis refuses it
            super().check_for_suspension(burst)
        except _REDIS_FULL as exc:
            self._full("the heartbeat with the suspension check", exc)

    def dequeue_job_and_maintain_ttl(self, timeout: int | None, max_idle_time: int | None = None) -> Any:
        """RQ's dequeue, but no job is taken while Redis refuses writes (its start could not be recorded): the
        worker waits for memory (heart-beating when it can) and then listens again. None only on a stop."""
        while True:
            if not wait_for_writes(
                self.connection, lambda: self._stop_requested or self.stop_asked, name=self.name
            ):
                return None
            try:
                result = super().dequeue_job_and_maintain_ttl(timeout, max_idle_time)
            except _REDIS_FULL as exc:
                self._full("taking a job", exc)
                continue
            if result is None or not _is_long(result[0]) or self._take_long_slot(result[0]):
                return result
            self._put_back(*result)  # every long slot is taken: the job waits behind the others

    # --- long jobs (a capability question, a sensitivity) leave a worker to the plain solves -------------------
    def _long_slots(self) -> int:
        """How many long jobs may run at once: one worker in the service stays for the plain solves (at least
        one slot, so a lone worker still answers questions)."""
        live = len(worker_registration.get_keys(queue=self.queues[0]))
        return max(1, live - 1)

    def _take_long_slot(self, job: Job) -> bool:
        client = str((job.meta or {}).get(store.JOB_CLIENT_META) or "")
        taken = take_long_slot(self.connection, job.id, client, self._long_slots())
        if taken:
            self._long_job_id = job.id
        return taken

    def _put_back(self, job: Job, queue: Queue) -> None:
        if job.id not in self._told_waiting:  # once per job (an idle worker puts it back every second)
            self._told_waiting = {*list(self._told_waiting)[-50:], job.id}
            self.log.info(
                "job %s waits: every long-job slot is taken (one worker stays for the solves), or its client "
                "holds its share",
                job.id,
            )
        with self.connection.pipeline() as pipe:
            pipe.lrem(queue.intermediate_queue_key, 1, job.id)
            pipe.rpush(queue.key, job.id)
            pipe.execute()
        deadline = time.monotonic() + 1.0  # not at once: with only long jobs queued this loop would spin
        while time.monotonic() < deadline and not (self._stop_requested or self.stop_asked):
            time.sleep(0.1)

    def execute_job(self, job: Job, queue: Queue) -> None:
        try:
            self._execute_job(job, queue)
        finally:
            if self._long_job_id is not None:
                try:
                    give_back_long_slot(self.connection, self._long_job_id)
                except redis.exceptions.RedisError:
                    pass  # the lease lapses by itself (LONG_LEASE_S)
                self._long_job_id = None

    def _execute_job(self, job: Job, queue: Queue) -> None:
        try:
            super().execute_job(job, queue)
        except _REDIS_DOWN as exc:
            # The horse has ended but its outcome could not be recorded; the job stays in the started registry
            # and is run again once it is found abandoned (its Retry), so nothing accepted is lost.
            self.log.warning("job %s: Redis unreachable after the solve (%s); waiting for it", job.id, exc)
            wait_for_redis(self.connection, lambda: self._stop_requested)
        except _REDIS_FULL as exc:
            # Its start or its end could not be recorded: RQ's intermediate queue (a start never recorded) or
            # the started registry (an end never recorded) hands the job on once it is found stuck or abandoned.
            self._full(f"recording job {job.id}", exc)
            wait_for_writes(self.connection, lambda: self._stop_requested, name=self.name)

    # --- the work horse: dies with its worker, never writes into a dead worker's record -------------------------
    def main_work_horse(self, job: Job, queue: Queue) -> None:
        self._worker_pid = os.getppid()
        # the worker killed (kill -9): its job is run again elsewhere, so this solve would only hold a core and
        # write into a record of a worker that is gone
        die_with_parent(signal.SIGKILL, self._worker_pid)
        super().main_work_horse(job, queue)

    def _orphaned(self) -> bool:
        return self._worker_pid is not None and os.getppid() != self._worker_pid

    def _count(self, pipeline: Any, field: str, by: float) -> None:
        """The worker's counters: not written once its worker is gone (HINCRBY would recreate its hash with no TTL,
        listed as live for ever); else written with the hash's TTL renewed after them."""
        if self._orphaned():
            return
        conn = pipeline if pipeline is not None else self.connection
        if isinstance(by, int):
            conn.hincrby(self.key, field, by)
        else:
            conn.hincrbyfloat(self.key, field, by)
        conn.expire(self.key, self.worker_ttl + 60)

    def increment_failed_job_count(self, pipeline: Any = None) -> None:
        self._count(pipeline, "failed_job_count", 1)

    def increment_successful_job_count(self, pipeline: Any = None) -> None:
        self._count(pipeline, "successful_job_count", 1)

    def increment_total_working_time(self, job_execution_time: Any, pipeline: Any) -> None:
        self._count(pipeline, "total_working_time", float(job_execution_time.total_seconds()))

    # --- SIGTERM: finish within the grace, or give the job back without spending a retry ------------------------
    def request_stop(self, signum: int, frame: Any) -> None:
        self.stop_asked = True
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
        except (*_REDIS_DOWN, *_REDIS_FULL) as exc:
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
        except (
            ValueError
        ) as exc:  # the default scenario at this node count is refused (a grid rule): serve anyway
            log.warning("warm-up solve skipped: %s", exc)
    return time.perf_counter() - t0


def build_worker(settings: WorkerSettings, conn: Redis, name: str | None = None) -> StsWorker:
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
    _watch_supervisor()
    delay = settings.restart_backoff_s / 2
    while True:
        worker = build_worker(settings, conn, name)
        log.info("listening on %s queue %s", store.redacted(settings.redis_url), settings.queue_name)
        full = False
        began = time.monotonic()
        try:
            worker.work(burst=burst, logging_level="INFO", with_scheduler=False)
        except _REDIS_DOWN as exc:  # while registering: Redis is away at start
            log.warning("Redis unreachable (%s)", exc)
        except _REDIS_FULL as exc:  # while registering: Redis refuses the registration's writes
            log.warning("Redis is full (%s): cannot register", exc)
            full = True
        stopping[0] = worker._stop_requested or worker.stop_asked or burst
        if stopping[0]:
            return 0
        # RQ's loop quits, without a stop, only on an error it does not handle (a Redis outage longer than the
        # retries, a write refused by a full Redis, or its own): work on, instead of leaving the queue undrained
        # until someone restarts us (a restarted worker died on its first registration write while Redis stayed
        # full, 41 times in 10 minutes).
        _stop_on_signal(stopping)
        try:
            if full or worker.saw_full or not writable(conn):
                if not wait_for_writes(conn, lambda: stopping[0]):
                    return 0
                log.info("Redis takes writes again: rejoining the queue")
                name = None
                continue
        except _REDIS_DOWN:
            log.warning("Redis unreachable: waiting for it, then rejoining the queue")
            if not wait_for_redis(conn, lambda: stopping[0]):
                return 0
            log.info("Redis is back: rejoining the queue")
            name = None  # a fresh registration (the old one may still be expiring)
            continue
        # Redis answers and takes writes: the loop ended over an error of its own (RQ logged it). Rejoin after a
        # backoff that doubles while that keeps happening, as a supervisor restarting us would.
        ended_soon = time.monotonic() - began < 60
        delay = min(settings.restart_backoff_max_s, delay * 2) if ended_soon else settings.restart_backoff_s
        log.warning("the work loop ended; rejoining the queue in %.1f s", delay)
        deadline = time.monotonic() + delay
        while time.monotonic() < deadline and not stopping[0]:
            time.sleep(0.1)
        if stopping[0]:
            return 0
        name = None


def _watch_supervisor() -> None:
    """Under `sts serve` (STS_SUPERVISOR_PID): when the supervisor is gone, however it died, stop, giving a running
    job back to the queue at once: nobody waits for this worker's grace any more (the kernel's PR_SET_PDEATHSIG
    sent the first SIGTERM already; this is the second, and the first where prctl is not there)."""
    supervisor = os.environ.get("STS_SUPERVISOR_PID", "")
    if not supervisor.isdigit() or os.getppid() != int(supervisor):
        return

    def orphaned() -> None:
        log.warning("the supervisor (pid %s) is gone: stopping, giving any running job back", supervisor)
        for _ in range(2):  # a warm stop, then give the job back (StsWorker.request_force_stop)
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1.0)

    watch_parent(orphaned, int(supervisor))


def _stop_on_signal(flag: list[bool]) -> None:
    def handler(signum: int, frame: object) -> None:
        flag[0] = True

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
