"""The Redis layout shared by the API and the workers: key names and JSON reads/writes. Only JSON crosses Redis.

This module imports nothing but redis and the standard library, so the web process may use it.

| key                     | holds                                               | lifetime                       |
|-------------------------|-----------------------------------------------------|--------------------------------|
| `sts:result:{id}`       | the finished result JSON (no label: app/labels.py)   | STS_RESULT_TTL_S (the cache)   |
| `sts:seed:{id}`         | a finished solve's optimum (primal, dual): a study seed   | as the result                  |
| `sts:failure:{id}`      | {kind, message, solver_status} of a failed solve     | failure TTL; cleared on resubmit |
| `sts:progress:{id}`     | the latest IPOPT progress {iteration, objective, ...}| progress TTL                   |
| `sts:runs:{id}`         | number of solves of id started (observability)       | 7 days after the last start    |
| `sts:enqueue:{id}`      | a short lock while a seeded study point's job is created | seconds                    |
| `sts:resubmit:{id}`     | a short lock while a failed id is deleted and requeued | seconds                      |
| `sts:label:{client}:{kind}:{id}` | a client's label of a solve or study      | STS_RESULT_TTL_S               |
| `sts:pending:{client}`  | jobs a client's work created, not yet ended (cap)    | 4 x job timeout                |
| `sts:ratelimit:{client}:{minute}` | solves admitted in that minute         | 61 s                           |
| `sts:admitting`         | jobs admitted, not yet queued (id -> lapses at) | none (never evicted); members 60 s |
| `sts:study:{id}`        | a study's record (a client's handle)                 | none while held, then result TTL |
| `sts:capability:{id}`   | a capability question's definition (a handle)        | none while held, then result TTL |
| `sts:handles`           | handles held while their work runs (key -> backstop) | none (never evicted)           |
| `sts:long-running`      | long jobs running (id -> lease lapses at)            | none; members a 90 s lease     |
| `sts:long-running:owners` | hash: a running long job's id -> its client        | none; fields go with the lease |
| RQ's own keys           | queue `rq:queue:{QUEUE_NAME}`, job `rq:job:{id}`     | RQ's result/failure TTLs       |
"""

from __future__ import annotations

import hashlib
import json
from typing import Any, cast
from urllib.parse import quote, urlsplit, urlunsplit

from redis import Redis

PREFIX = "sts"
DEFAULT_REDIS_URL = "redis://127.0.0.1:6379/0"  # STS_REDIS_URL overrides it (API and workers alike)
QUEUE_NAME = "sts-solves"
TASK = "worker.tasks.run_solve"  # the API enqueues by this dotted name; it never imports the task
SENSITIVITY_TASK = "worker.sensitivity.run_sensitivity"


RUNS_KEY = f"{PREFIX}:runs"
# Long jobs running (worker.runner.LONG_TASKS): job id -> its lease lapses at (epoch s), and job id -> the client
# whose request made it (the job's meta JOB_CLIENT_META). No TTL: never evicted.
LONG_RUNNING_KEY = f"{PREFIX}:long-running"
LONG_OWNERS_KEY = f"{PREFIX}:long-running:owners"
JOB_CLIENT_META = "client"
# Jobs admitted by the API and not yet queued (app/security.py admit): the global backlog cap counts them with the
# queue and RQ's registries. No TTL, so that volatile-lru never evicts a reservation; each member lapses by its score.
ADMITTING_KEY = f"{PREFIX}:admitting"
# How long a result (and its seed, labels and study records) is kept: 30 days. Results are a cache that can be
# rebuilt (the same scenario solves to the same answer), so they carry a TTL and Redis (maxmemory-policy
# volatile-lru) may evict them earlier under memory pressure; the queue and queued jobs carry none and are never
# evicted. STS_RESULT_TTL_S (API and workers) overrides it.
RESULT_TTL_S = 30 * 86400

# Memory (issue 25). What cannot be evicted (the queue, RQ's job records and registries: no TTL) must fit under
# maxmemory with room to spare, or a full Redis refuses the workers' own writes (registration, heartbeats, a job's
# start and end) and nothing finishes again. So the API admits new work only while Redis uses less than maxmemory
# minus a reserve (a tenth, at least 2 MiB: what the workers and the results in flight write), and `sts serve`
# refuses a maxmemory too small for STS_MAX_QUEUED_JOBS waiting jobs. A waiting job holds about 8.6 kB (its RQ
# hash with the scenario, its queue entry, its reservation and pending entry, the client's label; measured with
# 100-node scenarios): counted as 12 KiB. Redis itself, the registries and the workers' records: 8 MiB.
MAX_QUEUED_JOBS = 2000  # STS_MAX_QUEUED_JOBS' default (app/config.py, worker/settings.py)
JOB_BYTES = 12 * 1024
REDIS_BASE_BYTES = 8 * 1024 * 1024
RESERVE_MIN_BYTES = 2 * 1024 * 1024
RESERVE_FRACTION = 10  # the reserve is maxmemory / 10, at least RESERVE_MIN_BYTES


def memory_reserve_bytes(maxmemory: int) -> int:
    """The memory kept free for the workers: admission stops when Redis uses more than maxmemory minus this."""
    return max(maxmemory // RESERVE_FRACTION, RESERVE_MIN_BYTES)


def min_maxmemory_bytes(max_queued_jobs: int) -> int:
    """The smallest maxmemory that holds `max_queued_jobs` waiting jobs below the reserve (2000: 35 MiB)."""
    need = REDIS_BASE_BYTES + max_queued_jobs * JOB_BYTES
    return max(-(-need * RESERVE_FRACTION // (RESERVE_FRACTION - 1)), need + RESERVE_MIN_BYTES)


_UNITS = {"": 1, "b": 1, "k": 1000, "kb": 1024, "m": 1000**2, "mb": 1024**2, "g": 1000**3, "gb": 1024**3}


def memory_bytes(text: str) -> int:
    """Redis' memory notation ("1gb", "3mb", "500k", "1048576") in bytes; ValueError if it is none."""
    t = text.strip().lower()
    digits = t.rstrip("kmgb")
    unit = t[len(digits) :]
    if not digits.isdigit() or unit not in _UNITS:
        raise ValueError(f"{text!r} is not a Redis memory size (e.g. 1gb, 512mb, 0)")
    return int(digits) * _UNITS[unit]


def with_password(url: str, password: str | None) -> str:
    """`url` with Redis AUTH `password` (STS_REDIS_PASSWORD) added, unless empty or the URL already has one."""
    if not password:
        return url
    parts = urlsplit(url)
    if parts.password or "@" in parts.netloc:
        return url
    return urlunsplit(parts._replace(netloc=f":{quote(password, safe='')}@{parts.netloc}"))


def redacted(url: str) -> str:
    """`url` fit for a log line: any password replaced by ***."""
    parts = urlsplit(url)
    if parts.password is None:
        return url
    host = parts.netloc.rsplit("@", 1)[1]
    user = parts.username or ""
    return urlunsplit(parts._replace(netloc=f"{user}:***@{host}"))


def result_key(scenario_id: str) -> str:
    return f"{PREFIX}:result:{scenario_id}"


def seed_key(solve_id: str) -> str:
    return f"{PREFIX}:seed:{solve_id}"


def seeded_solve_id(scenario_id: str, seed_id: str) -> str:
    """The id of `scenario_id` solved warm-started from the finished solve `seed_id`.

    A seeded optimum can lie in another basin than the full strategy's, so it is cached under an id naming its
    seed: the plain scenario id always means the full strategy's answer."""
    return hashlib.sha256(f"{scenario_id}:seeded-from:{seed_id}".encode()).hexdigest()


def sensitivity_key(scenario_id: str) -> str:
    return f"{PREFIX}:sensitivity:{scenario_id}"


def sensitivity_job_id(scenario_id: str) -> str:
    return f"{scenario_id}-sensitivity"


def failure_key(scenario_id: str) -> str:
    return f"{PREFIX}:failure:{scenario_id}"


def progress_key(scenario_id: str) -> str:
    return f"{PREFIX}:progress:{scenario_id}"


def enqueue_lock_key(solve_id: str) -> str:
    return f"{PREFIX}:enqueue:{solve_id}"


def resubmit_lock_key(scenario_id: str) -> str:
    return f"{PREFIX}:resubmit:{scenario_id}"


def dumps(obj: Any) -> str:
    return json.dumps(obj, allow_nan=False, separators=(",", ":"))


def write_result(conn: Redis, scenario_id: str, result_json: str, ttl_s: int | None = None) -> None:
    """Store the result and clear any stale failure, atomically."""
    pipe = conn.pipeline(transaction=True)
    pipe.set(result_key(scenario_id), result_json, ex=ttl_s or None)
    pipe.delete(failure_key(scenario_id))
    pipe.execute()


def write_seed(conn: Redis, solve_id: str, seed_json: str, ttl_s: int | None = None) -> None:
    conn.set(seed_key(solve_id), seed_json, ex=ttl_s or None)


def read_seed(conn: Redis, solve_id: str) -> dict[str, Any] | None:
    raw = conn.get(seed_key(solve_id))
    return None if raw is None else json.loads(raw)


def read_result_and_progress(conn: Redis, scenario_id: str) -> tuple[bytes | None, dict[str, Any] | None]:
    """Both in one round trip (MGET): the result JSON unparsed, the last progress parsed."""
    # The connection is made without decode_responses, so Redis answers bytes (redis-py types it bytes | str).
    raw, prog = cast("list[bytes | None]", conn.mget(result_key(scenario_id), progress_key(scenario_id)))
    return raw, (None if prog is None else json.loads(prog))


RUNS_TTL_S = 7 * 86400  # a count lives this long after its last start


def runs_key(scenario_id: str) -> str:
    return f"{RUNS_KEY}:{scenario_id}"


def count_run(conn: Redis, scenario_id: str) -> int:
    """How many times a solve of this id has started (observability; dedupe tests): one counter per id,
    `sts:runs:{id}`, kept RUNS_TTL_S after its last start (the one hash sts:runs had no TTL and grew for ever)."""
    pipe = conn.pipeline(transaction=True)
    pipe.incr(runs_key(scenario_id))
    pipe.expire(runs_key(scenario_id), RUNS_TTL_S)
    return int(pipe.execute()[0])


def runs(conn: Redis, scenario_id: str) -> int:
    return int(conn.get(runs_key(scenario_id)) or 0)


def read_result_raw(conn: Redis, scenario_id: str) -> bytes | None:
    """The result JSON as stored (bytes), unparsed: the cache-hit path sends it on as it is."""
    return cast("bytes | None", conn.get(result_key(scenario_id)))


def write_failure(conn: Redis, scenario_id: str, failure: dict[str, Any], ttl_s: int | None) -> None:
    conn.set(failure_key(scenario_id), dumps(failure), ex=ttl_s or None)


def read_failure(conn: Redis, scenario_id: str) -> dict[str, Any] | None:
    raw = conn.get(failure_key(scenario_id))
    return None if raw is None else json.loads(raw)


def write_progress(conn: Redis, scenario_id: str, progress: dict[str, Any], ttl_s: int | None) -> None:
    conn.set(progress_key(scenario_id), dumps(progress), ex=ttl_s or None)


def clear_attempt(conn: Redis, scenario_id: str) -> None:
    """Forget a previous attempt's failure and progress (before a resubmission)."""
    conn.delete(failure_key(scenario_id), progress_key(scenario_id))


# Capability questions (issue 16): the API enqueues CAPABILITY_TASK under the question's id; the worker writes the
# probes so far (progress) and the answer under these keys. Each probe is an ordinary cached solve (result_key).
CAPABILITY_TASK = "worker.capability.run_capability"


def capability_key(capability_id: str) -> str:
    return f"{PREFIX}:capability:{capability_id}"


def capability_progress_key(capability_id: str) -> str:
    return f"{PREFIX}:capability:{capability_id}:progress"


def capability_result_key(capability_id: str) -> str:
    return f"{PREFIX}:capability:{capability_id}:result"


# Client handles (issue 25): a study's record and a capability question's definition are what a client's id
# names. Under volatile-lru a key with a TTL may be evicted at any time, and a handle evicted while its work ran
# answered 404 for work still going on. So a handle has no TTL while its work is queued or running (held: listed
# in HANDLES_KEY with the time it is released by at the latest, a backstop for work nobody looks at again), and
# gets its TTL when the work ends (released): from then on it is kept like a result, and like a result it may
# be evicted under memory pressure (posting the same study or question again gives it back under the same id).
HANDLES_KEY = f"{PREFIX}:handles"


def hold_handle(conn: Redis, key: str, until_s: float) -> None:
    """`key` is not evicted (no TTL) until it is released, at `until_s` (epoch seconds) at the latest."""
    pipe = conn.pipeline(transaction=True)
    pipe.persist(key)
    pipe.zadd(HANDLES_KEY, {key: until_s})
    pipe.execute()


def release_handle(conn: Redis, key: str, ttl_s: int) -> bool:
    """The work behind `key` has ended: it gets its TTL (0: none) and may be evicted like a result. True when it
    was held."""
    if conn.zscore(HANDLES_KEY, key) is None:
        return False
    pipe = conn.pipeline(transaction=True)
    if ttl_s:
        pipe.expire(key, ttl_s)
    pipe.zrem(HANDLES_KEY, key)
    pipe.execute()
    return True


def release_overdue_handles(conn: Redis, ttl_s: int, now_s: float, most: int = 100) -> int:
    """Release the handles whose backstop time has passed (their work ended unseen, or was lost)."""
    keys = cast("list[bytes]", conn.zrangebyscore(HANDLES_KEY, "-inf", now_s, start=0, num=most))
    for key in keys:
        release_handle(conn, key.decode(), ttl_s)
    return len(keys)
