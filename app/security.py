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
    """Who is rate limited: the API key (hashed; never stored as is) if one was sent, else the client address."""
    key = request.headers.get(API_KEY_HEADER)
    if key:
        return "key:" + hashlib.sha256(key.encode()).hexdigest()[:24]
    host = request.client.host if request.client is not None else "unknown"
    return "ip:" + host


def rate_limit_key(client: str, window: int) -> str:
    return f"sts:ratelimit:{client}:{window}"


def check_rate_limit(conn: Redis, client: str, settings: Settings, now: float | None = None) -> None:
    """Count one submission for `client`; 429 with Retry-After when over STS_RATE_LIMIT_PER_MIN (0 = no limit)."""
    limit = settings.rate_limit_per_min
    if limit <= 0:
        return
    now = time.time() if now is None else now
    window = int(now // 60)
    key = rate_limit_key(client, window)
    pipe = conn.pipeline(transaction=True)
    pipe.incr(key)
    pipe.expire(key, 61)
    count = int(cast("list[int]", pipe.execute())[0])
    if count > limit:
        retry_after = max(1, int((window + 1) * 60 - now + 0.999))
        raise Problem(
            429,
            "Too many submissions",
            f"at most {limit} new submissions per minute per client; retry in {retry_after} s "
            "(cache hits and GET requests are not limited)",
            slug="rate-limited",
            headers={"Retry-After": str(retry_after)},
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
