"""Caps on Server-Sent Event streams open at once (issue 25): each stream polls Redis every STS_SSE_POLL_INTERVAL_S
for as long as STS_SSE_MAX_DURATION_S, so 45 streams raised the API's CPU from 2 % to 20 %. A stream holds a lease
in two sorted sets (member: the stream's token, score: when its lease lapses): `sts:streams` for the whole service
(STS_SSE_MAX_TOTAL, 503) and `sts:streams:{client}` (STS_SSE_MAX_PER_CLIENT, 429), both with Retry-After. The count
and the lease are one Redis script, so API processes share the caps; a stream renews its lease while it runs and
gives it back when it ends, and the lease of an API process that died lapses by itself."""

from __future__ import annotations

import secrets
from typing import cast

from redis import Redis

from app.config import Settings
from app.errors import Problem
from worker import store

STREAMS_KEY = f"{store.PREFIX}:streams"
LEASE_S = (
    30  # a stream renews its lease every RENEW_S; an API process that died frees its streams within this
)
RENEW_S = 10


def client_streams_key(client: str) -> str:
    return f"{STREAMS_KEY}:{client}"


# KEYS: all streams, the client's. ARGV: per-client cap, total cap, lease (s), token.
# Answers {0} when opened, {1, the client's} (client cap), {2, all} (total cap); a refusal changes nothing.
_OPEN_LUA = """
local t = redis.call('TIME')
local now = tonumber(t[1]) + tonumber(t[2]) / 1e6
redis.call('ZREMRANGEBYSCORE', KEYS[1], '-inf', now)
redis.call('ZREMRANGEBYSCORE', KEYS[2], '-inf', now)
local mine, all = redis.call('ZCARD', KEYS[2]), redis.call('ZCARD', KEYS[1])
if mine >= tonumber(ARGV[1]) then return {1, mine} end
if all >= tonumber(ARGV[2]) then return {2, all} end
local lease = tonumber(ARGV[3])
redis.call('ZADD', KEYS[1], now + lease, ARGV[4])
redis.call('ZADD', KEYS[2], now + lease, ARGV[4])
redis.call('EXPIRE', KEYS[1], 2 * lease)
redis.call('EXPIRE', KEYS[2], 2 * lease)
return {0}
"""
_RENEW_LUA = """
local t = redis.call('TIME')
local until_s = tonumber(t[1]) + tonumber(ARGV[1])
for _, k in ipairs(KEYS) do
  redis.call('ZADD', k, 'XX', until_s, ARGV[2])
  redis.call('EXPIRE', k, 2 * tonumber(ARGV[1]))
end
return 0
"""


class StreamLease:
    """One open stream's place under the caps: `renew()` while it runs, `close()` when it ends."""

    def __init__(self, conn: Redis, client: str, token: str) -> None:
        self.conn, self.keys, self.token = conn, [STREAMS_KEY, client_streams_key(client)], token

    def renew(self) -> None:
        self.conn.register_script(_RENEW_LUA)(keys=self.keys, args=[LEASE_S, self.token])

    def close(self) -> None:
        pipe = self.conn.pipeline(transaction=False)
        for key in self.keys:
            pipe.zrem(key, self.token)
        pipe.execute()


def open_stream(conn: Redis, client: str, settings: Settings) -> StreamLease:
    """A lease for one more stream of `client`, or 429 (its own cap) / 503 (the service's), with Retry-After."""
    token = secrets.token_hex(8)
    script = conn.register_script(_OPEN_LUA)
    args: list[int | str] = [settings.sse_max_per_client, settings.sse_max_total, LEASE_S, token]
    code, *found = (
        int(x) for x in cast("list[int]", script(keys=[STREAMS_KEY, client_streams_key(client)], args=args))
    )
    if code == 0:
        return StreamLease(conn, client, token)
    retry = settings.unavailable_retry_after_s
    if code == 1:
        raise Problem(
            429,
            "Too many event streams",
            f"this client has {found[0]} event streams open (at most {settings.sse_max_per_client}, "
            f"STS_SSE_MAX_PER_CLIENT); close one, or poll GET /solves/{{id}}; retry in {retry} s",
            slug="stream-cap",
            headers={"Retry-After": str(retry)},
            open_streams=found[0],
            max_streams=settings.sse_max_per_client,
        )
    raise Problem(
        503,
        "Service busy",
        f"the service has {found[0]} event streams open (at most {settings.sse_max_total}, STS_SSE_MAX_TOTAL); "
        f"poll GET /solves/{{id}} meanwhile; retry in {retry} s",
        slug="stream-cap-total",
        headers={"Retry-After": str(retry)},
        open_streams=found[0],
        max_streams=settings.sse_max_total,
    )
