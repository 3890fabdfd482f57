"""Capability questions against the real solver (30 nodes).

The short ones run in the slow tier; the long searches (the monotone lowest seat over knee strength, the least
assistance and 5 points below it: several minutes of solves, infeasible probes cost 15-40 s each) run when
STS_LONG_TESTS=1, to keep CI within its 15 minutes."""

from __future__ import annotations

import os

import pytest

from solver import capability
from solver.scenario import Scenario

pytestmark = pytest.mark.slow
long_test = pytest.mark.skipif(
    os.environ.get("STS_LONG_TESTS") != "1", reason="long capability search: set STS_LONG_TESTS=1"
)
NODES = 30
# A person who cannot rise: measured isometric extensor torques of 10 N m per leg at the knee and the hip.
FRAIL = {
    "knee_extensor_torque_Nm": 10.0,
    "knee_measured_angle_deg": 60.0,
    "hip_extensor_torque_Nm": 10.0,
    "hip_measured_angle_deg": 70.0,
}


def test_a_strong_person_rises_from_the_lowest_allowed_seat():
    out = capability.lowest_seat(Scenario(num_nodes=NODES, knee_strength_pct=100))
    assert out["lowest_seat_height_pct"] == 65.0
    assert out["bracket"] == [None, 65.0] and out["certain"] is True
    assert [p["verdict"] for p in out["probes"]] == ["can_rise"]
    # within the bounds: no joint beyond its limit (1 % for the solver's tolerance)
    assert max(out["strength_used_pct"].values()) <= 101.0
    assert out["strength_used_pct"]["knee"] < 100.0


def test_proved_infeasible_and_not_found_in_budget_are_told_apart():
    frail = Scenario(num_nodes=NODES, seat_height_pct=100, **FRAIL)
    proved = capability.solve_in_process(time_limit_s=300)(frail, None)
    assert proved.verdict == "proved_infeasible", proved.failure
    assert proved.result is None and proved.failure["kind"] == "infeasible"
    budget = capability.solve_in_process(time_limit_s=0.3)(frail, None)
    assert budget.verdict == "not_found_in_budget", budget.failure
    assert budget.failure["kind"] in ("timed_out", "did_not_converge")
    assert capability.VERDICTS[proved.verdict] == "cannot rise: proved infeasible by the solver"
    assert capability.VERDICTS[budget.verdict] == "not found within the budget"


@long_test
def test_weaker_knees_need_higher_seats_monotonically():
    base = Scenario(num_nodes=NODES, body_mass_kg=120, hip_extensor_torque_Nm=60, hip_measured_angle_deg=70)
    seats = {}
    for strength in (100, 60, 40, 25):
        out = capability.lowest_seat(base.with_changes(knee_strength_pct=strength), with_evidence=False)
        seats[strength] = out["lowest_seat_height_pct"]
    assert seats[100] == 65.0
    values = [seats[s] for s in (100, 60, 40, 25)]
    assert all(v is not None for v in values), seats
    assert values == sorted(values), seats
    assert values[-1] > values[0], seats  # strength matters here: the test can fail


@long_test
def test_least_assistance_makes_it_feasible_and_five_points_less_does_not():
    base = Scenario(num_nodes=NODES, seat_height_pct=100, **FRAIL)
    out = capability.least_assistance(base, joints="both")
    share = out["least_assist_pct"]
    assert share is not None and share > 0, out["answer_text"]
    spec = out["actuator"]
    assert set(spec) == {"knee", "hip"} and spec["knee"]["peak_torque_Nm"] > 0
    evaluate = capability.solve_in_process(time_limit_s=300)
    at = evaluate(base.with_changes(assist_knee_pct=share, assist_hip_pct=share), None)
    assert at.verdict == "can_rise"
    below = evaluate(base.with_changes(assist_knee_pct=share - 5, assist_hip_pct=share - 5), None)
    assert below.verdict != "can_rise"
