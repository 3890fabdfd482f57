"""A study's storage: the record under `sts:study:{id}` (its definition and point ids, JSON), the per-point
summary cache `sts:study:{id}:summary` (solve id -> JSON; results never change under their id), and the
submission of its points.

Each point goes through `app.solves.submit`, the code path of POST /solves: cached, deduplicated, a failed point is
requeued on resubmission. What the points are and which seeds they start from: app/study_plan.py.
"""

from __future__ import annotations

import json
import time
from typing import Any, cast

from redis import Redis

from app import labels, solves
from app.config import Settings
from app.security import admit
from app.study_plan import plan, submission_order
from app.study_schemas import StudyCreate
from worker import store


def study_key(study_id: str) -> str:
    return f"{store.PREFIX}:study:{study_id}"


def summary_key(study_id: str) -> str:
    return f"{store.PREFIX}:study:{study_id}:summary"


def create(conn: Redis, body: StudyCreate, settings: Settings, client: str) -> dict[str, Any]:
    """Admit the study whole or refuse it whole, then store it and submit every point.

    Before anything is stored or queued, the points that would create jobs are admitted at once
    (`app.security.admit`: the global backlog cap, the client's rate counted per point, its cap on queued work);
    a refusal (429/503) leaves nothing behind. The record (first definition wins; the same study again keeps
    it) carries no label: the study's and its points' labels are the submitting client's (app.labels)."""
    p = plan(body)
    parents = p.parents
    ids = [""] * len(parents)
    for i in submission_order(parents):  # a seeded id names its seed's id: resolve them anchor-outward
        parent = parents[i]
        own = p.scenarios[i].scenario_id()
        ids[i] = own if parent is None else store.seeded_solve_id(own, ids[parent])
    record: dict[str, Any] = {
        "id": p.id,
        "label": None,
        "base": p.base,
        "sweep": p.sweep,
        "warm_start": p.warm_start,
        "points": [
            {**pt, "solve_id": ids[i], "seed_id": None if (parent := parents[i]) is None else ids[parent]}
            for i, pt in enumerate(p.points)
        ],
        "created_s": time.time(),
    }
    ttl = settings.result_ttl_s or None
    new_jobs = [sid for sid in ids if solves.needs_job(conn, sid)]
    now = time.time()
    store.release_overdue_handles(conn, settings.result_ttl_s, now)
    with admit(conn, client, settings, new_jobs):
        if new_jobs:
            # work to do: the record is held (no TTL, never evicted) until the study ends (read_study releases it)
            conn.set(study_key(p.id), store.dumps(record), nx=True)
            store.hold_handle(conn, study_key(p.id), now + handle_hold_s(len(new_jobs), settings))
        elif not conn.set(study_key(p.id), store.dumps(record), nx=True, ex=ttl) and ttl:
            if conn.zscore(store.HANDLES_KEY, study_key(p.id)) is None:  # a held record stays held
                conn.expire(study_key(p.id), ttl)
        stored = load(conn, p.id) or record
        for i in submission_order(parents):
            pt = stored["points"][i]
            solves.submit(conn, p.scenarios[i], settings, seed_id=pt.get("seed_id"))
    labels.remember(conn, client, labels.STUDY, {p.id: p.label}, settings.result_ttl_s)
    labels.remember(
        conn,
        client,
        labels.SOLVE,
        {pt["solve_id"]: sc.label for pt, sc in zip(stored["points"], p.scenarios, strict=True)},
        settings.result_ttl_s,
        keep=True,
    )
    return stored


def handle_hold_s(jobs: int, settings: Settings) -> float:
    """The longest a handle stays held when nobody reads it after its work: every job at its timeout, one after
    the other, with each retry (a backstop: reading the finished study releases it at once)."""
    return (jobs + 3) * settings.job_timeout_s * (settings.job_retries + 1)


def release_if_ended(conn: Redis, study_id: str, status: str, settings: Settings) -> None:
    """A finished or failed study's record gets its TTL (it was held while its points ran)."""
    if status in ("finished", "failed"):
        store.release_handle(conn, study_key(study_id), settings.result_ttl_s)


def load(conn: Redis, study_id: str) -> dict[str, Any] | None:
    raw = conn.get(study_key(study_id))
    return None if raw is None else cast("dict[str, Any]", json.loads(raw))


def cached_summaries(conn: Redis, study_id: str) -> dict[bytes, bytes]:
    """The finished points' summaries known so far: solve id -> summary JSON."""
    return cast("dict[bytes, bytes]", conn.hgetall(summary_key(study_id)))


def cache_summaries(conn: Redis, study_id: str, new: dict[str, str], ttl_s: int = 0) -> None:
    if not new:
        return
    conn.hset(summary_key(study_id), mapping=new)  # type: ignore[arg-type]
    if ttl_s:
        conn.expire(summary_key(study_id), ttl_s)


def finished_results(
    conn: Redis, record: dict[str, Any], client: str | None = None
) -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """(point, result) for every finished point, each result with `client`'s label of it (none without one)."""
    ids = [pt["solve_id"] for pt in record["points"]]
    names = labels.recall(conn, client, labels.SOLVE, ids) if client is not None else [None] * len(ids)
    out = []
    for pt, name in zip(record["points"], names, strict=True):
        raw = store.read_result_raw(conn, pt["solve_id"])
        if raw is not None:
            out.append((pt, labels.labelled(json.loads(raw), name)))
    return out
