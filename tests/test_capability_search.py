"""The capability searches' logic against a planted feasibility threshold (no solver): the bisection finds the
threshold to the step, verdicts are told apart, and a probe not found within the budget never becomes an answer."""

from __future__ import annotations

import math

import pytest

from solver import capability
from solver.capability import Outcome
from solver.limits import person_torque_limits
from solver.scenario import Scenario


def _result(scenario: Scenario, knee_peak: float = 100.0) -> dict:
    n = 5
    torque = {j: [0.0] * n for j in ("ankle", "knee", "hip", "lumbar", "thoracic", "neck")}
    torque["knee"] = [0.0, knee_peak, knee_peak / 2, 0.0, 0.0]
    out = {
        "time_s": [scenario.duration_s * k / (n - 1) for k in range(n)],
        "torque_Nm": torque,
        "angular_velocity_deg_s": {j: [0.0, 90.0, 45.0, 0.0, 0.0] for j in torque},
        "torque_limits_Nm": {j: {"max_Nm": 400.0, "min_Nm": -200.0} for j in torque},
        "solver": {"status": "Solve_Succeeded"},
        "assistance": None,
    }
    if scenario.assisted:
        share = scenario.assist_knee_pct / 100
        out["assistance"] = {
            "person_torque_Nm": {
                j: [v * (1 - share) if j == "knee" else v for v in t] for j, t in torque.items()
            },
            "device_torque_Nm": {"knee": [v * share for v in torque["knee"]]},
        }
    return out


def fake(
    threshold: float, field: str, budget_fails: set[float] = frozenset(), below: str = "proved_infeasible"
):
    """Feasible iff scenario.<field> >= threshold; values in budget_fails answer not_found_in_budget."""
    calls: list[float] = []
    twins: list[bool] = []  # per call: was the probe told its unassisted twin fails

    def evaluate(scenario: Scenario, seed: object, *, unassisted_fails: bool = False) -> Outcome:
        v = getattr(scenario, field)
        calls.append(v)
        twins.append(unassisted_fails)
        sid = scenario.scenario_id()
        if v in budget_fails:
            return Outcome(
                "not_found_in_budget", sid, failure={"kind": "timed_out", "solver_status": "time limit"}
            )
        if v >= threshold:
            return Outcome("can_rise", sid, result=_result(scenario), seed=object())
        return Outcome(
            below, sid, failure={"kind": "infeasible", "solver_status": "Infeasible_Problem_Detected"}
        )

    evaluate.calls = calls  # type: ignore[attr-defined]
    evaluate.twins = twins  # type: ignore[attr-defined]
    return evaluate


@pytest.mark.parametrize("threshold", [65.0, 65.5, 66.0, 83.0, 101.2, 139.0, 140.0])
def test_lowest_seat_finds_the_threshold_to_one_percent(threshold):
    ev = fake(threshold, "seat_height_pct")
    out = capability.lowest_seat(Scenario(num_nodes=30), evaluate=ev, with_evidence=False)
    expected = 65 + math.ceil(threshold - 65)
    assert out["lowest_seat_height_pct"] == expected
    assert out["certain"] is True
    low, high = out["bracket"]
    assert high == expected and (low is None or high - low <= 1)
    # every probe has a verdict, and the answer's probe could rise, the one below it could not
    verdicts = {p["value"]: p["verdict"] for p in out["probes"]}
    assert verdicts[expected] == "can_rise"
    if low is not None:
        assert verdicts[low] == "proved_infeasible"
    assert len(out["probes"]) <= 2 + math.ceil(math.log2(75))


def test_cannot_rise_from_any_seat_is_an_answer_not_an_error():
    out = capability.lowest_seat(
        Scenario(num_nodes=30), evaluate=fake(1e9, "seat_height_pct"), with_evidence=False
    )
    assert out["lowest_seat_height_pct"] is None
    assert out["certain"] is True
    assert "cannot rise from any allowed seat" in out["answer_text"]
    assert [p["verdict"] for p in out["probes"]] == ["proved_infeasible", "proved_infeasible"]


def test_a_probe_not_found_in_budget_is_told_apart_and_makes_the_answer_uncertain():
    ev = fake(80.0, "seat_height_pct", budget_fails={90.0})
    out = capability.lowest_seat(Scenario(num_nodes=30), evaluate=ev, with_evidence=False)
    kinds = {p["verdict"] for p in out["probes"]}
    assert {"not_found_in_budget", "proved_infeasible", "can_rise"} <= kinds
    # 90 was not found: the bisection treated it as "cannot" and went up, so the answer is above the truth but is a
    # seat from which a rise was found, and says it is uncertain
    assert out["lowest_seat_height_pct"] >= 80
    assert out["probes"][[p["value"] for p in out["probes"]].index(out["lowest_seat_height_pct"])][
        "verdict"
    ] == ("can_rise")
    assert out["certain"] is False
    texts = {p["verdict"]: p["verdict_text"] for p in out["probes"]}
    assert texts["not_found_in_budget"] == "not found within the budget"
    assert texts["proved_infeasible"] == "cannot rise: proved infeasible by the solver"


def test_out_of_probes_keeps_the_best_found():
    out = capability.lowest_seat(
        Scenario(num_nodes=30), evaluate=fake(97.3, "seat_height_pct"), max_probes=4, with_evidence=False
    )
    assert out["probes_exhausted"] is True and out["certain"] is False
    assert len(out["probes"]) == 4
    assert out["lowest_seat_height_pct"] is not None and out["lowest_seat_height_pct"] >= 98


def test_least_assistance_share_and_the_actuator_at_it():
    ev = fake(37.0, "assist_knee_pct")
    out = capability.least_assistance(Scenario(num_nodes=30), joints="knee", evaluate=ev, with_evidence=False)
    assert out["least_assist_pct"] == 37.0
    assert out["bracket"] == [36.0, 37.0]
    spec = out["actuator"]["knee"]
    assert spec["peak_torque_Nm"] == pytest.approx(37.0)  # 37 % of the 100 N m knee peak
    assert spec["peak_speed_deg_s"] == pytest.approx(90.0)
    assert spec["peak_power_W"] == pytest.approx(37.0 * math.radians(90.0), rel=1e-3)
    # warm starts along the assistance: every bisection probe after a feasible one was seeded
    assert any(p["warm_started"] for p in out["probes"])
    # the unassisted scenario (share 0) failed as the first probe: no assisted probe re-solves it as its twin
    assert ev.calls[0] == 0.0 and ev.twins == [False] + [True] * (len(ev.calls) - 1)


def test_least_assistance_zero_when_no_help_is_needed():
    out = capability.least_assistance(Scenario(num_nodes=30), evaluate=fake(0.0, "assist_knee_pct"))
    assert out["least_assist_pct"] == 0.0 and len(out["probes"]) == 1
    assert "without help" in out["answer_text"]


def test_least_profile_scale():
    profile = {"knee": {"points": [[0, 0], [50, 40], [100, 0]], "limit_Nm": 200}}
    seen = []

    def ev(scenario, seed, *, unassisted_fails=False):
        peak = 0.0 if scenario.assist_profile is None else scenario.assist_profile.knee.points[1][1]
        seen.append(peak)
        sid = scenario.scenario_id()
        if peak >= 52.0:  # feasible from scale 1.3
            return Outcome("can_rise", sid, result=_result(scenario), seed=object())
        return Outcome("proved_infeasible", sid, failure={"kind": "infeasible"})

    out = capability.least_assistance(
        Scenario(num_nodes=30), profile=profile, evaluate=ev, with_evidence=False
    )
    assert out["least_profile_scale"] == pytest.approx(1.3)
    assert out["least_assist_pct"] is None and out["kind"] == "profile"


def test_fastest_duration_by_bisection():
    out = capability.best_duration(Scenario(num_nodes=30), goal="fastest", evaluate=fake(1.23, "duration_s"))
    assert out["best_duration_s"] == pytest.approx(1.25)


def test_least_effort_duration_by_golden_section():
    def ev(scenario, seed):
        d = scenario.duration_s
        res = _result(scenario, knee_peak=100.0 * math.sqrt(1 + (d - 2.1) ** 2 / d))
        return Outcome("can_rise", scenario.scenario_id(), result=res, seed=object())

    out = capability.best_duration(Scenario(num_nodes=30), goal="least_effort", evaluate=ev)
    effort = {p["value"]: p["person_effort_N2m2s"] for p in out["probes"]}
    assert out["best_duration_s"] == min(effort, key=effort.get)
    assert 1.0 <= out["best_duration_s"] <= 1.8  # the planted effort is least near 1.5 s for these shapes
    assert len(out["probes"]) <= capability.MAX_PROBES


def test_evidence_reports_the_blocking_bound_and_by_how_much():
    weak = Scenario(num_nodes=30, knee_strength_pct=25)

    def ev(scenario, seed):
        # the relaxed (healthy) scenario rises with a 150 N m knee peak; this person's limit is 100 N m
        assert scenario.knee_strength_pct == 100
        res = _result(scenario, knee_peak=150.0)
        return Outcome("can_rise", scenario.scenario_id(), result=res)

    out = capability.evidence(weak, ev)
    assert out["relaxed_verdict"] == "can_rise"
    block = out["blocking"][0]
    limit = person_torque_limits(weak)["knee"]["max_Nm"]  # a quarter of the norm's knee extensors
    assert (block["joint"], block["sense"], block["needed_Nm"]) == ("knee", "extensor", 150)
    assert block["limit_Nm"] == pytest.approx(limit, abs=0.1)
    assert block["exceeds_pct"] == pytest.approx(100 * (150 / limit - 1), abs=0.2)
    assert "knee extensor bound blocks" in out["text"]


def test_fastest_duration_searches_below_the_base_when_the_base_can_rise():
    # feasible only between 1.2 and 2.5 s: the long end cannot rise, the base (1.8 s) can
    def ev(scenario, seed):
        ok = 1.2 <= scenario.duration_s <= 2.5
        sid = scenario.scenario_id()
        if ok:
            return Outcome("can_rise", sid, result=_result(scenario), seed=object())
        return Outcome("proved_infeasible", sid, failure={"kind": "infeasible"})

    out = capability.best_duration(Scenario(num_nodes=30, duration_s=1.8), goal="fastest", evaluate=ev)
    assert out["best_duration_s"] == pytest.approx(1.2)
    assert out["probes"][0]["role"] == "base" and out["probes"][0]["value"] == 1.8
    assert all(p["value"] <= 1.8 for p in out["probes"])
