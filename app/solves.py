"""Solves: submit (cache hit, dedupe, enqueue), look up status/progress/result. Redis and RQ, no solver code.

Deduplication: the job id is the scenario id, enqueued with RQ's `unique=True` (atomic in Redis: of many identical
concurrent submissions exactly one creates the job, the others get DuplicateJobError and join it). A failed id is
deleted and requeued under a short SET NX lock, so concurrent resubmissions of a failed id also make one job.

A study point warm-started from a neighbour (`seed_id`) has its own id (`store.seeded_solve_id`) and waits for its
seed through an RQ dependency (allowed to fail: the point then gets the full strategy). RQ refuses `unique=True`
with dependencies, so such a job is created under the same kind of SET NX lock instead.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from contextlib import AbstractContextManager
from dataclasses import dataclass
from typing import Any

from redis import Redis
from rq import Queue, Retry
from rq.exceptions import DuplicateJobError, NoSuchJobError
from rq.job import Dependency, Job, JobStatus
from rq.serializers import JSONSerializer

from app import labels
from app.config import Settings
from app.errors import Problem
from app.schemas import ScenarioCreate
from solver.result import Result
from worker import store

API_PREFIX = "/api/v1"
_QUEUED = {
    JobStatus.QUEUED,
    JobStatus.CREATED,
    JobStatus.DEFERRED,
    JobStatus.SCHEDULED,
    JobStatus.READY_TO_ENQUEUE,
    JobStatus.RATE_LIMITED,
}
_FAILED = {JobStatus.FAILED, JobStatus.STOPPED, JobStatus.CANCELED}
_ID = re.compile(r"[0-9a-f]{64}")


def is_solve_id(sid: str) -> bool:
    """Ours: 64 lowercase hex digits (a sha256). Anything else is unknown (404) without asking Redis or RQ."""
    return _ID.fullmatch(sid) is not None


def links(sid: str) -> dict[str, str]:
    base = f"{API_PREFIX}/solves/{sid}"
    return {"self": base, "events": f"{base}/events", "csv": f"{base}/result.csv"}


@dataclass
class SolveState:
    """What is known about one id. `result_raw` is the stored result JSON, passed on unparsed."""

    id: str
    status: str
    progress: dict[str, Any] | None = None
    error: dict[str, Any] | None = None
    result_raw: bytes | None = None

    def public_json(self, label: str | None = None) -> bytes:
        """The SolvePublic body, built around the stored result without parsing it (the cache-hit fast path).

        `label` is the requesting client's label for this solve (app.labels): it is the result's `label`, whatever
        label the stored result may still carry."""
        head: dict[str, Any] = {
            "id": self.id,
            "status": self.status,
            "label": label,
            "progress": self.progress,
            "error": self.error,
            "links": links(self.id),
        }
        text = json.dumps(head, allow_nan=False, separators=(",", ":"))
        if self.result_raw is None:
            return (text[:-1] + ',"result":null}').encode()
        return text[:-1].encode() + b',"result":' + labels.with_label(self.result_raw, label) + b"}"

    def public_events_status(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "status": self.status,
            "progress": self.progress,
            "error": self.error,
            "links": links(self.id),
        }


def queue_for(conn: Redis, settings: Settings) -> Queue:
    return Queue(settings.queue_name, connection=conn, serializer=JSONSerializer)


def _fetch_job(conn: Redis, sid: str) -> Job | None:
    try:
        return Job.fetch(sid, connection=conn, serializer=JSONSerializer)
    except NoSuchJobError:
        return None


def _job_error(job: Job) -> dict[str, Any]:
    text = None
    try:
        latest = job.latest_result()
        text = getattr(latest, "exc_string", None) if latest is not None else None
    except Exception:
        text = None
    last_line = (text or "").strip().splitlines()[-1:] or ["the job failed without a solver report"]
    return {"kind": "worker_error", "message": last_line[0][:500], "solver_status": None}


def state(conn: Redis, sid: str) -> SolveState | None:
    """The id's state, or None when nothing is known about it."""
    if not is_solve_id(sid):
        return None
    raw, progress = store.read_result_and_progress(conn, sid)
    if raw is not None:
        return SolveState(sid, "finished", progress=progress, result_raw=raw)
    job = _fetch_job(conn, sid)
    failure = store.read_failure(conn, sid)
    if job is None:
        return SolveState(sid, "failed", progress=progress, error=failure) if failure is not None else None
    status = job.get_status(refresh=False)
    if status in _FAILED:
        return SolveState(sid, "failed", progress=progress, error=failure or _job_error(job))
    if status == JobStatus.FINISHED:
        raw, progress = store.read_result_and_progress(conn, sid)  # written before the job finished
        if raw is not None:
            return SolveState(sid, "finished", progress=progress, result_raw=raw)
        return SolveState(
            sid,
            "failed",
            progress=progress,
            error={
                "kind": "worker_error",
                "message": "the job finished but stored no result",
                "solver_status": None,
            },
        )
    if status == JobStatus.STARTED:
        return SolveState(sid, "started", progress=progress)
    return SolveState(sid, "queued", progress=None)


def _enqueue(
    queue: Queue, scenario: ScenarioCreate, sid: str, settings: Settings, seed_id: str | None = None
) -> Job:
    if seed_id is not None:
        return _enqueue_seeded(queue, scenario, sid, settings, seed_id)
    return _enqueue_call(queue, scenario, sid, settings, unique=True)


def _enqueue_seeded(
    queue: Queue, scenario: ScenarioCreate, sid: str, settings: Settings, seed_id: str
) -> Job:
    conn = queue.connection
    if not conn.set(store.enqueue_lock_key(sid), "1", nx=True, ex=10):
        raise DuplicateJobError(f"job {sid} is being enqueued")
    try:
        if _fetch_job(conn, sid) is not None:
            raise DuplicateJobError(f"job {sid} exists")
        seed_ready = bool(conn.exists(store.seed_key(seed_id))) or _fetch_job(conn, seed_id) is None
        return _enqueue_call(
            queue,
            scenario,
            sid,
            settings,
            unique=False,
            seed_id=seed_id,
            depends_on=None if seed_ready else Dependency(jobs=[seed_id], allow_failure=True),
        )
    finally:
        conn.delete(store.enqueue_lock_key(sid))


def _enqueue_call(
    queue: Queue,
    scenario: ScenarioCreate,
    sid: str,
    settings: Settings,
    unique: bool,
    seed_id: str | None = None,
    depends_on: Dependency | None = None,
) -> Job:
    kwargs: dict[str, Any] = {
        # No label: the job and its result are shared by everyone who asks this scenario (app.labels)
        "scenario": scenario.model_dump(mode="json", exclude={"label"}),
        "time_limit_s": settings.solver_time_limit_s,
    }
    if seed_id is not None:
        kwargs.update(seed_id=seed_id, solve_id=sid)
    return queue.enqueue_call(
        store.TASK,
        kwargs=kwargs,
        depends_on=depends_on,
        timeout=settings.job_timeout_s,
        result_ttl=settings.job_result_ttl_s,
        failure_ttl=settings.job_failure_ttl_s,
        # A worker killed mid-solve leaves its job abandoned; RQ's maintenance re-enqueues it while retries last.
        # A solver failure is final (the task sets retries_left = 0 before failing).
        retry=Retry(max=settings.job_retries) if settings.job_retries > 0 else None,
        description=f"solve {sid[:12]}" + (f" seeded from {seed_id[:12]}" if seed_id else ""),
        job_id=sid,
        unique=unique,
    )


def solve_id_of(scenario: ScenarioCreate, seed_id: str | None = None) -> str:
    """The id a submission of `scenario` (warm-started from `seed_id`, if given) is stored under."""
    own = scenario.scenario_id()
    return own if seed_id is None else store.seeded_solve_id(own, seed_id)


def needs_job(conn: Redis, sid: str) -> bool:
    """True when a submission of `sid` would create a job: no result, and no job queued or running for it."""
    if store.read_result_raw(conn, sid) is not None:
        return False
    job = _fetch_job(conn, sid)
    return job is None or job.get_status(refresh=False) in _FAILED


def submit(
    conn: Redis,
    scenario: ScenarioCreate,
    settings: Settings,
    on_miss: Callable[[list[str]], AbstractContextManager[object]] | None = None,
    seed_id: str | None = None,
) -> tuple[bool, SolveState]:
    """(cache_hit, state). Enqueues at most one job per id, however many submit at once.

    `on_miss([id])` is called before a job is created (admission: the rate limit and the caps; it may raise) and
    the job is queued inside the context it answers (`app.security.admit` holds the job's place in the backlog
    until then); a submission that joins a job already queued or running creates no work and is not charged.
    With `seed_id` the solve starts from that finished (or still running) solve's optimum, under its own id."""
    sid = solve_id_of(scenario, seed_id)
    raw, progress = store.read_result_and_progress(conn, sid)
    if raw is not None:
        return True, SolveState(sid, "finished", progress=progress, result_raw=raw)
    if on_miss is None:
        return _create(conn, scenario, sid, settings, seed_id)
    current = state(conn, sid)
    if current is not None and current.status in ("queued", "started", "finished"):
        return current.status == "finished", current
    with on_miss([sid]):
        return _create(conn, scenario, sid, settings, seed_id)


def _create(
    conn: Redis, scenario: ScenarioCreate, sid: str, settings: Settings, seed_id: str | None
) -> tuple[bool, SolveState]:
    """Queue the job of `sid`, or join the one there is (requeueing it once when it failed)."""
    queue = queue_for(conn, settings)
    try:
        if store.read_failure(conn, sid) is not None and _fetch_job(conn, sid) is None:
            store.clear_attempt(conn, sid)  # an old failure whose job record expired: start afresh
        _enqueue(queue, scenario, sid, settings, seed_id)
        return False, SolveState(sid, "queued")
    except DuplicateJobError:
        pass
    current = state(conn, sid)
    if current is not None and current.status == "failed":
        # Resubmission of a failed id: delete and requeue, one client at a time.
        if conn.set(store.resubmit_lock_key(sid), "1", nx=True, ex=10):
            try:
                current = state(conn, sid)
                if current is not None and current.status == "failed":
                    job = _fetch_job(conn, sid)
                    if job is not None:
                        job.delete()
                    store.clear_attempt(conn, sid)
                    try:
                        _enqueue(queue, scenario, sid, settings, seed_id)
                    except DuplicateJobError:
                        pass
            finally:
                conn.delete(store.resubmit_lock_key(sid))
        current = state(conn, sid)
    if (
        current is None
    ):  # the job vanished between the two looks (deleted by a resubmitter): it is queued again
        current = SolveState(sid, "queued")
    return current.status == "finished", current


def finished_result_raw(conn: Redis, sid: str, label: str | None = None) -> bytes:
    """The result of a finished solve with `label` (the requester's; app.labels) as its label, never the one it
    may have been stored with; 404 for an unknown id, 409 while it is not finished."""
    return labels.with_label(_finished_raw(conn, sid), label)


def result_raw_for(conn: Redis, sid: str, client: str | None = None) -> bytes:
    """The finished result with the requesting client's label (app.labels); without a client, no label."""
    label = None if client is None else labels.recall_one(conn, client, labels.SOLVE, sid)
    return finished_result_raw(conn, sid, label)


def typed_result_for(conn: Redis, sid: str, client: str | None = None) -> Result:
    """result_raw_for, as the typed result (solver/result.py)."""
    return Result.from_json(result_raw_for(conn, sid, client))


def finished_results(conn: Redis, ids: list[str], client: str) -> list[Result]:
    """The typed results of finished solves, each with `client`'s label (404/409 as finished_result_raw)."""
    raws = [_finished_raw(conn, sid) for sid in ids]
    names = labels.recall(conn, client, labels.SOLVE, ids)
    return [Result.from_json(labels.with_label(raw, name)) for raw, name in zip(raws, names, strict=True)]


def _finished_raw(conn: Redis, sid: str) -> bytes:
    st = state(conn, sid)
    if st is None:
        raise Problem(404, "Unknown solve", f"no solve with id {sid}", slug="not-found")
    if st.result_raw is None:
        raise Problem(
            409,
            "Solve not finished",
            f"solve {sid} is {st.status}",
            slug="not-finished",
            solve_status=st.status,
            solve_id=sid,
        )
    return st.result_raw
