"""Sensitivities through the service: a real worker computes them, the API serves the table and a ranked chart."""

import time

import httpx


def _finished(client: httpx.Client, scenario: dict) -> str:
    r = client.post("/api/v1/solves", json=scenario)
    assert r.status_code in (200, 202), r.text
    sid = r.json()["id"]
    deadline = time.monotonic() + 120
    while client.get(f"/api/v1/solves/{sid}").json()["status"] != "finished":
        assert time.monotonic() < deadline
        time.sleep(0.2)
    return sid


def test_sensitivity_is_computed_by_a_worker_and_ranked(sclient):
    # the paper variant: a smooth problem, where the two methods must agree (on the physical variant the floor's
    # active constraints make some outputs one-sided in the parameters; docs/decisions.md)
    sid = _finished(
        sclient, {"num_nodes": 30, "duration_s": 1.5, "model_variant": "paper", "seat_height_pct": 120, "label": "<b>sens</b>"}
    )
    assert sclient.get(f"/api/v1/solves/{sid}/sensitivity").status_code == 404  # not asked for yet
    r = sclient.post(f"/api/v1/solves/{sid}/sensitivity")
    assert r.status_code == 202 and r.headers["location"].endswith(f"/solves/{sid}/sensitivity")
    again = sclient.post(f"/api/v1/solves/{sid}/sensitivity")  # a second ask joins the first computation
    assert again.status_code in (200, 202)
    deadline = time.monotonic() + 120
    while (body := sclient.get(f"/api/v1/solves/{sid}/sensitivity").json())["status"] != "finished":
        assert body["status"] in ("queued", "started"), body
        assert time.monotonic() < deadline
        time.sleep(0.3)
    table = body["sensitivity"]
    assert table["scenario_id"] == sid
    assert table["max_relative_disagreement"] < 0.05  # the two methods agree
    assert len(table["parameters"]) == 28
    bars = body["figure"]["data"][0]
    assert bars["type"] == "bar" and len(bars["x"]) == 15
    assert abs(bars["x"][-1]) >= abs(bars["x"][0])  # ranked: the largest on top
    hip = sclient.get(f"/api/v1/solves/{sid}/sensitivity", params={"output": "peak_grf_N"}).json()
    assert "peak vertical ground reaction force" in hip["figure"]["layout"]["title"]["text"]  # app/names.py
    assert sclient.get(f"/api/v1/solves/{sid}/sensitivity", params={"output": "nonsense"}).status_code == 422
    assert sclient.post(f"/api/v1/solves/{'0' * 64}/sensitivity").status_code == 404
