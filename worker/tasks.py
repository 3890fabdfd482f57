"""The RQ task: solve one scenario and store the result under its cache key.

Enqueued by the API by its dotted name (worker.store.TASK) with JSON arguments only.
"""

from __future__ import annotations

import logging
from typing import Any

from rq import get_current_job

from solver.api import solve
from solver.exceptions import SolveFailed
from solver.scenario import Scenario
from worker import store
from worker.progress import ProgressWriter
from worker.settings import WorkerSettings

log = logging.getLogger(__name__)


class SolveJobFailed(Exception):
    """Raised so that RQ marks the job failed; the details are already in sts:failure:{id}."""


def effective_time_limit_s(
    requested_s: float | None, settings: WorkerSettings, job_timeout_s: float | None
) -> float:
    """The smallest of what the job asks, the worker's own cap, and what fits below RQ's job timeout.

    The solver's limit covers the whole solve (IPOPT is stopped through its iteration callback at the deadline),
    so limit + margin must fit under RQ's job timeout (RQ cannot interrupt native code; the margin covers a first
    compile for a new node count and storing the result).
    """
    limit = settings.solver_time_limit_s
    if requested_s is not None:
        limit = min(limit, float(requested_s))
    if job_timeout_s is not None and job_timeout_s > 0:
        limit = min(limit, max(float(job_timeout_s) - settings.timeout_margin_s, 0.01))
    return limit


def run_solve(scenario: dict[str, Any], time_limit_s: float | None = None) -> dict[str, Any]:
    """Solve `scenario` (a Scenario as JSON); the result goes to sts:result:{id}, the RQ return value is small."""
    settings = WorkerSettings()
    job = get_current_job()
    if job is None:  # called directly (tests, scripts): use a connection of our own
        from redis import Redis

        conn = Redis.from_url(settings.redis_url)
        job_timeout = None
    else:
        conn = job.connection
        job_timeout = job.timeout
    sc = Scenario.model_validate(scenario)
    sid = sc.scenario_id()
    if job is not None and job.id != sid:
        log.warning("job id %s differs from the scenario id %s (model version changed?)", job.id, sid)
    store.count_run(conn, sid)
    limit = effective_time_limit_s(time_limit_s, settings, job_timeout)
    progress = ProgressWriter(conn, sid, settings.progress_interval_s, settings.progress_ttl_s)
    try:
        solution = solve(sc, progress=progress, time_limit_s=limit)
    except SolveFailed as exc:
        if job is not None:
            job.retries_left = 0  # a solver failure is the scenario's answer: final, never retried by RQ
        progress.flush()
        store.write_failure(conn, sid, exc.as_dict(), settings.failure_ttl_s)
        raise SolveJobFailed(f"{exc.kind}: {exc.message} (solver status {exc.solver_status})") from None
    progress.flush()
    result = solution.to_dict()
    store.write_result(conn, sid, store.dumps(result), settings.result_ttl_s)
    return {"scenario_id": sid, "status": result["solver"]["status"], "result_key": store.result_key(sid)}
