"""/health: Redis reachable, queue length, live workers."""

from __future__ import annotations

import time

from fastapi import APIRouter
from rq import Worker

from app.api.responses import UNAVAILABLE
from app.deps import RedisDep, SettingsDep
from app.schemas import HealthPublic
from app.solves import queue_for
from solver.version import MODEL_VERSION

router = APIRouter(tags=["health"])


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
    workers = Worker.count(connection=conn, queue=queue)
    return HealthPublic(
        status="ok",
        redis={"reachable": True, "ping_ms": round(ping_ms, 3)},
        queue={
            "name": settings.queue_name,
            "length": counts[0],
            "queued": counts[0],
            **states,
            "waiting": counts[0] + states["deferred"] + states["scheduled"],
        },
        workers={"live": workers},
        limits={
            "max_queued_jobs": settings.max_queued_jobs,
            "client_max_queued_jobs": settings.client_max_queued_jobs,
            "rate_limit_per_min": settings.rate_limit_per_min,
        },
        model_version=MODEL_VERSION,
    )
