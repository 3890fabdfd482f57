"""Dependencies as Annotated aliases: SettingsDep, RedisDep, ClientDep, SolveIdPath."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Path, Request
from redis import Redis

from app.config import Settings, get_settings
from app.security import client_id


def get_redis(request: Request) -> Redis:
    # One client (and connection pool) per app; redis-py drops a broken connection and dials again on the next
    # command, so the API recovers by itself when Redis comes back.
    return request.app.state.redis


SettingsDep = Annotated[Settings, Depends(get_settings)]
RedisDep = Annotated[Redis, Depends(get_redis)]
# Who is asking (app.security.client_id): what rate limits, caps and labels are kept per.
ClientDep = Annotated[str, Depends(client_id)]
SolveIdPath = Annotated[
    str,
    Path(
        description="the solve id (= the scenario's cache key, 64 hex digits)",
        examples=["64ccc1d279fa081491a908b93330e71c53d8333b2a797ef9ccf9e44d6eb5a3f1"],
    ),
]
