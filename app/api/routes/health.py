"""/health: Redis reachable and writable, its memory, queue length, live workers; "degraded" with the reasons when
the service accepts requests but cannot do its work (issue 25)."""

from __future__ import annotations

import logging
import time
from datetime import UTC, datetime
from typing import Any

import redis.exceptions
from fastapi import APIRouter
from redis import Redis
from rq import worker_registration

from app.api.responses import UNAVAILABLE
from app.config import Settings
from app.deps import RedisDep, SettingsDep
from app.schemas import HealthPublic
from app.solves import queue_for
from solver.version import MODEL_VERSION
from worker import store

router = APIRouter(tags=["health"])
log = logging.getLogger("sts.api")
HEALTH_PROBE_KEY = f"{store.PREFIX}:writable:health"


def _stamp(raw: bytes | None) -> float | None:
    """An RQ timestamp (utcformat: 2026-12-21T20:41:07.123456Z) as seconds since the epoch."""
    if not raw:
        return None
    text = raw.decode().rstrip("Z")
    for fmt in ("%Y-%m-%dT%H:%M:%S.%f", "%Y-%m-%dT%H:%M:%S"):
        try:
            return datetime.strptime(text, fmt).replace(tzinfo=UTC).timestamp()
        except ValueError:
            continue
    return None


def workers_seen(conn: Redis, queue_name: str, settings: Settings) -> dict[str, int]:
    """The workers RQ lists for the queue, split by their heartbeat: live (younger than STS_WORKER_TTL_S, no
    death recorded) and stale (a record that outlived its worker: killed, or written into after its death)."""
    keys = sorted(worker_registration.get_keys(connection=conn, queue=queue_for(conn, settings)))
    pipe = conn.pipeline(transaction=False)
    for key in keys:
        pipe.hmget(key, "last_heartbeat", "death", "state")
    now = time.time()
    live = busy = 0
    for last, death, state in pipe.execute() if keys else []:
        beat = _stamp(last)
        if death is None and beat is not None and now - beat <= settings.worker_ttl_s:
            live += 1
            busy += state == b"busy"
    return {"live": live, "busy": busy, "registered": len(keys), "stale": len(keys) - live}


def memory_and_writes(conn: Redis) -> tuple[dict[str, Any], list[str]]:
    """Redis' memory against its maxmemory and the admission reserve, and whether it takes a write now (a small
    key with a TTL); the problems found, in words."""
    problems: list[str] = []
    info = conn.info("memory")
    used, maxmemory = int(info.get("used_memory", 0)), int(info.get("maxmemory", 0))
    memory: dict[str, Any] = {"used_bytes": used, "maxmemory_bytes": maxmemory}
    if maxmemory > 0:
        reserve = store.memory_reserve_bytes(maxmemory)
        memory.update(reserve_bytes=reserve, admits_new_work=used <= maxmemory - reserve)
        if used > maxmemory - reserve:
            problems.append(
                f"Redis uses {used / 2**20:.1f} MiB of its {maxmemory / 2**20:.1f} MiB: new work is refused (503) "
                "until memory frees"
            )
    try:
        conn.set(HEALTH_PROBE_KEY, "1", ex=30)
        memory["writable"] = True
    except redis.exceptions.OutOfMemoryError:
        memory["writable"] = False
        problems.append(
            "Redis refuses writes (full): workers cannot register, heart-beat or record their jobs"
        )
    return memory, problems


@router.get("/health", response_model=HealthPublic, summary="Service health", responses={503: UNAVAILABLE})
def read_health(conn: RedisDep, settings: SettingsDep) -> HealthPublic:
    t0 = time.perf_counter()
    conn.ping()  # raises when Redis is down -> 503 problem+json with Retry-After
    ping_ms = 1000 * (time.perf_counter() - t0)
    queue = queue_for(conn, settings)
    registries = {
        "started": queue.started_job_registry,
        "deferred": queue.deferred_job_registry,  # warm-started study points waiting for their seed
        "scheduled": queue.scheduled_job_registry,
        "failed": queue.failed_job_registry,
        "finished": queue.finished_job_registry,
        "canceled": queue.canceled_job_registry,
    }
    pipe = conn.pipeline(transaction=False)
    pipe.llen(queue.key)
    for reg in registries.values():
        pipe.zcard(reg.key)
    counts = [int(x) for x in pipe.execute()]
    states = dict(zip(registries, counts[1:], strict=True))
    workers = workers_seen(conn, settings.queue_name, settings)
    memory, problems = memory_and_writes(conn)
    waiting = counts[0] + states["deferred"] + states["scheduled"]
    if workers["live"] == 0 and workers["stale"] > 0 and waiting > 0:
        problems.append(
            f"{waiting} jobs wait and no worker heart-beats ({workers['stale']} registered but silent)"
        )
    return HealthPublic(
        status="degraded" if problems else "ok",
        problems=problems,
        redis={"reachable": True, "ping_ms": round(ping_ms, 3), **memory},
        queue={
            "name": settings.queue_name,
            "length": counts[0],
            "queued": counts[0],
            **states,
            "waiting": waiting,
        },
        workers=workers,
        limits={
            "max_queued_jobs": settings.max_queued_jobs,
            "client_max_queued_jobs": settings.client_max_queued_jobs,
            "rate_limit_per_min": settings.rate_limit_per_min,
            "sse_max_per_client": settings.sse_max_per_client,
            "sse_max_total": settings.sse_max_total,
        },
        model_version=MODEL_VERSION,
    )
