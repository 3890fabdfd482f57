"""The FastAPI application: settings, one Redis client, error handling, the routers. Nothing else lives here."""

from __future__ import annotations

import sys
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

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
