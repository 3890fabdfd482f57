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
def health(conn: RedisDep, settings: SettingsDep) -> HealthPublic:
    t0 = time.perf_counter()
    conn.ping()  # raises when Redis is down -> 503 problem+json with Retry-After
    ping_ms = 1000 * (time.perf_counter() - t0)
    queue = queue_for(conn, settings)
    workers = Worker.count(connection=conn, queue=queue)
    return HealthPublic(
        status="ok",
        redis={"reachable": True, "ping_ms": round(ping_ms, 3)},
        queue={
            "name": settings.queue_name,
            "length": queue.count,
            "started": queue.started_job_registry.count,
        },
        workers={"live": workers},
        model_version=MODEL_VERSION,
    )
