"""Labels are the requester's, not the shared result's: a label that cannot be encoded is refused with a 422 naming
the field; a result stored (before this rule) with a poisoned label breaks no route; one client's label never
reaches another client asking the same scenario (a real worker, real uvicorn, real redis-server)."""

from __future__ import annotations

import json

import httpx
import pytest

from tests.support.polling import poll_until_done
from tests.support.processes import Procs
from worker import store

pytestmark = pytest.mark.slow
SCENARIO = {"num_nodes": 20, "duration_s": 1.7}
POISON = [b'"\\ud800"', b'"ok\\u0007"', b'"a\\u202eb"', b'"x\\u0000"']


def _client(base: str, key: str) -> httpx.Client:
    return httpx.Client(base_url=base, timeout=30, headers={"X-API-Key": key})


@pytest.mark.parametrize("where", ["solve", "study", "study_base"])
def test_a_label_that_cannot_be_encoded_is_a_422_naming_the_field_and_nothing_is_queued(
    procs: Procs, where: str
) -> None:
    r = procs.redis()
    conn = r.client()
    with _client(procs.api(r.url, STS_API_KEYS="alice"), "alice") as c:
        for bad in POISON:
            if where == "solve":
                path, body, field = "/api/v1/solves", b'{"num_nodes": 20, "label": ' + bad + b"}", "label"
            elif where == "study":
                path, field = "/api/v1/studies", "label"
                body = b'{"sweep": [{"field": "duration_s", "values": [1.5, 1.6]}], "label": ' + bad + b"}"
            else:
                path, field = "/api/v1/studies", "base.label"
                body = (
                    b'{"base": {"label": ' + bad + b'}, "sweep": [{"field": "duration_s", "values": [1.5]}]}'
                )
            resp = c.post(path, content=body, headers={"content-type": "application/json"})
            assert resp.status_code == 422, (bad, resp.status_code, resp.text[:300])
            err = resp.json()["errors"][0]
            assert err["field"] == field, err
            assert "surrogate" in err["message"] or "character" in err["message"], err
            resp.content.decode("utf-8")  # the problem itself is valid UTF-8
    assert conn.llen("rq:queue:sts-solves") == 0
    assert not list(conn.scan_iter("sts:study:*"))


def test_a_poisoned_stored_label_breaks_no_route_and_labels_never_leak(procs: Procs) -> None:
    r = procs.redis()
    conn = r.client()
    procs.worker(r.url)
    base = procs.api(r.url, STS_API_KEYS="alice,bob,carol")
    with _client(base, "alice") as alice, _client(base, "bob") as bob, _client(base, "carol") as carol:
        first = alice.post("/api/v1/solves", json={**SCENARIO, "label": "Patient A private label"})
        assert first.status_code == 202, first.text
        sid = first.json()["id"]
        assert first.json()["label"] == "Patient A private label"
        assert poll_until_done(alice, sid, 180)["status"] == "finished"
        # the shared job and result carry no label at all
        assert b"Patient A" not in conn.get(store.result_key(sid))
        assert all(
            b"Patient A" not in (conn.hget(k, "data") or b"")
            for k in conn.scan_iter("rq:job:*", _type="hash")
        )

        # the same scenario from another client: a cache hit, with that client's own label
        hit = bob.post("/api/v1/solves", json={**SCENARIO, "label": "Patient B private label"})
        assert hit.status_code == 200 and hit.json()["result"]["label"] == "Patient B private label"
        for c, mine in ((alice, "Patient A private label"), (bob, "Patient B private label"), (carol, None)):
            got = c.get(f"/api/v1/solves/{sid}").json()
            assert got["label"] == mine and got["result"]["label"] == mine
            cmp = c.get("/api/v1/compare", params={"ids": sid}).json()
            assert cmp["labels"] == [mine or sid[:8]]
            assert c.get(f"/api/v1/solves/{sid}/actuators").json()["label"] == mine
            other = "Patient B" if mine != "Patient B private label" else "Patient A"
            for path in ("", "/actuators", "/actuators/figure", "/result.json"):
                assert other not in c.get(f"/api/v1/solves/{sid}{path}").text, (path, mine)

        # a result stored before this rule, with its first submitter's label, a lone surrogate
        raw = json.loads(conn.get(store.result_key(sid)))
        raw["label"] = "\ud800 poisoned"
        conn.set(store.result_key(sid), json.dumps(raw))
        study = bob.post(
            "/api/v1/studies",
            json={"base": SCENARIO, "sweep": [{"field": "duration_s", "values": [1.7]}], "warm_start": False},
        )
        assert study.status_code == 200, study.text
        study_id = study.json()["id"]
        for c in (alice, bob, carol):
            for path in (
                f"/api/v1/solves/{sid}",
                f"/api/v1/solves/{sid}/actuators",
                f"/api/v1/solves/{sid}/actuators.csv",
                f"/api/v1/solves/{sid}/actuators/figure",
                f"/api/v1/solves/{sid}/result.json",
                f"/api/v1/solves/{sid}/result.csv",
                f"/api/v1/compare?ids={sid}",
                f"/api/v1/studies/{study_id}",
                f"/api/v1/studies/{study_id}/actuators",
                f"/api/v1/studies/{study_id}/actuators/figure",
            ):
                resp = c.get(path)
                assert resp.status_code == 200, (path, resp.status_code, resp.text[:300])
                assert "poisoned" not in resp.text and "\\ud800" not in resp.text, path
        assert bob.get(f"/api/v1/solves/{sid}").json()["result"]["label"] == "Patient B private label"
