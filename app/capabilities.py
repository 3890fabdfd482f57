"""Capability questions: one RQ job per question (store.CAPABILITY_TASK) that runs the search, each probe an
ordinary cached solve (worker/capability.py). The id is sha256 over the canonical definition, the model version and
the solver settings, so the same question always gets the same id (and is answered once)."""

from __future__ import annotations

import hashlib
import json
import time
from typing import Any

from redis import Redis
from rq import Queue, Retry
from rq.exceptions import NoSuchJobError
from rq.job import Job, JobStatus
from rq.serializers import JSONSerializer

from app.capability_schemas import CapabilityCreate
from app.config import Settings
from app.security import admit
from solver.capability import DEFAULT_PROBE_TIME_LIMIT_S
from solver.version import MODEL_VERSION, SOLVER_SETTINGS
from worker import store

API_PREFIX = "/api/v1"
_FAILED = (JobStatus.FAILED, JobStatus.STOPPED, JobStatus.CANCELED)


def capability_id(definition: dict[str, Any]) -> str:
    payload = json.dumps(
        {"capability": definition, "model_version": MODEL_VERSION, "solver": SOLVER_SETTINGS},
        sort_keys=True,
        separators=(",", ":"),
    )
    return hashlib.sha256(payload.encode()).hexdigest()


def links(cid: str) -> dict[str, str]:
    return {"self": f"{API_PREFIX}/capabilities/{cid}"}


def probe_time_limit_s(settings: Settings) -> float:
    return min(settings.solver_time_limit_s, DEFAULT_PROBE_TIME_LIMIT_S)


def _job(conn: Redis, cid: str) -> Job | None:
    try:
        return Job.fetch(cid, connection=conn, serializer=JSONSerializer)
    except NoSuchJobError:
        return None


def state(conn: Redis, cid: str, definition: dict[str, Any] | None = None) -> dict[str, Any] | None:
    """The question's state, or None when nothing is known about it (no stored definition). `definition`: the
    question being submitted, for a look before its definition is stored."""
    if definition is None:
        raw_def = conn.get(store.capability_key(cid))
        if raw_def is None:
            return None
        definition = json.loads(raw_def)
    body: dict[str, Any] = {"id": cid, "question": definition["question"], "links": links(cid)}
    raw_progress = conn.get(store.capability_progress_key(cid))
    body["progress"] = json.loads(raw_progress) if raw_progress else None
    raw = conn.get(store.capability_result_key(cid))
    if raw is not None:
        body.update(status="finished", result=json.loads(raw))
        return body
    job = _job(conn, cid)
    if job is None:
        body.update(
            status="failed", error={"kind": "lost", "message": "the question's job is gone; post it again"}
        )
        return body
    status = job.get_status(refresh=False)
    if status in _FAILED:
        body.update(status="failed", error={"kind": "worker_error", "message": f"the search job {status}"})
    elif status == JobStatus.STARTED:
        body["status"] = "started"
    elif status == JobStatus.FINISHED:
        body.update(status="failed", error={"kind": "worker_error", "message": "the job stored no answer"})
    else:
        body["status"] = "queued"
    return body


def submit(conn: Redis, body: CapabilityCreate, settings: Settings, client: str) -> dict[str, Any]:
    """Enqueue the search, unless it is answered, queued or running; its definition is stored only once the
    question is admitted (a refusal, 429 or 503, leaves nothing behind) or when it is known already."""
    definition = body.definition()
    cid = capability_id(definition)
    ttl = settings.result_ttl_s or None
    store.release_overdue_handles(conn, settings.result_ttl_s, time.time())
    current = state(conn, cid, definition)
    assert current is not None
    if current["status"] == "finished":
        conn.set(store.capability_key(cid), json.dumps(definition), ex=ttl)  # known: its handle is kept
        return current
    if current["status"] in ("queued", "started"):
        conn.set(store.capability_key(cid), json.dumps(definition))  # running: held, never evicted
        store.hold_handle(conn, store.capability_key(cid), time.time() + hold_s(body.max_probes, settings))
        return current
    with admit(conn, client, settings, [cid], weights={cid: solves_charged(definition)}):
        try:
            _enqueue(conn, cid, definition, body.max_probes, settings, ttl, client)
        except Exception:
            conn.delete(store.capability_key(cid))  # nothing was queued (Redis full, say): no handle stays
            conn.zrem(store.HANDLES_KEY, store.capability_key(cid))
            raise
    out = state(conn, cid)
    assert out is not None
    return out


def solves_charged(definition: dict[str, Any]) -> int:
    """What admission charges a question (the rate and the client's cap): the solves it may make. Each probe is a
    solve, an assisted probe (least_assistance) also solves its unassisted twin, and the evidence is one more (two
    when assisted)."""
    per_probe = 2 if definition["question"] == "least_assistance" else 1
    return (int(definition["max_probes"]) + 1) * per_probe


def job_timeout_s(max_probes: int, settings: Settings) -> int:
    """RQ's timeout of a question: its time budget (STS_CAPABILITY_TIME_BUDGET_S, after which no probe starts),
    then one probe and its twin at their whole limit, then the margin every job has; never more than every probe
    at its limit (the timeout before the budget)."""
    limit = probe_time_limit_s(settings)
    budget = settings.capability_time_budget_s + 2 * limit + settings.job_timeout_s
    return int(min(budget, max_probes * 2 * limit + settings.job_timeout_s))


def hold_s(max_probes: int, settings: Settings) -> float:
    """The longest a question's definition stays held (no TTL) if nobody reads it after its search: the job's
    timeout for each of its runs (a backstop: the worker releases it with the answer, a read when it failed)."""
    return job_timeout_s(max_probes, settings) * (settings.job_retries + 1) + 3 * settings.job_timeout_s


def release_if_ended(conn: Redis, cid: str, status: str, settings: Settings) -> None:
    if status in ("finished", "failed"):
        store.release_handle(conn, store.capability_key(cid), settings.result_ttl_s)


def _enqueue(
    conn: Redis,
    cid: str,
    definition: dict[str, Any],
    max_probes: int,
    settings: Settings,
    ttl: int | None,
    client: str,
) -> None:
    # held (no TTL: never evicted) while the search runs; the worker releases it with the answer
    conn.set(store.capability_key(cid), json.dumps(definition))
    store.hold_handle(conn, store.capability_key(cid), time.time() + hold_s(max_probes, settings))
    job = _job(conn, cid)
    if job is not None:
        job.delete()
    conn.delete(store.capability_progress_key(cid))
    limit = probe_time_limit_s(settings)
    Queue(settings.queue_name, connection=conn, serializer=JSONSerializer).enqueue_call(
        store.CAPABILITY_TASK,
        kwargs={
            "capability_id": cid,
            "definition": definition,
            "probe_time_limit_s": limit,
            "time_budget_s": settings.capability_time_budget_s,
        },
        timeout=job_timeout_s(max_probes, settings),
        result_ttl=settings.job_result_ttl_s,
        failure_ttl=settings.job_failure_ttl_s,
        retry=Retry(max=settings.job_retries) if settings.job_retries > 0 else None,
        description=f"capability {definition['question']} {cid[:12]}",
        job_id=cid,
        meta={store.JOB_CLIENT_META: client},  # a long job: workers share its slots per client
    )
