"""The RQ task: solve one scenario and store the result under its cache key.

Enqueued by the API by its dotted name (worker.store.TASK) with JSON arguments only. Every finished solve also
stores its optimum (primal and dual, `sts:seed:{id}`) so that a study's neighbouring point can start from it; a
point given `seed_id` is stored under `store.seeded_solve_id(scenario id, seed_id)`, never under the plain
scenario id.
"""

from __future__ import annotations

import logging
from dataclasses import asdict
from typing import Any

from rq import get_current_job

from solver.api import WarmSeed, solve
from solver.exceptions import SolveFailed
from solver.result import WarmStart
from solver.scenario import Scenario
from solver.solve import NEIGHBOUR_START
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


def _load_seed(conn: Any, seed_id: str | None) -> tuple[WarmSeed | None, WarmStart | None]:
    """The seed's optimum and the result's `warm_start` (None without a seed)."""
    if seed_id is None:
        return None, None
    data = store.read_seed(conn, seed_id)
    if data is None:
        # The seed solve failed (or its optimum expired): this point gets the full strategy, and says so.
        return None, WarmStart(seed_id=seed_id, used=False, reason="the seed solve has no stored optimum")
    return WarmSeed(**data), WarmStart(seed_id=seed_id, used=False, reason=None)


class _CountingProgress:
    """Forwards the solver's per-iteration reports and counts them."""

    def __init__(self, forward: ProgressWriter) -> None:
        self.forward = forward
        self.calls = 0

    def __call__(self, report: dict[str, Any]) -> None:
        self.calls += 1
        self.forward(report)


def run_solve(
    scenario: dict[str, Any],
    time_limit_s: float | None = None,
    seed_id: str | None = None,
    solve_id: str | None = None,
) -> dict[str, Any]:
    """Solve `scenario` (a Scenario as JSON); the result goes to sts:result:{id}, the RQ return value is small.

    With `seed_id` (a finished neighbour's solve id) the solve starts from that optimum and is stored under
    `solve_id`, which must be `store.seeded_solve_id(scenario id, seed_id)`."""
    settings = WorkerSettings()
    job = get_current_job()
    if job is None:  # called directly (tests, scripts): use a connection of our own
        from redis import Redis

        conn = Redis.from_url(settings.redis_url)
        job_timeout = None
    else:
        conn = job.connection
        job_timeout = job.timeout
    # A label is its submitter's, kept by the API per client; the shared job and result carry none (a job
    # queued before that rule may still name one: it is dropped, never validated or stored).
    sc = Scenario.model_validate({k: v for k, v in scenario.items() if k != "label"})
    sid = sc.scenario_id() if seed_id is None else store.seeded_solve_id(sc.scenario_id(), seed_id)
    if solve_id is not None and solve_id != sid:
        raise ValueError(f"solve_id {solve_id} is not the id of this scenario seeded from {seed_id}")
    if job is not None and job.id != sid:
        log.warning("job id %s differs from the scenario id %s (model version changed?)", job.id, sid)
    store.count_run(conn, sid)
    limit = effective_time_limit_s(time_limit_s, settings, job_timeout)
    progress = ProgressWriter(conn, sid, settings.progress_interval_s, settings.progress_ttl_s)
    seed, warm_start = _load_seed(conn, seed_id)
    counted = _CountingProgress(progress)
    try:
        solution = solve(sc, progress=counted, time_limit_s=limit, seed=seed)
    except SolveFailed as exc:
        if job is not None:
            job.retries_left = 0  # a solver failure is the scenario's answer: final, never retried by RQ
        progress.flush()
        store.write_failure(conn, sid, exc.as_dict(), settings.failure_ttl_s)
        raise SolveJobFailed(f"{exc.kind}: {exc.message} (solver status {exc.solver_status})") from None
    progress.flush()
    result = solution.result()
    if warm_start is not None and seed is not None:
        # The seeded attempt is abandoned for the full strategy when it does not converge within its budget;
        # refined from the coarse grid, the chosen start is named "neighbour@<nodes>".
        used = result.solver.strategy.chosen.start == NEIGHBOUR_START
        reason = None if used else "the warm start did not converge within its budget; the full strategy ran"
        warm_start = warm_start.model_copy(update={"used": used, "reason": reason})
    # Every IPOPT iteration of this solve (all starts and stages, an abandoned warm start too): what a study's
    # warm starts are measured by.
    result = result.attach(solve_id=sid, warm_start=warm_start, iterations_total=counted.calls)
    # The optimum first: a result visible to a study means its neighbours may already start from it.
    store.write_seed(conn, sid, store.dumps(asdict(WarmSeed.of(solution.raw))), settings.result_ttl_s)
    # Stored without a label: the API serves each result with the requester's (app/labels.py)
    store.write_result(conn, sid, store.dumps(result.to_dict(label=False)), settings.result_ttl_s)
    return {"scenario_id": sid, "status": result.solver.status, "result_key": store.result_key(sid)}
