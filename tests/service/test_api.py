"""The service against real parts: redis-server, an RQ worker process, the app over HTTP."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import httpx
import pytest

from app.schemas import SolvePublic
from tests.service.conftest import TEST_NODES
from tests.support.polling import wait_finished
from tests.support.processes import RedisServer, start_api
from worker import store

PROBLEM = "application/problem+json"


def _post(client: httpx.Client, body: dict) -> httpx.Response:
    return client.post("/api/v1/solves", json=body)


def _events(client: httpx.Client, sid: str, timeout_s: float = 120.0) -> list[tuple[str, dict]]:
    out: list[tuple[str, dict]] = []
    with client.stream("GET", f"/api/v1/solves/{sid}/events", timeout=timeout_s) as r:
        assert r.status_code == 200
        assert r.headers["content-type"].startswith("text/event-stream")
        event = None
        for line in r.iter_lines():
            if line.startswith("event: "):
                event = line[7:]
            elif line.startswith("data: "):
                out.append((event or "message", json.loads(line[6:])))
    return out


@pytest.fixture(scope="module")
def two_finished(api) -> list[str]:
    """Two finished solves (labels with HTML in them, for the compare test)."""
    ids = []
    with api.client() as c:
        for body in ({"num_nodes": TEST_NODES, "duration_s": 1.3, "label": "<b>fast</b> & low"},
                     {"num_nodes": TEST_NODES, "duration_s": 2.3, "label": "<script>alert(1)</script>"}):
            r = _post(c, body)
            assert r.status_code in (200, 202), r.text
            ids.append(r.json()["id"])
        for sid in ids:
            assert wait_finished(c, sid)["status"] == "finished"
    return ids


def test_health_reports_redis_queue_and_workers(client):
    r = client.get("/api/v1/health")
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["status"] == "ok" and body["redis"]["reachable"] is True
    assert body["workers"]["live"] >= 1
    assert isinstance(body["queue"]["length"], int)


def test_presets_are_the_papers_four_experiments(client):
    body = client.get("/api/v1/presets").json()
    by_name = {p["name"]: p for p in body["presets"]}
    assert {n: p["values"] for n, p in by_name.items()} == {
        "duration": [1.0, 1.3, 1.8, 2.3], "knee_effort": [1, 5, 20], "seat_height": [80, 100, 120],
        "trunk_flexion": [0, 30]}
    sc = by_name["seat_height"]["scenarios"][0]
    assert sc["seat_height_pct"] == 80 and sc["label"]


def test_submit_watch_progress_result_then_cache_hit(client, rconn):
    body = {"num_nodes": TEST_NODES, "seat_height_pct": 90, "knee_effort_weight": 5, "label": "progress"}
    r = _post(client, body)
    assert r.status_code == 202, r.text
    sid = r.json()["id"]
    assert r.headers["location"] == f"/api/v1/solves/{sid}"
    assert int(r.headers["retry-after"]) >= 1
    assert r.json()["status"] in ("queued", "started")

    events = _events(client, sid)
    progress = [d for e, d in events if e == "progress"]
    statuses = [d["status"] for e, d in events if e == "status"]
    assert progress, events
    assert progress[-1]["iteration"] > 0
    assert {"objective", "constraint_violation", "elapsed_s"} <= set(progress[-1])
    assert [p["iteration"] for p in progress] == sorted(p["iteration"] for p in progress)
    assert statuses[-1] == "finished" and events[-1][0] == "status"

    got = client.get(f"/api/v1/solves/{sid}").json()
    assert got["status"] == "finished"
    result = got["result"]
    assert result["scenario_id"] == sid and result["label"] == "progress"
    assert len(result["time_s"]) == TEST_NODES + 1
    assert set(result["torque_Nm"]) == {"ankle", "knee", "hip", "lumbar", "thoracic", "neck"}
    assert result["solver"]["status"] == "Solve_Succeeded"
    assert {"seat_off", "max_dorsiflexion", "end_of_extension"} <= set(result["phases"])
    # the response_model holds: every field of the served result is ResultPublic's (extra fields forbidden), and
    # the typed result writes back the same JSON
    typed = SolvePublic.model_validate(got).result
    assert typed is not None and typed.to_dict() == result

    # asked again: answered from the cache (200 with the result, no second run), however long that takes here
    again = _post(client, body)
    assert again.status_code == 200
    assert again.json()["result"] == result
    assert store.runs(rconn, sid) == 1


def test_twenty_concurrent_identical_submissions_make_one_job(api, rconn):
    body = {"num_nodes": TEST_NODES, "trunk_flexion_deg": 15, "label": "dedupe"}
    barrier = threading.Barrier(20)
    answers: list[httpx.Response] = []
    lock = threading.Lock()

    def submit() -> None:
        with api.client() as c:
            barrier.wait(timeout=10)
            resp = _post(c, body)
        with lock:
            answers.append(resp)

    threads = [threading.Thread(target=submit) for _ in range(20)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=30)
    assert len(answers) == 20
    assert {a.status_code for a in answers} <= {200, 202}, [a.text for a in answers]
    ids = {a.json()["id"] for a in answers}
    assert len(ids) == 1
    sid = ids.pop()
    with api.client() as c:
        assert wait_finished(c, sid)["status"] == "finished"
    assert store.runs(rconn, sid) == 1  # one solve ran for the twenty submissions


@pytest.mark.parametrize(
    ("content", "field", "needles"),
    [
        ({"duration_s": 5}, "duration_s", ["5", "0.8 to 4"]),
        ({"seat_height_pct": 39.9}, "seat_height_pct", ["39.9", "40 to 140"]),
        ({"num_nodes": 10}, "num_nodes", ["10", "20 to 400"]),
        ({"num_nodes": 30.5}, "num_nodes", ["30.5", "whole number"]),
        ({"speed_m_s": 2}, "speed_m_s", ["not a scenario field"]),
        ({"knee_effort_weight": True}, "knee_effort_weight", ["number", "True", "1 to 100"]),
        ({"trunk_flexion_deg": "30"}, "trunk_flexion_deg", ["number", "'30'", "0 to 60"]),
        (b'{"duration_s": NaN}', "duration_s", ["nan", "finite", "0.8 to 4"]),
        (b'{"body_mass_kg": Infinity}', "body_mass_kg", ["inf", "finite", "30 to 200"]),
        ({"label": "x" * 81}, "label", ["81", "80"]),
        (
            {"assist_profile": {"knee": {"points": [[0, 10], [100, 300]], "limit_Nm": 20}}},
            "assist_profile.knee.points.1",
            ["300", "-200 to 200 N m"],
        ),
        (
            {"assist_knee_pct": 30, "assist_profile": {"knee": {"points": [[0, 10], [100, 10]], "limit_Nm": 20}}},
            "assist_knee_pct",
            ["30", "assist_profile.knee", "either a share or a profile"],
        ),
        (b"[1, 2]", "body", ["JSON object"]),
        (b'{"duration_s": ', "body", ["not valid JSON"]),
    ],
)
def test_422_names_the_field_value_and_range(client, content, field, needles):
    if isinstance(content, bytes):
        r = client.post("/api/v1/solves", content=content, headers={"content-type": "application/json"})
    else:
        r = _post(client, content)
    assert r.status_code == 422, r.text
    assert r.headers["content-type"].startswith(PROBLEM)
    body = r.json()
    assert body["status"] == 422 and body["title"] and body["type"].endswith("/validation")
    err = next(e for e in body["errors"] if e["field"] == field)
    assert "Value error" not in err["message"]
    for needle in needles:
        assert needle in err["message"], err
    assert "value" in err


def test_413_for_a_large_body(client):
    r = client.post("/api/v1/solves", content=b'{"label": "' + b"x" * 20000 + b'"}',
                    headers={"content-type": "application/json"})
    assert r.status_code == 413
    assert r.headers["content-type"].startswith(PROBLEM)
    assert r.json()["status"] == 413


@pytest.mark.parametrize("path", ["/api/v1/solves/{}", "/api/v1/solves/{}/events", "/api/v1/solves/{}/result.csv",
                                  "/api/v1/compare?ids={}"])
def test_404_for_unknown_ids(client, path):
    r = client.get(path.format("0" * 64))
    assert r.status_code == 404
    assert r.headers["content-type"].startswith(PROBLEM)
    assert "0" * 64 in r.json()["detail"]


def test_csv_has_one_row_per_node_and_units_in_the_columns(client, two_finished):
    r = client.get(f"/api/v1/solves/{two_finished[0]}/result.csv")
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/csv")
    lines = r.text.strip().splitlines()
    header = lines[0].split(",")
    assert len(lines) == 1 + TEST_NODES + 1
    for col in ("time_s", "time_pct", "knee_flexion_angle_deg", "knee_torque_Nm", "knee_torque_Nm_per_kg",
                "hip_angular_velocity_deg_s", "grf_y_N", "grf_y_bw", "com_x_m", "seat_force_y_N", "cop_x_m"):
        assert col in header
    assert float(lines[-1].split(",")[header.index("time_pct")]) == pytest.approx(100.0)


def test_compare_returns_plotly_figures_with_escaped_labels(client, two_finished):
    r = client.get("/api/v1/compare", params={"ids": ",".join(two_finished)})
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["ids"] == two_finished
    assert body["labels"] == ["&lt;b&gt;fast&lt;/b&gt; &amp; low", "&lt;script&gt;alert(1)&lt;/script&gt;"]
    figs = body["figures"]
    assert {"torque_Nm", "angle_deg", "angular_velocity_deg_s", "grf_N", "grf_bw", "com_m", "seat_force_N"} <= set(figs)
    torque = figs["torque_Nm"]
    solves = [t for t in torque["data"] if t.get("legendgroup") != "literature"]  # literature bands apart
    assert len(solves) == 2 * 6
    assert {t["name"] for t in solves} == set(body["labels"])
    assert max(solves[0]["x"]) == pytest.approx(100.0)
    assert "<script>" not in r.text
    assert any(s.get("type") == "line" for s in torque["layout"]["shapes"])  # phase events
    assert "% of movement" in json.dumps(torque["layout"])


def test_compare_of_an_unfinished_or_empty_list(client):
    r = client.get("/api/v1/compare", params={"ids": " , "})
    assert r.status_code == 422 and r.json()["errors"][0]["field"] == "ids"


def test_failed_solve_is_reported_with_the_solver_status_and_can_be_resubmitted(redis_server, worker_proc,
                                                                               client, artifacts: Path):
    # An API whose solver time limit is tiny: the real worker gives up and reports IPOPT's status.
    tight = start_api(redis_server.url, artifacts / "api-tight.log", STS_SOLVER_TIME_LIMIT_S="0.03")
    body = {"num_nodes": TEST_NODES, "duration_s": 1.0, "seat_height_pct": 120, "label": "too little time"}
    try:
        with tight.client() as c:
            r = _post(c, body)
            assert r.status_code == 202, r.text
            sid = r.json()["id"]
            failed = wait_finished(c, sid)
    finally:
        tight.stop()
    assert failed["status"] == "failed", failed
    err = failed["error"]
    assert err["kind"] == "timed_out"
    assert "time limit" in err["message"]
    assert "solver_status" in err
    if err["solver_status"] is not None:
        assert err["solver_status"] in ("Maximum_WallTime_Exceeded", "User_Requested_Stop", "time limit")
    assert failed["result"] is None
    csv = client.get(f"/api/v1/solves/{sid}/result.csv")
    assert csv.status_code == 409 and csv.json()["solve_status"] == "failed"
    # Resubmitting through the normal API requeues the failed id and solves it.
    again = _post(client, body)
    assert again.status_code == 202 and again.json()["id"] == sid
    assert wait_finished(client, sid)["status"] == "finished"


def test_503_when_redis_is_down_and_recovery_when_it_is_back(artifacts: Path):
    workdir = artifacts / "redis-flaky"
    workdir.mkdir()
    server = RedisServer(workdir)
    server.start()
    app = start_api(server.url, artifacts / "api-flaky.log", STS_UNAVAILABLE_RETRY_AFTER_S="7")
    try:
        with app.client(timeout=10) as c:
            assert c.get("/api/v1/health").status_code == 200
            server.stop()
            for path in ("/api/v1/health", f"/api/v1/solves/{'a' * 64}"):
                r = c.get(path)
                assert r.status_code == 503, r.text
                assert r.headers["retry-after"] == "7"
                assert r.headers["content-type"].startswith(PROBLEM)
            r = _post(c, {"num_nodes": TEST_NODES})
            assert r.status_code == 503 and r.headers["retry-after"] == "7"
            server.start()  # same port
            deadline = time.monotonic() + 120  # a hang guard, not a recovery-time target
            while (code := c.get("/api/v1/health").status_code) != 200:
                assert time.monotonic() < deadline, f"no recovery, still {code}"
                time.sleep(0.2)
            assert c.get(f"/api/v1/solves/{'a' * 64}").status_code == 404
    finally:
        app.stop()
        server.stop()
