"""Studies, actuator requirements, exports and the convergence report against the real service (redis-server, an
RQ worker process, uvicorn)."""

from __future__ import annotations

import csv
import io
import json
import math

import httpx
import pytest

from solver.settings import SETTINGS
from solver.solve import start_name
from tests.studies.conftest import STUDY_NODES
from tests.studies.opensim_reader import read_storage
from tests.support.polling import wait_finished, wait_study

# from 85 % up: below it the default person's strength binds, and a strength-limited rise pushes less (bench/VALIDATION.md)
SEATS = [85, 95, 105, 115, 130]
PROBLEM = "application/problem+json"


def _spearman(x: list[float], y: list[float]) -> float:
    def ranks(v: list[float]) -> list[float]:
        order = sorted(range(len(v)), key=lambda i: v[i])
        r = [0.0] * len(v)
        for rank, i in enumerate(order):
            r[i] = float(rank)
        return r

    rx, ry = ranks(x), ranks(y)
    n = len(x)
    mx, my = sum(rx) / n, sum(ry) / n
    cov = sum((a - mx) * (b - my) for a, b in zip(rx, ry, strict=True))
    return cov / math.sqrt(sum((a - mx) ** 2 for a in rx) * sum((b - my) ** 2 for b in ry))


@pytest.fixture(scope="module")
def seat_study(study_api) -> dict:
    body = {
        "base": {"num_nodes": STUDY_NODES},
        "sweep": [{"field": "seat_height_pct", "values": SEATS}],
        "label": "<b>seat</b> height",
    }
    with study_api.client(timeout=60) as c:
        r = c.post("/api/v1/studies", json=body)
        assert r.status_code in (200, 202), r.text
        assert r.headers["location"] == f"/api/v1/studies/{r.json()['id']}"
        again = c.post("/api/v1/studies", json=body)  # the same study: same id, no new solves
        assert again.json()["id"] == r.json()["id"]
        return wait_study(c, r.json()["id"])


def test_a_seat_height_study_finishes_and_peak_grf_falls_as_the_seat_rises(seat_study):
    assert seat_study["status"] == "finished", seat_study["points"]
    assert seat_study["progress"] == {"finished": 5, "failed": 0, "total": 5, "fraction": 1.0}
    pts = seat_study["summary"]["points"]
    seats = [p["values"]["seat_height_pct"] for p in pts]
    grf = [p["peak_grf_bw"] for p in pts]
    print("seat-height study, peak GRF (BW):", dict(zip(seats, grf, strict=True)))
    print("peak GRF (N):", [round(p["peak_grf_N"], 1) for p in pts])
    print("peak knee torque (N m):", [round(p["peak_torque_Nm"]["knee"], 1) for p in pts])
    print("seat-off (%):", [p["seat_off_pct"] for p in pts])
    print("iterations / wall (s):", [(p["iterations"], round(p["wall_time_s"], 2)) for p in pts])
    assert seats == SEATS
    assert grf[0] > grf[-1], grf  # lower seat -> higher peak GRF (the paper's trend)
    assert _spearman(seats, grf) < 0, grf
    for p in pts:
        assert set(p["peak_torque_Nm"]) == {"ankle", "knee", "hip", "lumbar", "thoracic", "neck"}
        assert p["peak_trunk_flexion_deg"] > 0 and p["seat_off_pct"] is not None


def test_the_study_has_plotly_figures_with_escaped_labels(seat_study):
    figs = seat_study["figures"]
    assert set(figs) == {
        "peak_torque_Nm",
        "peak_torque_Nm_per_kg",
        "peak_grf",
        "seat_off_pct",
        "peak_trunk_flexion_deg",
    }
    grf = figs["peak_grf"]
    assert grf["data"][0]["x"] == SEATS
    assert "<b>" not in json.dumps(figs) and "&lt;b&gt;seat&lt;/b&gt;" in grf["layout"]["title"]["text"]
    assert len(figs["peak_torque_Nm"]["data"]) == 6


def test_study_points_are_ordinary_cached_solves(seat_study, sclient: httpx.Client):
    point = seat_study["points"][2]  # the middle point anchors the warm starts: the full strategy, plain id
    assert point["seed_id"] is None
    r = sclient.post("/api/v1/solves", json={"num_nodes": STUDY_NODES, "seat_height_pct": SEATS[2]})
    assert r.status_code == 200 and r.json()["id"] == point["solve_id"]  # a cache hit


def _iterations(study: dict, field: str, client: httpx.Client) -> dict[float, int]:
    out = {}
    for pt in study["points"]:
        res = client.get(f"/api/v1/solves/{pt['solve_id']}").json()["result"]
        out[pt["values"][field]] = res["solver"]["iterations_total"]
    return out


def _path(study: dict, i: int, client: httpx.Client) -> str:
    """How point i's coarse grid was started (strategy.path)."""
    res = client.get(f"/api/v1/solves/{study['points'][i]['solve_id']}").json()["result"]
    return res["solver"]["strategy"]["path"]


@pytest.fixture(scope="module")
def duration_studies(study_api) -> dict[bool, dict]:
    """The same 3-point duration sweep without and with warm starts, both finished (a knee weight of 2 and
    durations between the paper's)."""
    body = {
        "base": {"num_nodes": STUDY_NODES, "knee_effort_weight": 2.0},
        "sweep": [{"field": "duration_s", "values": [1.55, 2.05, 2.55]}],
    }
    out = {}
    with study_api.client(timeout=60) as c:
        for warm in (False, True):
            r = c.post("/api/v1/studies", json={**body, "warm_start": warm})
            assert r.status_code in (200, 202), r.text
            out[warm] = wait_study(c, r.json()["id"])
            assert out[warm]["status"] == "finished", out[warm]["points"]
    return out


def test_the_seat_height_is_swept_with_fresh_solves(seat_study):
    assert all(p["seed_id"] is None for p in seat_study["points"])
    assert all(s["warm_started"] is None for s in seat_study["summary"]["points"])


def test_points_start_from_their_neighbour_under_ids_naming_it(duration_studies, sclient: httpx.Client):
    pts = duration_studies[True]["points"]
    assert pts[1]["seed_id"] is None  # the middle point anchors the chains: the full strategy, plain id
    for i in (0, 2):
        assert pts[i]["seed_id"] == pts[1]["solve_id"], pts
        body = sclient.get(f"/api/v1/solves/{pts[i]['solve_id']}").json()
        res = body["result"]
        assert res["solve_id"] == body["id"] == pts[i]["solve_id"]
        assert res["warm_start"]["seed_id"] == pts[1]["solve_id"]
        # cached under an id naming the seed: the plain scenario id keeps meaning the full strategy's answer
        assert res["scenario_id"] != pts[i]["solve_id"]
        assert res["scenario_id"] == duration_studies[False]["points"][i]["solve_id"]
    used = [s["warm_started"] for s in duration_studies[True]["summary"]["points"]]
    assert used == [True, None, True], used


def test_warm_starts_cut_iterations_against_the_same_study_without_them(
    duration_studies, sclient: httpx.Client
):
    cold, warm_study = duration_studies[False], duration_studies[True]
    assert all(p["seed_id"] is None for p in cold["points"])
    assert cold["points"][1]["solve_id"] == warm_study["points"][1]["solve_id"]  # the anchor is shared
    warm_it = _iterations(warm_study, "duration_s", sclient)
    cold_it = _iterations(cold, "duration_s", sclient)
    print("IPOPT iterations per duration, warm-started:", warm_it, "independent:", cold_it)
    seeded = [1.55, 2.55]
    paths = {_path(cold, i, sclient) for i in range(3)}
    assert paths == {"cold"}, paths  # what the warm starts are compared with: the solve from the guess
    assert {_path(warm_study, i, sclient) for i in (0, 2)} == {"neighbour"}
    # all iterations count, an abandoned warm start's too
    assert sum(warm_it[d] for d in seeded) < sum(cold_it[d] for d in seeded), (warm_it, cold_it)


def test_a_point_whose_seed_left_no_optimum_gets_the_full_strategy(study_redis, sclient: httpx.Client):
    from redis import Redis

    from app import solves
    from app.config import Settings
    from app.schemas import ScenarioCreate
    from worker import store

    conn = Redis.from_url(study_redis.url)
    sc = ScenarioCreate.model_validate({"num_nodes": STUDY_NODES, "duration_s": 2.0})
    missing = "f" * 64  # a seed that never finished: no job, no stored optimum
    hit, st = solves.submit(conn, sc, Settings(redis_url=study_redis.url), seed_id=missing)
    assert not hit and st.id == store.seeded_solve_id(sc.scenario_id(), missing)
    body = wait_finished(sclient, st.id)
    assert body["status"] == "finished", body
    assert body["result"]["warm_start"] == {
        "seed_id": missing,
        "used": False,
        "reason": "the seed solve has no stored optimum",
    }
    strategy = body["result"]["solver"]["strategy"]
    # the full strategy from the guess, not the seed
    assert strategy["path"] == "cold", strategy["path"]
    assert strategy["chosen"]["start"] in {start_name(h) for h in SETTINGS.hold_shares}


def test_unknown_study_is_404_and_invalid_studies_are_422(sclient: httpx.Client):
    r = sclient.get("/api/v1/studies/" + "0" * 64)
    assert r.status_code == 404 and r.headers["content-type"].startswith(PROBLEM)
    r = sclient.post("/api/v1/studies", json={"sweep": [{"field": "seat_height_pct", "values": [70, 150]}]})
    assert r.status_code == 422, r.text
    err = r.json()["errors"][0]
    assert err["field"] == "sweep.0.values.1" and "150" in err["message"] and "40 to 140" in err["message"]
    r = sclient.post(
        "/api/v1/studies", json={"base": {"duration_s": 9}, "sweep": [{"field": "num_nodes", "values": [20]}]}
    )
    assert r.status_code == 422 and r.json()["errors"][0]["field"] == "base.duration_s", r.text
    r = sclient.post("/api/v1/studies", json={"sweep": [{"field": "label", "values": [1]}]})
    assert r.status_code == 422 and r.json()["errors"][0]["field"] == "sweep.0.field"
    r = sclient.post(
        "/api/v1/studies",
        json={
            "sweep": [
                {"field": "duration_s", "start": 1, "stop": 2, "num": 10},
                {"field": "seat_height_pct", "values": list(range(70, 76))},
            ]
        },
    )
    assert r.status_code == 422 and "at most 50" in r.json()["errors"][0]["message"]
    r = sclient.post(
        "/api/v1/studies", json={"sweep": [{"field": "duration_s", "values": [1.3]}], "warm_start": "yes"}
    )
    assert r.status_code == 422 and r.json()["errors"][0] == {
        "field": "warm_start",
        "message": 'warm_start must be true or false, got "yes"',
        "value": "yes",
    }


def test_actuators_match_a_hand_computation_from_the_result(seat_study, sclient: httpx.Client):
    sid = seat_study["points"][0]["solve_id"]
    result = sclient.get(f"/api/v1/solves/{sid}/result.json").json()
    r = sclient.get(f"/api/v1/solves/{sid}/actuators")
    assert r.status_code == 200, r.text
    table = r.json()
    t = result["time_s"]
    for j in result["joints"]:
        tau = result["torque_Nm"][j]
        w = [v * math.pi / 180 for v in result["angular_velocity_deg_s"][j]]
        power = [-a * b for a, b in zip(tau, w, strict=True)]
        integral = sum(0.5 * (tau[k] ** 2 + tau[k + 1] ** 2) * (t[k + 1] - t[k]) for k in range(len(t) - 1))
        row = table["joints"][j]
        assert row["peak_abs_torque_Nm"] == pytest.approx(max(abs(x) for x in tau))
        assert row["peak_abs_torque_Nm"] == pytest.approx(result["peaks"]["joints"][j]["peak_abs_torque_Nm"])
        assert row["rms_torque_Nm"] == pytest.approx(math.sqrt(integral / (t[-1] - t[0])))
        assert row["peak_positive_power_W"] == pytest.approx(max(max(power), 0.0))
        assert row["peak_negative_power_W"] == pytest.approx(min(min(power), 0.0))
        assert row["peak_abs_angular_velocity_rad_s"] == pytest.approx(max(abs(x) for x in w))
        assert row["range_of_motion_deg"] == pytest.approx(
            max(result["angle_deg"][j]) - min(result["angle_deg"][j])
        )
        assert len(row["torque_velocity"]["torque_Nm"]) == len(t)
    # rising from a chair, the knee extensors do positive work
    assert table["joints"]["knee"]["peak_positive_power_W"] > 50
    rows = list(csv.DictReader(io.StringIO(sclient.get(f"/api/v1/solves/{sid}/actuators.csv").text)))
    assert [row["joint"] for row in rows] == result["joints"]
    assert float(rows[1]["peak_abs_torque_Nm"]) == pytest.approx(
        table["joints"]["knee"]["peak_abs_torque_Nm"]
    )
    fig = sclient.get(f"/api/v1/solves/{sid}/actuators/figure").json()
    assert (
        len(fig["data"]) == 6
        and fig["data"][1]["x"] == table["joints"]["knee"]["torque_velocity"]["extension_velocity_rad_s"]
    )


def test_study_actuators_are_the_envelope_over_the_points(seat_study, sclient: httpx.Client):
    r = sclient.get(f"/api/v1/studies/{seat_study['id']}/actuators")
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["points_included"] == 5
    knee = [p["joints"]["knee"]["peak_abs_torque_Nm"] for p in body["points"]]
    assert body["joints"]["knee"]["peak_abs_torque_Nm"]["value"] == pytest.approx(max(knee))
    at = body["joints"]["knee"]["peak_abs_torque_Nm"]["at"]["values"]["seat_height_pct"]
    print("knee peak torque by seat height:", knee, "max at", at)
    text = sclient.get(f"/api/v1/studies/{seat_study['id']}/actuators.csv").text
    rows = list(csv.DictReader(io.StringIO(text)))
    assert len(rows) == 5 * 6 + 6 and rows[-1]["point"] == "envelope"
    fig = sclient.get(f"/api/v1/studies/{seat_study['id']}/actuators/figure").json()
    assert len(fig["data"]) == 5 * 6


def test_exports_parse_as_opensim_files(seat_study, sclient: httpx.Client):
    sid = seat_study["points"][1]["solve_id"]
    result = sclient.get(f"/api/v1/solves/{sid}").json()["result"]
    n = len(result["time_s"])
    r = sclient.get(f"/api/v1/solves/{sid}/states.sto")
    assert r.status_code == 200 and "attachment" in r.headers["content-disposition"]
    states = read_storage(r.text)
    assert states.header["inDegrees"] == "yes" and len(states.rows) == n
    assert states.labels == [
        "time",
        *[result["angle_names"][j] for j in result["joints"]],
        *[result["angle_names"][j] + "_u" for j in result["joints"]],
    ]
    assert states.column("knee_flexion") == pytest.approx(result["angle_deg"]["knee"])
    controls = read_storage(sclient.get(f"/api/v1/solves/{sid}/controls.sto").text)
    assert controls.column("hip_torque") == pytest.approx(result["torque_Nm"]["hip"])
    forces = read_storage(sclient.get(f"/api/v1/solves/{sid}/forces.mot").text)
    assert forces.column("ground_force_vy") == pytest.approx(result["grf_N"]["y"])
    assert forces.column("seat_force_vy") == pytest.approx(result["seat_force_N"]["y"])
    assert len(forces.labels) == 1 + 2 * 9
    assert sclient.get(f"/api/v1/solves/{'0' * 64}/states.sto").status_code == 404


def test_convergence_report_at_2n(seat_study, sclient: httpx.Client):
    sid = seat_study["points"][2]["solve_id"]
    assert sclient.get(f"/api/v1/solves/{sid}/convergence").status_code in (200, 202, 404)
    r = sclient.post(f"/api/v1/solves/{sid}/convergence")
    assert r.status_code in (200, 202), r.text
    body = r.json()
    assert body["num_nodes"] == {"coarse": STUDY_NODES, "fine": 2 * STUDY_NODES}
    assert wait_finished(sclient, body["fine_id"], timeout_s=150)["status"] == "finished"
    r = sclient.get(f"/api/v1/solves/{sid}/convergence")
    assert r.status_code == 200, r.text
    rep = r.json()
    print(
        "convergence 50 -> 100 nodes:",
        json.dumps({k: rep[k] for k in ("objective", "peak_grf_N", "max_abs_relative_change")}),
    )
    assert rep["status"] == "finished" and rep["objective"]["relative_change"] is not None
    assert set(rep["peak_torque_Nm"]) == {"ankle", "knee", "hip", "lumbar", "thoracic", "neck"}
    assert rep["max_abs_relative_change"] < 0.5, rep
