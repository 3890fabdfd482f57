"""The worker's settings, from the environment (prefix STS_); the one place their defaults live."""

from __future__ import annotations

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict

from solver.time_limit import DEFAULT_TIME_LIMIT_S, TIMEOUT_MARGIN_S
from worker.store import DEFAULT_REDIS_URL, MAX_QUEUED_JOBS, QUEUE_NAME, RESULT_TTL_S


class WorkerSettings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="STS_", extra="ignore")

    redis_url: str = DEFAULT_REDIS_URL
    redis_password: str = Field("", description="Redis AUTH password (added to redis_url when it has none)")
    queue_name: str = QUEUE_NAME
    # The worker's own cap on a whole solve's wall time; the job may ask for less (the API passes its limit), and
    # the task keeps it below the job's RQ timeout in any case.
    solver_time_limit_s: float = Field(DEFAULT_TIME_LIMIT_S, gt=0)
    # Margin kept between the solver's worst case and RQ's job timeout (post-processing, a first compile).
    timeout_margin_s: float = Field(TIMEOUT_MARGIN_S, ge=0)
    progress_interval_s: float = Field(0.15, gt=0, description="at most one progress write per interval")
    progress_ttl_s: int = 86400
    failure_ttl_s: int = 86400
    result_ttl_s: int = Field(
        RESULT_TTL_S,
        ge=0,
        description="results and seeds expire after this (0 = never); see store.RESULT_TTL_S",
    )
    # Liveness: the parent heart-beats every job_monitoring_interval_s while its work horse solves; a started
    # job whose heartbeat is older than interval + heartbeat_grace_s is abandoned (its worker died) and the next
    # maintenance pass of any live worker (every maintenance_interval_s; an idle worker wakes every
    # worker_ttl_s - 15 s) re-enqueues it through its Retry: a killed worker's job runs again within ~40 s.
    worker_ttl_s: int = Field(20, ge=16)
    job_monitoring_interval_s: int = Field(5, ge=1)
    heartbeat_grace_s: int = Field(15, ge=2)
    maintenance_interval_s: int = Field(10, ge=1)
    # Shutdown (SIGTERM/SIGINT): a running solve may finish for this long (default: the solver's limit plus the
    # margin, so every solve can), then it is stopped and put back on the queue without spending a retry; a
    # second signal gives it back at once.
    shutdown_grace_s: float = Field(330.0, ge=0)
    # A Redis outage: each command is retried for about this long before the error reaches RQ; after that the
    # worker waits for Redis and rejoins the queue (it never quits over an outage).
    redis_outage_s: float = Field(30.0, gt=0)
    # sts serve's supervision: a dead worker (or API) is restarted after a backoff that doubles from
    # restart_backoff_s up to restart_backoff_max_s while it keeps dying within a minute of its start.
    restart_backoff_s: float = Field(1.0, gt=0)
    restart_backoff_max_s: float = Field(30.0, gt=0)
    # Redis memory (sts serve's private Redis): maxmemory with volatile-lru, so only keys with a TTL (results,
    # seeds, labels, progress) are evicted, never the queue or a queued job; "0" = no limit.
    redis_maxmemory: str = "1gb"
    # The API's backlog cap (STS_MAX_QUEUED_JOBS, app/config.py): `sts serve` refuses a maxmemory too small for it
    # (worker.store.min_maxmemory_bytes).
    max_queued_jobs: int = Field(MAX_QUEUED_JOBS, ge=0)
    # Solves are batch work: a worker (and the work horses it forks) runs at this nice level, so that the API on the
    # same machine answers cache hits and health checks first (Linux nice, 0-19; 0 = no change).
    niceness: int = Field(10, ge=0, le=19)
    prepare_num_nodes: int = 100  # the default scenario's node count, built (and compiled) at start
    warmup_solve: bool = True  # and solved once, unstored, so that forked work horses start warm
