"""Access: optional API keys (X-API-Key) for the REST API, a per-client rate limit on submissions, safe headers.

- STS_API_KEYS (comma-separated): when set, every /api/v1 route except /health needs one of the keys in the
  `X-API-Key` header; otherwise 401 problem+json. The pages and static files stay public (they hold no data; the
  browser sends the key with its API calls). Keys are compared in constant time.
- STS_RATE_LIMIT_PER_MIN: submissions that are not cache hits, per client (its API key if it sent one, else its
  address) per minute, counted in Redis (fixed one-minute window, INCR + EXPIRE in one MULTI) so every API
  process shares the count; over the limit: 429 problem+json with Retry-After (seconds to the window's end).
"""

from __future__ import annotations

import hashlib
import hmac
import time
from typing import cast

from fastapi import Request
from redis import Redis
from rq import Queue
from rq.job import Job
from rq.serializers import JSONSerializer
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app.config import Settings, get_settings
from app.errors import Problem

API_KEY_HEADER = "X-API-Key"
SECURITY_SCHEME = {
    "type": "apiKey",
    "in": "header",
    "name": API_KEY_HEADER,
    "description": "one of the keys in STS_API_KEYS",
}


def _key_ok(given: str, keys: frozenset[str]) -> bool:
    ok = False
    for key in keys:  # no early exit: the time taken does not tell which key (or how much of one) matched
        ok |= hmac.compare_digest(given.encode(), key.encode())
    return ok


def require_api_key(request: Request) -> None:
    """Dependency of the protected routers: 401 unless X-API-Key is one of STS_API_KEYS (when set)."""
    keys = get_settings().api_key_set
    if not keys:
        return
    given = request.headers.get(API_KEY_HEADER)
    if given is None or not _key_ok(given, keys):
        raise Problem(
            401,
            "API key required" if given is None else "Invalid API key",
            f"send a valid key in the {API_KEY_HEADER} header",
            slug="unauthorized",
            headers={"WWW-Authenticate": f'ApiKey header="{API_KEY_HEADER}"'},
        )


def client_id(request: Request) -> str:
    """Who a request is, for rate limits, caps and labels: its API key (hashed; never stored as is) when that key
    is one of STS_API_KEYS, else the client's address. A key the service does not know is not an identity: with no
    keys configured, a client rotating X-API-Key values is still one client (its address)."""
    key = request.headers.get(API_KEY_HEADER)
    keys = get_settings().api_key_set
    if key and keys and _key_ok(key, keys):
        return "key:" + hashlib.sha256(key.encode()).hexdigest()[:24]
    host = request.client.host if request.client is not None else "unknown"
    return "ip:" + host


def rate_limit_key(client: str, window: int) -> str:
    return f"sts:ratelimit:{client}:{window}"


def pending_key(client: str) -> str:
    """The jobs this client's admitted work created and that have not ended (a sorted set: id -> admitted at)."""
    return f"sts:pending:{client}"


def _window(now: float) -> tuple[int, int]:
    window = int(now // 60)
    return window, max(1, int((window + 1) * 60 - now + 0.999))


def check_rate_limit(
    conn: Redis, client: str, settings: Settings, now: float | None = None, cost: int = 1
) -> None:
    """Count `cost` submissions for `client`; 429 with Retry-After when over STS_RATE_LIMIT_PER_MIN (0 = no
    limit). A refused request is not counted (all or nothing: a study is charged its points at once or not)."""
    limit = settings.rate_limit_per_min
    if limit <= 0 or cost <= 0:
        return
    now = time.time() if now is None else now
    window, retry_after = _window(now)
    key = rate_limit_key(client, window)
    pipe = conn.pipeline(transaction=True)
    pipe.incrby(key, cost)
    pipe.expire(key, 61)
    count = int(cast("list[int]", pipe.execute())[0])
    if count > limit:
        conn.decrby(key, cost)
        raise Problem(
            429,
            "Too many submissions",
            f"at most {limit} new solves per minute per client; this request needs {cost}; retry in "
            f"{retry_after} s (cache hits and GET requests are not limited)",
            slug="rate-limited",
            headers={"Retry-After": str(retry_after)},
        )


_ENDED = {b"finished", b"failed", b"stopped", b"canceled"}


def _prune_pending(conn: Redis, client: str) -> None:
    """Drop from the client's pending set every job that has ended (or whose record is gone)."""
    key = pending_key(client)
    members = cast("list[bytes]", conn.zrange(key, 0, -1))
    if not members:
        return
    pipe = conn.pipeline(transaction=False)
    for m in members:
        pipe.hget(Job.key_for(m.decode()), "status")
    statuses = cast("list[bytes | None]", pipe.execute())
    done = [m for m, st in zip(members, statuses, strict=True) if st is None or st in _ENDED]
    if done:
        conn.zrem(key, *done)


def backlog(conn: Redis, settings: Settings) -> int:
    """Jobs waiting to run: the queue and RQ's deferred (waiting for a seed) and scheduled registries."""
    q = Queue(settings.queue_name, connection=conn, serializer=JSONSerializer)
    pipe = conn.pipeline(transaction=False)
    pipe.llen(q.key)
    pipe.zcard(q.deferred_job_registry.key)
    pipe.zcard(q.scheduled_job_registry.key)
    queued, deferred, scheduled = (int(x) for x in cast("list[int]", pipe.execute()))
    return queued + deferred + scheduled


def admit(conn: Redis, client: str, settings: Settings, ids: list[str], now: float | None = None) -> None:
    """Admit work that creates the jobs `ids` for `client`, all or nothing, before anything is queued:

    - 503 with Retry-After when the whole service's backlog (queued, deferred, scheduled) would pass
      STS_MAX_QUEUED_JOBS;
    - 429 with Retry-After when the client's rate (STS_RATE_LIMIT_PER_MIN, counted per job) or its own jobs not
      yet ended (STS_CLIENT_MAX_QUEUED_JOBS) would pass their limits.

    A refusal leaves no trace (nothing counted, nothing reserved)."""
    n = len(ids)
    if n == 0:
        return
    retry = settings.unavailable_retry_after_s
    cap_all = settings.max_queued_jobs
    if cap_all > 0:
        waiting = backlog(conn, settings)
        if waiting + n > cap_all:
            raise Problem(
                503,
                "Service busy",
                f"the service has {waiting} solves waiting (at most {cap_all}); this request adds {n}; "
                f"retry in {retry} s",
                slug="busy",
                headers={"Retry-After": str(retry)},
            )
    check_rate_limit(conn, client, settings, now=now, cost=n)
    cap = settings.client_max_queued_jobs
    if cap <= 0:
        return
    _prune_pending(conn, client)
    key = pending_key(client)
    stamp = time.time() if now is None else now
    pipe = conn.pipeline(transaction=True)
    pipe.zadd(key, dict.fromkeys(ids, stamp))
    pipe.zcard(key)
    pipe.expire(key, settings.job_timeout_s * 4)
    count = int(cast("list[int]", pipe.execute())[1])
    if count > cap:
        conn.zrem(key, *ids)
        limit = settings.rate_limit_per_min
        if limit > 0:  # give the rate back: the request was refused whole
            conn.decrby(rate_limit_key(client, _window(stamp)[0]), n)
        mine = count - n
        raise Problem(
            429,
            "Too much queued work",
            f"this client has {mine} solves queued or running (at most {cap}); this request adds {n}; "
            f"retry when some have finished (in {retry} s or later)",
            slug="queue-cap",
            headers={"Retry-After": str(retry)},
        )


class SecurityHeadersMiddleware:
    """`X-Content-Type-Options: nosniff` on every response: a JSON body (labels in it) is never sniffed as HTML."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return

        async def send_with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                headers = list(message.get("headers", []))
                names = {name.lower() for name, _ in headers}
                if b"x-content-type-options" not in names:
                    headers.append((b"x-content-type-options", b"nosniff"))
                message["headers"] = headers
            await send(message)

        await self.app(scope, receive, send_with_headers)
