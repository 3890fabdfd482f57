"""The FastAPI application: settings, one Redis client, error handling, the routers. Nothing else lives here."""

from __future__ import annotations

import logging
import sys
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

import redis.exceptions
from fastapi import FastAPI
from redis import Redis

from app.api.router import api_router
from app.api.routes import docs, pages, study_pages
from app.config import get_settings
from app.errors import install_error_handlers
from app.limits import GIL_SWITCH_INTERVAL_S
from app.middleware import HeadAsGetMiddleware
from app.openapi import install_openapi, operation_id
from app.security import SecurityHeadersMiddleware
from solver.version import MODEL_VERSION
from worker import store


def warn_about_memory(conn: Redis, max_queued_jobs: int) -> str | None:
    """A warning when the Redis in use cannot hold the backlog cap below its reserve, or evicts what must not be
    evicted (`sts serve` refuses such a Redis of its own; one given by STS_REDIS_URL is only warned about)."""
    try:
        info = conn.info("memory")
    except redis.exceptions.RedisError:
        return None  # not reachable yet: /health says so
    maxmemory, policy = int(info.get("maxmemory", 0)), str(info.get("maxmemory_policy", ""))
    if policy.startswith("allkeys"):
        return (
            f"Redis' maxmemory-policy is {policy}: under memory pressure it may evict queued jobs and RQ's "
            "registries; use volatile-lru (docker-compose.yml, sts serve)"
        )
    need = store.min_maxmemory_bytes(max_queued_jobs)
    if maxmemory and max_queued_jobs and maxmemory < need:
        return (
            f"Redis' maxmemory ({maxmemory / 2**20:.1f} MiB) is below {need / 2**20:.1f} MiB, what "
            f"STS_MAX_QUEUED_JOBS = {max_queued_jobs} waiting jobs need with the workers' reserve: new work will be "
            "refused (503 redis-full) before the backlog cap is reached"
        )
    return None


@asynccontextmanager
async def lifespan(app: FastAPI) -> AsyncIterator[None]:
    s = get_settings()
    sys.setswitchinterval(GIL_SWITCH_INTERVAL_S)  # short requests get the GIL between figure builds' slices
    app.state.redis = Redis.from_url(
        store.with_password(s.redis_url, s.redis_password),
        socket_timeout=s.redis_timeout_s,
        socket_connect_timeout=s.redis_timeout_s,
        health_check_interval=10,
    )
    warning = warn_about_memory(app.state.redis, s.max_queued_jobs)
    if warning is not None:
        logging.getLogger("uvicorn.error").warning("STS Optimizer: %s", warning)
    yield
    app.state.redis.close()


app = FastAPI(
    title="STS Optimizer",
    version=MODEL_VERSION,
    description="Sit-to-stand optimal control as an API: submit a scenario, follow the solve, read the result. "
    "Errors are RFC 9457 application/problem+json.",
    lifespan=lifespan,
    docs_url=None,  # /docs and /redoc from local files: app/api/routes/docs.py
    redoc_url=None,
    generate_unique_id_function=operation_id,
)
install_error_handlers(app)
app.add_middleware(SecurityHeadersMiddleware)
app.add_middleware(HeadAsGetMiddleware)
install_openapi(app)
app.include_router(api_router)
app.include_router(docs.router)
app.include_router(pages.router)
app.include_router(study_pages.router)
