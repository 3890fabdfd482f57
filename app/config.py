"""The API's settings, from the environment (prefix STS_), in one class; the one place their defaults live."""

from __future__ import annotations

from functools import lru_cache

from pydantic import Field, model_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from solver.time_limit import DEFAULT_TIME_LIMIT_S, TIMEOUT_MARGIN_S
from worker.store import DEFAULT_REDIS_URL, MAX_QUEUED_JOBS, QUEUE_NAME, RESULT_TTL_S


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="STS_", extra="ignore")

    redis_url: str = DEFAULT_REDIS_URL
    redis_password: str = Field("", description="Redis AUTH password (added to redis_url when it has none)")
    queue_name: str = QUEUE_NAME
    redis_timeout_s: float = Field(
        1.0, gt=0, description="socket connect/read timeout: a dead Redis answers 503 fast"
    )
    # RQ's job timeout (work-horse kill) and the solver's time limit sent with each job. The limit covers the
    # whole solve (IPOPT is stopped at the deadline); the margin covers a first compile and storing the result.
    job_timeout_s: int = Field(900, gt=0)
    solver_time_limit_s: float = Field(DEFAULT_TIME_LIMIT_S, gt=0)
    job_retries: int = Field(
        2,
        ge=0,
        description="re-runs of a job whose worker died mid-solve (RQ Retry; a solver failure is final)",
    )
    job_result_ttl_s: int = Field(
        3600, description="RQ's own job result; the result itself lives in sts:result:{id}"
    )
    job_failure_ttl_s: int = Field(
        86400, description="how long a failed job record is kept (resubmission requeues)"
    )
    max_body_bytes: int = Field(16384, gt=0)
    retry_after_s: int = Field(2, ge=1, description="Retry-After on 202 answers")
    unavailable_retry_after_s: int = Field(5, ge=1, description="Retry-After on 503 answers")
    sse_poll_interval_s: float = Field(0.2, gt=0)
    sse_max_duration_s: float = Field(1800.0, gt=0)
    sse_keepalive_s: float = Field(15.0, gt=0)
    compare_max_ids: int = Field(12, ge=1)
    # Access. STS_API_KEYS: comma-separated keys; when set, every /api/v1 route but /health needs X-API-Key.
    api_keys: str = Field("", description="comma-separated API keys; empty = the REST API is open")
    rate_limit_per_min: int = Field(
        120,
        ge=0,
        description="new solves (not cache hits) per client per minute, a study counting its new points, "
        "sensitivity and convergence requests one each; 0 = no limit",
    )
    client_max_queued_jobs: int = Field(
        100, ge=0, description="jobs one client's requests created that are queued or running; 0 = no cap"
    )
    max_queued_jobs: int = Field(
        MAX_QUEUED_JOBS,
        ge=0,
        description="jobs waiting (queued, deferred, scheduled) in the whole service; 0 = no cap",
    )
    # A capability question's time budget (worker/capability.py): no probe starts after it (the answer is then
    # uncertain, its remaining probes "not found within the budget"); the job's timeout follows from it.
    capability_time_budget_s: float = Field(600.0, gt=0)
    # /health counts a worker live while its heartbeat is younger than this (the workers' STS_WORKER_TTL_S): a
    # registration that outlived its worker (killed, its record recreated) is shown as stale, not live.
    worker_ttl_s: int = Field(20, ge=1)
    # Event streams open at once (app/streams.py): per client (429) and in the whole service (503).
    sse_max_per_client: int = Field(8, ge=1)
    sse_max_total: int = Field(64, ge=1)
    # Retention: results and their seeds (worker), labels, study records and summaries (API) expire after this;
    # with Redis' maxmemory-policy volatile-lru only such keys are evicted, never the queue or a queued job.
    result_ttl_s: int = Field(RESULT_TTL_S, ge=0, description="0 = never expire")
    # CPU-heavy request work (app/limits.py): compare figure builds at once per API process, and how long a
    # request waits for a free slot before it is answered 503.
    compare_max_concurrent: int = Field(1, ge=1)
    compare_queue_wait_s: float = Field(10.0, ge=0)
    # Slow clients (app/server.py): a request's headers and body must arrive within this, else the connection
    # is closed (408 when nothing was answered on it yet).
    request_read_timeout_s: float = Field(10.0, gt=0)

    @property
    def api_key_set(self) -> frozenset[str]:
        return frozenset(k.strip() for k in self.api_keys.split(",") if k.strip())

    @model_validator(mode="after")
    def _time_limit_below_job_timeout(self) -> Settings:
        # The solver's limit covers the whole solve; a margin is kept for a first compile and storing the result.
        if self.solver_time_limit_s + TIMEOUT_MARGIN_S > self.job_timeout_s:
            raise ValueError(
                f"STS_SOLVER_TIME_LIMIT_S = {self.solver_time_limit_s:g} s must stay below RQ's job timeout: "
                f"limit + {TIMEOUT_MARGIN_S:g} s must be <= STS_JOB_TIMEOUT_S = {self.job_timeout_s} s"
            )
        return self


@lru_cache
def get_settings() -> Settings:
    return Settings()
