"""The comparison's answer, built once per ordered set of solve ids (and labels) and kept in this process.

A finished result never changes for its id (the id hashes the scenario and the model version), so the figures of a
set of ids never change either, but for the labels, which are the requesting client's (app.labels): the key is the
ids with this client's labels of them, read in one MGET. Kept: the serialized JSON body, least recently used first
out, at most MAX_ENTRIES answers and MAX_BYTES in all. Concurrent requests for the same set build it once (one
lock per set). A hit still checks, in one Redis round trip, that every result is there: an expired result answers
as before (404/409 through app.solves), never from the cache.
"""

from __future__ import annotations

import json
import threading
from collections import OrderedDict
from collections.abc import Callable
from typing import Any

from redis import Redis

from app import labels, solves
from solver.result import Result
from worker import store

MAX_ENTRIES = 64
MAX_BYTES = 128 * 1024 * 1024


class FigureCache:
    def __init__(self, max_entries: int = MAX_ENTRIES, max_bytes: int = MAX_BYTES) -> None:
        self.max_entries, self.max_bytes = max_entries, max_bytes
        self._data: OrderedDict[tuple[str, ...], bytes] = OrderedDict()
        self._lock = threading.Lock()
        self._building: dict[tuple[str, ...], threading.Lock] = {}
        self.builds = 0

    def get(self, key: tuple[str, ...]) -> bytes | None:
        with self._lock:
            body = self._data.get(key)
            if body is not None:
                self._data.move_to_end(key)
            return body

    def put(self, key: tuple[str, ...], body: bytes) -> None:
        with self._lock:
            self._data[key] = body
            self._data.move_to_end(key)
            while len(self._data) > self.max_entries or (
                len(self._data) > 1 and sum(map(len, self._data.values())) > self.max_bytes
            ):
                self._data.popitem(last=False)

    def get_or_build(self, key: tuple[str, ...], build: Callable[[], bytes]) -> bytes:
        body = self.get(key)
        if body is not None:
            return body
        with self._lock:
            gate = self._building.setdefault(key, threading.Lock())
        with gate:
            body = self.get(key)
            if body is None:
                body = build()
                self.builds += 1
                self.put(key, body)
        with self._lock:
            self._building.pop(key, None)
        return body

    def clear(self) -> None:
        with self._lock:
            self._data.clear()


CACHE = FigureCache()


def _all_present(conn: Redis, ids: list[str]) -> bool:
    return int(conn.exists(*(store.result_key(i) for i in ids))) == len(ids)


def html_safe_json(obj: Any) -> bytes:
    """JSON with <, > and & as \\u escapes (outside strings they cannot occur): the same text once decoded, but the
    bytes never hold markup, even where a label's text does (the plain-words sentences carry labels as text)."""
    text = json.dumps(obj, allow_nan=False, separators=(",", ":"))
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026").encode()


def compare_body(
    conn: Redis, ids: list[str], client: str, build: Callable[[list[Result]], dict[str, Any]]
) -> bytes:
    """The JSON body of the comparison of `ids` (in this order) with `client`'s labels: cached when every result
    is still stored."""
    names = labels.recall(conn, client, labels.SOLVE, ids)
    key = (*ids, "\x00labels", *(json.dumps(n) for n in names))
    present = _all_present(conn, ids)
    cached = CACHE.get(key)
    if cached is not None and present:
        return cached

    def fresh() -> bytes:
        results = solves.finished_results(
            conn, ids, client
        )  # typed, each with this client's label (app.labels)
        return html_safe_json(build(results))

    if not present:
        return fresh()  # answers the 404/409 of the first missing or unfinished id
    return CACHE.get_or_build(key, fresh)
