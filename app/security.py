"""Access: optional API keys (X-API-Key) for the REST API, a per-client rate limit on submissions, safe headers.

- STS_API_KEYS (comma-separated): when set, every /api/v1 route except /health needs one of the keys in the
  `X-API-Key` header; otherwise 401 problem+json. The pages and static files stay public (they hold no data; the
  browser sends the key with its API calls). Keys are compared in constant time.
- Admission (`admit`) of every request that creates jobs, in one Redis script so that concurrent requests and API
  processes cannot overshoot a limit: STS_RATE_LIMIT_PER_MIN, jobs per client (its configured API key, else its
  address) per minute (fixed one-minute window; 429 with Retry-After, seconds to the window's end);
  STS_CLIENT_MAX_QUEUED_JOBS, its jobs not yet ended (429); STS_MAX_QUEUED_JOBS, the service's backlog (503).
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
from worker import store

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


# Every check and every count of an admission in one script, so that Redis runs it alone: no two requests can both
# see room for their jobs and then both add them (they overshot the global cap by about their own number).
# KEYS: the queue, its deferred and scheduled registries, the reservations (store.ADMITTING_KEY), the client's rate
# window and pending set. ARGV: rate limit, client cap, global cap, reservation hold (s), pending-set TTL (s), RQ's
# job key prefix, the memory reserve's least bytes and fraction (worker.store.memory_reserve_bytes), then the job
# ids. Answers {0} when admitted, else {1, waiting} (global cap), {2, used} (rate), {3, the client's jobs not
# ended} (client cap), {4, used bytes, maxmemory} (Redis within its reserve); a refusal changes nothing.
_ADMIT_LUA = """
local rate, cap, cap_all = tonumber(ARGV[1]), tonumber(ARGV[2]), tonumber(ARGV[3])
local hold_s, pending_ttl_s, job_prefix = tonumber(ARGV[4]), tonumber(ARGV[5]), ARGV[6]
local reserve_min, reserve_fraction = tonumber(ARGV[7]), tonumber(ARGV[8])
-- n jobs (the backlog counts jobs), u units (the rate and the client's cap count solves: a job that may make w
-- solves comes as its id and the units id#2 .. id#w)
local n, first = tonumber(ARGV[9]), 10
local u = #ARGV - 9
local t = redis.call('TIME')
local now = tonumber(t[1]) + tonumber(t[2]) / 1e6
-- memory: what is admitted cannot be evicted, so new work stops while Redis is within its reserve of maxmemory
-- (the workers' own writes need that room; a Redis that refuses them finishes nothing)
local info = redis.call('INFO', 'memory')
local used = tonumber(string.match(info, 'used_memory:(%d+)'))
local maxmemory = tonumber(string.match(info, 'maxmemory:(%d+)'))
if used and maxmemory and maxmemory > 0 then
  local reserve = math.max(math.floor(maxmemory / reserve_fraction), reserve_min)
  if used > maxmemory - reserve then return {4, used, maxmemory} end
end
-- a request that died between admission and enqueue: its reservation lapses
redis.call('ZREMRANGEBYSCORE', KEYS[4], '-inf', now)
if cap_all > 0 then
  local waiting = redis.call('LLEN', KEYS[1]) + redis.call('ZCARD', KEYS[2]) + redis.call('ZCARD', KEYS[3])
    + redis.call('ZCARD', KEYS[4])
  if waiting + n > cap_all then return {1, waiting} end
end
if rate > 0 then
  local used = tonumber(redis.call('GET', KEYS[5]) or '0')
  if used + u > rate then return {2, used} end
end
if cap > 0 then
  local ended = {finished = true, failed = true, stopped = true, canceled = true}
  for _, m in ipairs(redis.call('ZRANGE', KEYS[6], 0, -1)) do
    -- a reserved id has no job yet (or an old ended one): it is being queued, not ended
    local jid = string.match(m, '^[^#]+')
    if not redis.call('ZSCORE', KEYS[4], jid) then
      local st = redis.call('HGET', job_prefix .. jid, 'status')
      if (not st) or ended[st] then redis.call('ZREM', KEYS[6], m) end
    end
  end
  local mine, new = redis.call('ZCARD', KEYS[6]), 0
  for i = first, #ARGV do
    if not redis.call('ZSCORE', KEYS[6], ARGV[i]) then new = new + 1 end
  end
  if mine + new > cap then return {3, mine} end
  for i = first, #ARGV do redis.call('ZADD', KEYS[6], now, ARGV[i]) end
  redis.call('EXPIRE', KEYS[6], pending_ttl_s)
end
if rate > 0 then
  redis.call('INCRBY', KEYS[5], u)
  redis.call('EXPIRE', KEYS[5], 61)
end
for i = first, #ARGV do
  if not string.find(ARGV[i], '#', 1, true) then redis.call('ZADD', KEYS[4], now + hold_s, ARGV[i]) end
end
return {0}
"""
# How long an admitted job may take to be queued before its reservation lapses (a request that died meanwhile).
ADMISSION_HOLD_S = 60


class Admission:
    """Admitted jobs, counted in the global backlog as reserved until they are queued (then RQ's queue and
    registries count them). `with admit(...): <enqueue>` releases the reservation on leaving, queued or not."""

    def __init__(self, conn: Redis, ids: list[str]) -> None:
        self.conn, self.ids = conn, ids

    def __enter__(self) -> Admission:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()

    def release(self) -> None:
        if self.ids:
            # Queued jobs count in the queue, deferred or scheduled registry from now on, and jobs that failed to
            # be queued never will; either way the reservation goes (or lapses after ADMISSION_HOLD_S).
            self.conn.zrem(store.ADMITTING_KEY, *self.ids)
            self.ids = []


def admit(
    conn: Redis,
    client: str,
    settings: Settings,
    ids: list[str],
    now: float | None = None,
    weights: dict[str, int] | None = None,
) -> Admission:
    """Admit work that creates the jobs `ids` for `client`, all or nothing, in one step (a Redis script), before
    anything is queued:

    - 503 with Retry-After when the whole service's backlog (queued, deferred, scheduled, and admitted jobs not yet
      queued) would pass STS_MAX_QUEUED_JOBS;
    - 429 with Retry-After when the client's rate (STS_RATE_LIMIT_PER_MIN, counted per job) or its own jobs not
      yet ended (STS_CLIENT_MAX_QUEUED_JOBS) would pass their limits.

    `weights`: the solves a job may make (a capability question's probes), each counted by the rate and the
    client's cap (the backlog counts jobs); clipped to those limits, so that a heavy job is admitted alone.

    A refusal leaves no trace (nothing counted, nothing reserved). The answer holds the jobs' reservation: queue
    them inside `with admit(...):`."""
    ids = list(dict.fromkeys(ids))
    if not ids:
        return Admission(conn, [])
    ceiling = min(
        [x for x in (settings.rate_limit_per_min, settings.client_max_queued_jobs) if x > 0] or [10**6]
    )
    units: list[str] = []
    for jid in ids:
        w = max(1, min((weights or {}).get(jid, 1), ceiling))
        units += [jid, *(f"{jid}#{k}" for k in range(2, w + 1))]
    n = len(units)
    stamp = time.time() if now is None else now
    window, retry_rate = _window(stamp)
    q = Queue(settings.queue_name, connection=conn, serializer=JSONSerializer)
    script = conn.register_script(_ADMIT_LUA)
    keys = [
        q.key,
        q.deferred_job_registry.key,
        q.scheduled_job_registry.key,
        store.ADMITTING_KEY,
        rate_limit_key(client, window),
        pending_key(client),
    ]
    limit, cap, cap_all = (
        settings.rate_limit_per_min,
        settings.client_max_queued_jobs,
        settings.max_queued_jobs,
    )
    hold: list[str | int] = [ADMISSION_HOLD_S, settings.job_timeout_s * 4, Job.redis_job_namespace_prefix]
    reserve = [store.RESERVE_MIN_BYTES, store.RESERVE_FRACTION]
    args = [limit, cap, cap_all, *hold, *reserve, len(ids), *units]
    code, *found = (int(x) for x in cast("list[int]", script(keys=keys, args=args)))
    if code == 0:
        return Admission(conn, ids)
    retry = settings.unavailable_retry_after_s
    if code == 4:
        used, maxmemory = found
        raise Problem(
            503,
            "Service unavailable",
            f"the queue and cache (Redis) are full: {used / 2**20:.1f} MiB used of {maxmemory / 2**20:.1f} MiB, "
            f"at most {(maxmemory - store.memory_reserve_bytes(maxmemory)) / 2**20:.1f} MiB before new work is "
            f"refused (the rest is kept for the running work); this request adds {len(ids)}; nothing was queued; retry "
            f"in {retry} s",
            slug="redis-full",
            headers={"Retry-After": str(retry)},
            used_bytes=used,
            maxmemory_bytes=maxmemory,
        )
    (found_n,) = found
    refusals = {
        1: (503, "Service busy", "busy", retry, f"the service has {found_n} solves waiting (at most {cap_all})"),
        2: (429, "Too many submissions", "rate-limited", retry_rate, f"at most {limit} new solves per minute per "
            f"client (cache hits and GET requests are not limited; a capability question counts the solves it may "
            f"make)"),
        3: (429, "Too much queued work", "queue-cap", retry, f"this client has {found_n} solves queued or running "
            f"(at most {cap}); some must finish first"),
    }  # fmt: skip
    status, title, slug, retry_after, why = refusals[code]
    raise Problem(
        status,
        title,
        f"{why}; this request adds {len(ids) if code == 1 else n}; retry in {retry_after} s",
        slug=slug,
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
