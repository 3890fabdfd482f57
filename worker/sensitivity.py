"""The RQ task that computes a solved scenario's sensitivities (solver.sensitivity) and stores them by its id.

Enqueued by the API by its dotted name (worker.store.SENSITIVITY_TASK) with JSON arguments only. The scenario is
solved again (deterministic: the same optimum as the cached result) because the multipliers the NLP sensitivity
needs are not part of the stored result.
"""

from __future__ import annotations

from typing import Any

from redis import Redis
from rq import get_current_job

from solver.api import solve
from solver.exceptions import SolveFailed
from solver.scenario import Scenario
from solver.sensitivity import sensitivities
from worker import store
from worker.settings import WorkerSettings


def run_sensitivity(scenario: dict[str, Any], time_limit_s: float | None = None) -> dict[str, Any]:
    settings = WorkerSettings()
    job = get_current_job()
    conn = job.connection if job is not None else Redis.from_url(settings.redis_url)
    sc = Scenario.model_validate(scenario)
    sid = sc.scenario_id()
    limit = min(settings.solver_time_limit_s, time_limit_s or settings.solver_time_limit_s)
    try:
        result = sensitivities(solve(sc, time_limit_s=limit))
    except SolveFailed as exc:
        if job is not None:
            job.retries_left = 0
        raise RuntimeError(f"{exc.kind}: {exc.message}") from None
    result["scenario_id"] = sid
    conn.set(
        store.sensitivity_key(sid), store.dumps(result), ex=settings.result_ttl_s or None
    )  # a cache, as results
    return {"scenario_id": sid, "status": "finished", "key": store.sensitivity_key(sid)}
