"""The RQ task of a capability question (solver/capability.py): the whole search runs in one job, and each probe is
an ordinary cached solve of the service: a result already under the probe's scenario id is read (no solve), a new
probe's result, optimum and failure are stored as `worker.tasks.run_solve` stores them, so POST /solves of the same
scenario is a cache hit. A warm-started probe is stored under `store.seeded_solve_id(scenario id, seed id)`, never
under the plain id (which means the fresh solve). Enqueued by the API by its dotted name (store.CAPABILITY_TASK)
with JSON arguments only.
"""

from __future__ import annotations

import json
import logging
import time
from dataclasses import asdict
from typing import Any

from rq import get_current_job

from solver import capability
from solver.capability import Outcome, verdict_of
from solver.result import WarmStart
from solver.scenario import Scenario
from worker import store
from worker.settings import WorkerSettings

log = logging.getLogger(__name__)


class Budget:
    """A question's time budget (STS_CAPABILITY_TIME_BUDGET_S, sent by the API): once spent, no probe starts."""

    def __init__(self, seconds: float | None) -> None:
        self.seconds = seconds
        self.deadline = None if seconds is None else time.monotonic() + seconds
        self.refused = 0  # probes not started for want of budget

    def left_s(self) -> float:
        return float("inf") if self.deadline is None else self.deadline - time.monotonic()


def cached_evaluate(
    conn: Any, settings: WorkerSettings, time_limit_s: float, budget: Budget | None = None
) -> capability.Evaluate:
    """Probes through the service's cache; the seed handed on is (the solve id it is stored under, WarmSeed).
    With `budget`, a probe that is not cached starts only while budget is left, and gets at most what is left."""
    from solver.api import WarmSeed, solve
    from solver.exceptions import SolveFailed

    budget = budget or Budget(None)

    def evaluate(scenario: Scenario, seed: Any, *, unassisted_fails: bool = False) -> Outcome:
        t0 = time.perf_counter()
        sid = scenario.scenario_id()
        seed_id, warm = seed if seed is not None else (None, None)
        ids = [sid] if seed_id is None else [sid, store.seeded_solve_id(sid, seed_id)]
        for known in ids:
            raw = store.read_result_raw(conn, known)
            if raw is not None:
                stored = store.read_seed(conn, known)
                return Outcome(
                    "can_rise",
                    known,
                    result=json.loads(raw),
                    seed=(known, WarmSeed(**stored)) if stored else None,
                    wall_s=time.perf_counter() - t0,
                    cached=True,
                )
        failure = store.read_failure(conn, ids[-1])
        if failure is not None:
            return Outcome(verdict_of(str(failure.get("kind"))), ids[-1], failure=failure, cached=True)
        target = ids[-1]
        left = budget.left_s()
        if left < 1.0:  # the question's budget is spent: the probe is not run (nor stored: it is no answer)
            budget.refused += 1
            spent = {
                "kind": "timed_out",
                "message": f"not started: the question's time budget of {budget.seconds:g} s was spent",
                "solver_status": None,
            }
            return Outcome("not_found_in_budget", target, failure=spent)
        limit = min(time_limit_s, left)
        try:
            solution = solve(scenario, time_limit_s=limit, seed=warm, unassisted_fails=unassisted_fails)
        except SolveFailed as exc:
            if (
                exc.kind != "timed_out" or limit >= time_limit_s
            ):  # cut short by the budget: not the probe's answer
                store.write_failure(conn, target, exc.as_dict(), settings.failure_ttl_s)
            return Outcome(
                verdict_of(exc.kind), target, failure=exc.as_dict(), wall_s=time.perf_counter() - t0
            )
        warm_start = None if seed_id is None else WarmStart(seed_id=seed_id, used=True, reason=None)
        result = solution.result().attach(solve_id=target, warm_start=warm_start).to_dict(label=False)
        optimum = WarmSeed.of(solution.raw)
        store.write_seed(conn, target, store.dumps(asdict(optimum)), settings.result_ttl_s)
        store.write_result(conn, target, store.dumps(result), settings.result_ttl_s)
        return Outcome(
            "can_rise", target, result=result, seed=(target, optimum), wall_s=time.perf_counter() - t0
        )

    return evaluate


def answer(
    definition: dict[str, Any], evaluate: capability.Evaluate, progress: capability.ProgressFn | None
) -> dict[str, Any]:
    """Run the question `definition` ({question, base, joints, profile, goal, max_probes}) with `evaluate`."""
    base = Scenario.model_validate({k: v for k, v in definition["base"].items() if k != "label"})
    common: dict[str, Any] = {
        "evaluate": evaluate,
        "progress": progress,
        "max_probes": definition["max_probes"],
    }
    question = definition["question"]
    if question == "lowest_seat":
        return capability.lowest_seat(base, **common)
    if question == "least_assistance":
        return capability.least_assistance(
            base, joints=definition.get("joints") or "knee", profile=definition.get("profile"), **common
        )
    return capability.best_duration(base, goal=definition.get("goal") or "least_effort", **common)


def run_capability(
    capability_id: str,
    definition: dict[str, Any],
    probe_time_limit_s: float | None = None,
    time_budget_s: float | None = None,
) -> dict[str, Any]:
    """The job: answer the question, writing the probes so far to the progress key and the answer at the end.
    `time_budget_s`: no probe starts after it (the answer then says so under `budget`, and is uncertain)."""
    settings = WorkerSettings()
    job = get_current_job()
    if job is None:
        from redis import Redis

        conn = Redis.from_url(settings.redis_url)
    else:
        conn = job.connection
    limit = settings.solver_time_limit_s
    if probe_time_limit_s is not None:
        limit = min(limit, float(probe_time_limit_s))
    probes: list[dict[str, Any]] = []

    def progress(report: dict[str, Any]) -> None:
        probes.append(report["last_probe"])
        body = {"probes_done": report["probes_done"], "probes_max": report["probes_max"], "probes": probes}
        conn.set(store.capability_progress_key(capability_id), store.dumps(body), ex=settings.progress_ttl_s)

    budget = Budget(time_budget_s)
    started = time.monotonic()
    out = answer(definition, cached_evaluate(conn, settings, limit, budget), progress)
    out["id"] = capability_id
    out["budget"] = {
        "time_budget_s": time_budget_s,
        "spent_s": round(time.monotonic() - started, 3),
        "probes_not_started": budget.refused,
        "exhausted": budget.refused > 0,
    }
    if budget.refused:
        out["certain"] = False
    ttl = settings.result_ttl_s or None
    conn.set(store.capability_result_key(capability_id), store.dumps(out), ex=ttl)
    # the question's definition was held (no TTL) while it ran: now it is kept like its answer
    store.release_handle(conn, store.capability_key(capability_id), settings.result_ttl_s)
    return {"id": capability_id, "solves": out["solves"]}
