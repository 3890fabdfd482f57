"""GET /api/v1/compare against the real app, worker and Redis: the answer is built once per ordered set of ids and
kept (results never change for an id), yet a result that is gone answers 404 or 409, never from the cache."""

from __future__ import annotations

import json
from concurrent.futures import ThreadPoolExecutor

import httpx
import pytest

from tests.service.conftest import TEST_NODES
from tests.support.polling import wait_finished
from worker import store


@pytest.fixture(scope="module")
def three(api) -> list[str]:
    ids = []
    with api.client() as c:
        for h in (90, 95, 105):  # scenarios of their own (a label is the client's, not part of the id)
            r = c.post("/api/v1/solves", json={"num_nodes": TEST_NODES, "seat_height_pct": h, "label": f"cmp {h} %"})
            assert r.status_code in (200, 202), r.text
            ids.append(r.json()["id"])
        for sid in ids:
            assert wait_finished(c, sid)["status"] == "finished"
    return ids


def test_the_answer_is_cached_per_ordered_set_and_checked_against_redis(client, rconn, three):
    a, b, _ = three
    first = client.get("/api/v1/compare", params={"ids": f"{a},{b}"})
    assert first.status_code == 200, first.text
    assert first.json()["labels"] == ["cmp 90 %", "cmp 95 %"]
    raw = rconn.get(store.result_key(a))
    try:
        # the stored result changed behind the app's back (it never does): a cached answer does not notice...
        altered = json.loads(raw)
        altered["torque_Nm"]["knee"][1] = 12345.0
        store.write_result(rconn, a, json.dumps(altered))
        again = client.get("/api/v1/compare", params={"ids": f"{a},{b}"})
        assert again.status_code == 200 and again.content == first.content
        # ...while another order is another set, built afresh from Redis
        other = client.get("/api/v1/compare", params={"ids": f"{b},{a}"}).json()
        knee = [t["y"] for t in other["figures"]["torque_Nm"]["data"] if t.get("yaxis") == "y2" and t["name"] == "cmp 90 %"]
        assert knee[0][1] == 12345.0
        # and the client's new label of a solve is a new answer, not the cached one
        relabel = client.post("/api/v1/solves", json={"num_nodes": TEST_NODES, "seat_height_pct": 90, "label": "renamed"})
        assert relabel.status_code == 200, relabel.text
        renamed = client.get("/api/v1/compare", params={"ids": f"{a},{b}"})
        assert renamed.json()["labels"] == ["renamed", "cmp 95 %"]
        assert renamed.json()["summary"]["solves"][0]["label"] == "renamed"
        # a result that is gone is never answered from the cache
        rconn.delete(store.result_key(a))
        gone = client.get("/api/v1/compare", params={"ids": f"{a},{b}"})
        assert gone.status_code in (404, 409) and a in gone.json()["detail"]
    finally:
        store.write_result(rconn, a, raw.decode())
        client.post("/api/v1/solves", json={"num_nodes": TEST_NODES, "seat_height_pct": 90, "label": "cmp 90 %"})


def test_concurrent_requests_for_one_set_get_one_answer(api, three):
    ids = ",".join(reversed(three))

    def get(_: int) -> tuple[int, bytes]:
        with httpx.Client(base_url=api.base_url, timeout=60) as c:
            r = c.get("/api/v1/compare", params={"ids": ids})
            return r.status_code, r.content

    with ThreadPoolExecutor(12) as pool:
        answers = list(pool.map(get, range(12)))
    assert {code for code, _ in answers} == {200}
    assert len({body for _, body in answers}) == 1
    body = json.loads(answers[0][1])
    assert body["ids"] == list(reversed(three))
