"""Labels belong to the submitter, not to the shared result.

A result is shared by everyone who asks the same scenario (its id leaves the label out), so the label is not stored
in it: the worker stores results without one, and each client's label for a solve or a study lives under
`sts:label:{client}:{kind}:{id}` (kind `solve` or `study`), written when that client submits. Every route that
shows a label shows the requesting client's (`app.security.client_id`: its configured API key, else its address),
or null. A result stored before this rule, with its first submitter's label (possibly one that cannot be encoded,
such as a lone surrogate), is served with the requester's label in its place: no stored label reaches a response.

Label keys expire after STS_RESULT_TTL_S and are volatile, so Redis may evict them under memory pressure like the
results they name.
"""

from __future__ import annotations

import json
from typing import Any, cast

from redis import Redis

from worker import store

SOLVE = "solve"
STUDY = "study"


def label_key(client: str, kind: str, item_id: str) -> str:
    return f"{store.PREFIX}:label:{client}:{kind}:{item_id}"


def remember(
    conn: Redis, client: str, kind: str, labels: dict[str, str | None], ttl_s: int, keep: bool = False
) -> None:
    """Set (or, for None, forget) this client's label of each id, in one round trip. `keep`: a label the client
    already gave an id stays (a study names its points only where the client has not named them itself)."""
    if not labels:
        return
    pipe = conn.pipeline(transaction=False)
    for item_id, label in labels.items():
        key = label_key(client, kind, item_id)
        if label is None:
            if not keep:
                pipe.delete(key)
        else:
            pipe.set(key, label.encode(), ex=ttl_s or None, nx=keep)
    pipe.execute()


def recall(conn: Redis, client: str, kind: str, ids: list[str]) -> list[str | None]:
    """This client's label of each id (None where it gave none)."""
    if not ids:
        return []
    raw = cast("list[bytes | None]", conn.mget([label_key(client, kind, i) for i in ids]))
    return [None if v is None else v.decode("utf-8", "replace") for v in raw]


def recall_one(conn: Redis, client: str, kind: str, item_id: str) -> str | None:
    return recall(conn, client, kind, [item_id])[0]


def with_label(raw: bytes, label: str | None) -> bytes:
    """The stored result JSON with `label` set to the requester's.

    Results stored under this rule have no label key: the label is appended without parsing the result (the
    cache-hit fast path). An older result still has its first submitter's label: parsed and replaced."""
    head = raw.rstrip()
    if b'"label"' not in head and head.endswith(b"}") and head != b"{}":
        return head[:-1] + b',"label":' + json.dumps(label).encode() + b"}"
    data = json.loads(raw)
    data["label"] = label
    return store.dumps(data).encode()


def labelled(result: dict[str, Any], label: str | None) -> dict[str, Any]:
    """A parsed result with the requester's label in place of whatever was stored."""
    result["label"] = label
    return result
