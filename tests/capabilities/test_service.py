"""POST /api/v1/capabilities against the real service: the search runs in a worker, each probe an ordinary cached
solve that /solves then serves; progress while it runs; the same question answered once; 422 at the edge."""

from __future__ import annotations

import httpx
import pytest

from tests.capabilities.conftest import CAPABILITY_NODES
from tests.support.polling import wait_capability

PROBLEM = "application/problem+json"


def test_lowest_seat_through_the_service(cclient: httpx.Client):
    body = {"question": "lowest_seat", "base": {"num_nodes": CAPABILITY_NODES, "knee_strength_pct": 100}}
    r = cclient.post("/api/v1/capabilities", json=body)
    assert r.status_code == 202, r.text
    cid = r.json()["id"]
    assert r.headers["location"] == f"/api/v1/capabilities/{cid}"
    assert "retry-after" in r.headers
    seen = wait_capability(cclient, cid)
    done = seen[-1]
    assert done["status"] == "finished", done
    result = done["result"]
    lowest = result["lowest_seat_height_pct"]
    # the person's strength runs out: not from the range's lowest seat (40 %), yet from below knee height
    assert 40.0 < lowest < 100.0, result
    assert done["answer_key"] == "lowest_seat_height_pct"
    verdicts = {p["value"]: p["verdict"] for p in result["probes"]}
    assert verdicts[40.0] == "proved_infeasible" and verdicts[lowest] == "can_rise"
    assert done["progress"]["probes_done"] == len(result["probes"]) == result["solves"]
    # the probe is an ordinary cached solve: /solves serves it, and posting its scenario is a cache hit
    probe = next(p for p in result["probes"] if p["value"] == lowest)
    solve = cclient.get(f"/api/v1/solves/{probe['scenario_id']}")
    assert solve.status_code == 200 and solve.json()["status"] == "finished"
    again = cclient.post("/api/v1/solves", json={**body["base"], "seat_height_pct": lowest})
    assert again.status_code == 200 and again.json()["id"] == probe["scenario_id"]
    # the same question: the same id, answered at once
    repeat = cclient.post("/api/v1/capabilities", json=body)
    assert repeat.status_code == 200 and repeat.json()["id"] == cid
    assert repeat.json()["result"]["lowest_seat_height_pct"] == lowest


def test_least_assistance_through_the_service_reads_cached_probes(cclient: httpx.Client):
    # a strong person needs no help: one probe, answered 0
    body = {"question": "least_assistance", "joints": "knee", "base": {"num_nodes": CAPABILITY_NODES}}
    r = cclient.post("/api/v1/capabilities", json=body)
    assert r.status_code in (200, 202), r.text
    done = wait_capability(cclient, r.json()["id"])[-1]
    assert done["status"] == "finished", done
    assert done["result"]["least_assist_pct"] == 0.0
    assert "without help" in done["result"]["answer_text"]


@pytest.mark.parametrize(
    ("body", "words"),
    [
        ({"question": "highest_seat"}, "question"),
        (
            {"question": "lowest_seat", "base": {"seat_height_pct": 30}},
            "seat_height_pct = 30 is outside the allowed range 40 to 140",
        ),
        (
            {
                "question": "lowest_seat",
                "base": {"knee_extensor_torque_Nm": 500, "knee_measured_angle_deg": 60},
            },
            "knee_extensor_torque_Nm = 500 is outside the allowed range 10 to 350 N m",
        ),
        (
            {"question": "lowest_seat", "max_probes": 50},
            "max_probes = 50 is outside the allowed range 3 to 20",
        ),
        ({"question": "least_assistance", "joints": "ankle"}, "joints"),
    ],
)
def test_refused_at_the_edge_with_the_field(cclient: httpx.Client, body: dict, words: str):
    r = cclient.post("/api/v1/capabilities", json=body)
    assert r.status_code == 422, r.text
    assert r.headers["content-type"].startswith(PROBLEM)
    assert words in r.text


def test_unknown_question_id_is_404(cclient: httpx.Client):
    r = cclient.get("/api/v1/capabilities/" + "0" * 64)
    assert r.status_code == 404
